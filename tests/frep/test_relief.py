"""Relief from projection: height field range, emboss and carve along the normal."""

from __future__ import annotations

import numpy as np
import pytest

from frep.operations import System, intersection
from frep.primitives import box, sphere
from frep.relief import height_field, relief
from frep.shape import Shape
from frep.expr import X, Y, Z, binary, BinOp, UnOp, unary

SQUARE = [(-10, -10), (10, -10), (10, 10), (-10, 10)]


def _flat_block() -> Shape:
    def slab(c, h):  # type: ignore[no-untyped-def]
        return Shape(binary(BinOp.SUB, h, unary(UnOp.ABS, c)))

    s = intersection(intersection(slab(X, 20.0), slab(Y, 20.0), System.MINMAX),
                     slab(Z, 2.0), System.MINMAX)
    return s.bounded(((-20, -20, -2), (20, 20, 2)))


def test_height_field_is_scaled_clamped_positive_part() -> None:
    h = height_field(SQUARE, scale=0.5, clamp=1.5)
    vals = Shape(h.field).evaluate([[0, 0, 0], [9.8, 0, 0], [9.95, 0, 0], [15, 0, 0]])
    assert vals[0] == pytest.approx(1.5)  # R0's square field is 3.43 at the centre
    assert vals[1] == pytest.approx(0.1, rel=0.05)  # 0.2 mm inside the edge
    assert 0 < vals[2] < 0.1 and vals[3] == 0.0
    assert h.top == 1.5


@pytest.mark.parametrize("carve", [False, True])
def test_relief_offsets_a_flat_face_by_the_height(carve: bool) -> None:
    h = height_field(SQUARE, scale=0.5, clamp=1.5)
    r = relief(_flat_block(), h, carve=carve, normalized=False)
    z = 2.0 - 1.5 if carve else 2.0 + 1.5
    v = r.evaluate([[0, 0, z - 0.01], [0, 0, z + 0.01], [15, 15, 2.01], [15, 15, 1.99]])
    assert v[0] > 0 > v[1] and v[2] < 0 < v[3]


def test_relief_on_a_sphere_follows_the_normal() -> None:
    h = height_field(SQUARE, scale=1.0, clamp=1.0)
    r = relief(sphere(15.0), h, axis="z")
    # Above the square's centre the north pole rises by 1 mm (first order).
    v = r.evaluate([[0, 0, 15.8], [0, 0, 16.3], [0, 15.2, 0]])
    assert v[0] > 0 > v[1] and v[2] < 0
    b = r.bbox
    assert b is not None and b.hi[2] >= 16.0
    vals = r.evaluate(np.c_[np.zeros(50), np.zeros(50), np.linspace(16.3, 30, 50)])
    assert np.all(vals < 0)


def test_relief_errors() -> None:
    h = height_field(SQUARE)
    with pytest.raises(ValueError, match="axis"):
        relief(box((10, 10, 10)), h, axis="w")
    with pytest.raises(ValueError, match="bounded"):
        relief(Shape(Z), h)
