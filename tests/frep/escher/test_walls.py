"""Shells by offset and subtract have the wall they promise, by a 3D distance transform."""

from __future__ import annotations

import numpy as np
import pytest

from frep._support import sq, sqrt
from frep.box import Box
from frep.escher.rind import COLLAR, EYE_Z, head, ribbon, rind
from frep.escher.sphere_spirals import sphere_spirals, spiral_bands
from frep.expr import BinOp, UnOp, X, Y, Z, binary, unary
from frep.shape import Shape
from tests.helpers.walls import wall_thicknesses

PITCH = 0.25  # mm: the voxel size of the measurements


def _check_wall(walls: np.ndarray, promised: float) -> None:
    assert len(walls) > 1000
    assert np.median(walls) == pytest.approx(promised, rel=0.10)
    assert np.percentile(walls, 1) >= 0.75 * promised


@pytest.mark.parametrize("wall", [1.6, 2.4])
def test_the_measure_reads_an_exact_shell(wall: float) -> None:
    r = sqrt(sq(X) + sq(Y) + sq(Z))
    ball = Shape(binary(BinOp.SUB, wall / 2, unary(UnOp.ABS, r - (12.0 - wall / 2))),
                 Box.of((-12, -12, -12), (12, 12, 12)))
    walls = wall_thicknesses(ball, PITCH)
    assert np.median(walls) == pytest.approx(wall, rel=0.03)
    assert np.percentile(walls, 1) >= 0.85 * wall


def test_rind_wall() -> None:
    # Away from the ribbon's cut edges (where the ridge of a wall runs out) and the base.
    kept = ribbon()
    walls = wall_thicknesses(rind(), PITCH, keep=lambda p: (p[:, 2] > COLLAR)
                             & (kept.evaluate(p) > 1.6))
    _check_wall(walls, 1.6)


def test_sphere_spirals_wall() -> None:
    kept = spiral_bands()
    walls = wall_thicknesses(sphere_spirals(), PITCH,
                             keep=lambda p: (kept.evaluate(p) > 2.0) & (p[:, 2] > -17.6))
    _check_wall(walls, 2.0)


def test_rind_has_eyes_on_the_ribbon() -> None:
    # Each eye bulges from the face; the face without it would end about 1.5 mm
    # further in. The ribbon crosses both, and the eye's wall is a wall thick.
    h, r = head(), rind()
    for sx in (-1.0, 1.0):
        front = [sx * 5.5, -18.0, EYE_Z]
        assert h.evaluate([front])[0] > 0 and r.evaluate([front])[0] > 0
        assert h.evaluate([[sx * 5.5, -18.4, EYE_Z]])[0] < 0
        ray = np.c_[np.full(60, sx * 5.5), np.linspace(-19.0, -13.0, 60), np.full(60, EYE_Z)]
        inside = r.evaluate(ray) >= 0
        run = np.flatnonzero(inside)
        assert run.size and 1.4 <= (run[-1] - run[0] + 1) * 0.1 <= 2.2
