"""NaN and infinities count as outside, and every consumer agrees (frep.values).

Each model below is a ball of radius 5 whose x < 0 half carries a value that is
not a finite number (or the whole field is such a value): slicing, rendering,
layer bitmaps, mesh export and interval bounds must all see the x >= 0 half ball
(or nothing), never a block filling the box.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import frep
from frep import X, Y, Z
from frep.box import Box
from frep.eval_interval import evaluate_interval, interval_sign
from frep.expr import BinOp, Const, Select, UnOp, binary, unary
from frep.hyperfun import loads
from frep.values import finite_field, inside
from slicer.cli.mesh import mesh_of
from slicer.errors import SlicingError
from slicer.preview.raymarch import tight_box
from slicer.preview.render import render_shape
from slicer.raster.bitmap import Grid, Rasterizer
from slicer.sample.section import section

BOX = Box.of((-8.0, -8.0, -8.0), (8.0, 8.0, 8.0))
BALL = 25.0 - (X * X + Y * Y + Z * Z)
NAN, INF = float("nan"), float("inf")


def _half(value: float) -> frep.Shape:
    return frep.Shape(Select(binary(BinOp.LT, X, 0.0), Const(value), BALL), BOX)


HALF = {
    "nan": _half(NAN),
    "+inf": _half(INF),
    "-inf": _half(-INF),
    # sqrt of a negative number: NaN on half the box (the same model in HyperFun is a
    # runtime error there, also outside)
    "sqrt": frep.Shape(BALL + unary(UnOp.SQRT, X) - unary(UnOp.SQRT, X), BOX),
}
EMPTY = {
    "nan": frep.Shape(Const(NAN), BOX),
    "+inf": frep.Shape(Const(INF), BOX),
    "inf-everywhere": frep.Shape(X * 0.0 + INF, BOX),
    "hf: 1e999 - 1e999": loads("m(x[3], a[1]) { m = 1e999 - 1e999; }").bounded(BOX),
    "hf: 1e999": loads("m(x[3], a[1]) { m = 1e999; }").bounded(BOX),
}


def test_the_rule() -> None:
    v = np.array([1.0, 0.0, -2.0, NAN, INF, -INF])
    assert inside(v).tolist() == [True, True, False, False, False, False]
    assert finite_field(v).tolist() == [1.0, 0.0, -2.0, -1.0, -1.0, -1.0]
    assert frep.inside is inside


@pytest.mark.parametrize("name", HALF)
def test_sections_hold_the_half_ball(name: str) -> None:
    polys = section(HALF[name], BOX, 0.0, 0.1)
    assert sum(p.area for p in polys) == pytest.approx(math.pi * 25 / 2, rel=0.02)
    assert min(p.bounds[0] for p in polys) >= -0.05  # nothing at x < 0


@pytest.mark.parametrize("name", HALF)
def test_intervals_never_prove_the_undefined_half_inside(name: str) -> None:
    shape = HALF[name]
    xs = np.linspace(-8, 8, 33)
    lo = np.repeat(xs[:-1], 32)
    hi = lo + 0.5
    ys = np.tile(xs[:-1], 32)
    sign = interval_sign(shape.tape, lo, hi, ys, ys + 0.5, -0.25, 0.25)
    assert not np.any(sign[hi <= 0] == 1)
    pts = np.column_stack([(lo + hi) / 2, ys + 0.25, np.zeros_like(lo)])
    truth = inside(shape.evaluate(pts))
    assert not np.any((sign == 1) & ~truth) and not np.any((sign == -1) & truth)


@pytest.mark.parametrize("name", ["+inf", "-inf"])
def test_intervals_prove_the_undefined_half_outside(name: str) -> None:
    # (a NaN branch gives NaN bounds, which prove nothing: sound, not sharp)
    lo, hi = evaluate_interval(HALF[name].tape, -8.0, -1.0, -8.0, 8.0, -8.0, 8.0)
    assert float(hi) < 0 and float(lo) <= -1


@pytest.mark.parametrize("name", HALF)
def test_render_shows_the_half_ball(name: str) -> None:
    got = render_shape(HALF[name], 96, view="top", bed=None, plate=False, shadows=False,
                       supersample=1)
    area = got.coverage.sum() * got.camera.pixel ** 2  # the silhouette, mm^2
    assert area == pytest.approx(math.pi * 25 / 2, rel=0.08)


@pytest.mark.parametrize("name", HALF)
def test_bitmaps_show_the_half_ball(name: str) -> None:
    grid = Grid(-8.0, -8.0, 0.1, 160, 160)
    img = Rasterizer(HALF[name]).layer(grid, 0.0)
    xs = grid.xs()
    assert not img[:, xs < 0].any()
    assert np.count_nonzero(img) * 0.01 == pytest.approx(math.pi * 25 / 2, rel=0.02)


@pytest.mark.parametrize("name", HALF)
def test_mesh_export_gives_the_half_ball(name: str) -> None:
    mesh = mesh_of(HALF[name], 0.25)
    assert mesh.bounds[0][0] > -0.5
    assert abs(mesh.volume) == pytest.approx(2 / 3 * math.pi * 125, rel=0.05)


@pytest.mark.parametrize("name", EMPTY)
def test_a_field_nowhere_finite_is_empty_for_every_consumer(name: str) -> None:
    shape = EMPTY[name]
    lo, hi = evaluate_interval(shape.tape, -8.0, 8.0, -8.0, 8.0, -8.0, 8.0)
    assert float(lo) == float(hi) < 0  # proven outside
    with pytest.raises(ValueError, match="the model is empty"):
        tight_box(shape)
    with pytest.raises(SlicingError, match="empty"):
        mesh_of(shape, 0.5)
    assert section(shape, BOX, 0.0, 0.2) == []
    assert not Rasterizer(shape).layer(Grid(-8.0, -8.0, 0.2, 80, 80), 0.0).any()
