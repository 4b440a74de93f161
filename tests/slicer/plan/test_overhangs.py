"""Overhang perimeters: wall stretches whose bead centre has no layer below."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

import frep
from slicer.plan.overhangs import MIN_RUN, split_overhangs
from slicer.plan.toolpaths import Feature, Path
from tests.helpers.slicing import paths, slice_with

W = 0.45


def _square_loop(size: float = 10.0, step: float = 0.5) -> np.ndarray:
    s = np.arange(0, size, step)
    return np.vstack([np.column_stack([s, 0 * s]), np.column_stack([0 * s + size, s]),
                      np.column_stack([size - s, 0 * s + size]), np.column_stack([0 * s, size - s])])


def _wall(points: np.ndarray) -> Path:
    return Path(Feature.EXTERNAL_PERIMETER, points, True, W)


@pytest.mark.parametrize("cut", [3.0, 5.0, 7.5])
def test_a_wall_half_over_air_is_split_where_the_support_ends(cut):
    wall = _wall(_square_loop())
    below = box(-1, -1, cut, 11)  # supports x < cut
    pieces = split_overhangs([wall], below)
    assert {p.feature for p in pieces} == {Feature.EXTERNAL_PERIMETER, Feature.OVERHANG_PERIMETER}
    assert pieces[0].points[0] == pytest.approx(wall.points[0])  # starts at the seam
    assert pieces[-1].points[-1] == pytest.approx(wall.points[0])  # and closes the loop
    for a, b in zip(pieces, pieces[1:], strict=False):
        assert a.points[-1] == pytest.approx(b.points[0])  # printed in one go
        assert a.feature is not b.feature
    length = sum(p.length for p in pieces)
    assert length == pytest.approx(wall.length, rel=1e-9)
    for p in pieces:
        mid = (p.points[1:] + p.points[:-1]) / 2
        over_air = mid[:, 0] > cut
        assert (over_air if p.feature is Feature.OVERHANG_PERIMETER else ~over_air).all()


def test_a_brief_touch_does_not_break_a_wall():
    wall = _wall(_square_loop())
    notch = box(4.0, -1, 4.0 + 0.8 * MIN_RUN * W, 1)  # a short support under one edge
    below = shapely.union(box(-1, 5, 11, 11), notch)
    pieces = split_overhangs([wall], below)
    # One stretch over air (the lower half, the notch ignored) and one supported.
    kinds = [p.feature for p in pieces]
    assert kinds.count(Feature.OVERHANG_PERIMETER) + kinds.count(Feature.EXTERNAL_PERIMETER) \
        == len(kinds) <= 3


def test_first_layer_and_infill_are_left_alone():
    wall = _wall(_square_loop())
    infill = Path(Feature.INTERNAL_INFILL, np.array([[1.0, 1.0], [20.0, 1.0]]), False, W)
    assert split_overhangs([wall], None) == [wall]
    assert split_overhangs([infill], Polygon()) == [infill]
    whole = split_overhangs([wall], Polygon())
    assert [p.feature for p in whole] == [Feature.OVERHANG_PERIMETER] and whole[0].closed


def test_the_spheres_bottom_cap_is_overhang_exactly_where_the_slope_says():
    """A layer's outer wall hangs when its radius grows by more than half a line."""
    profile, result = slice_with(frep.sphere(10.0), "first_layer_height=0.2")
    h, w, r = profile.print.layer_height, profile.print.extrusion_width, 10.0

    def radius(i: int) -> float:
        zc = (i + 0.5) * h - r
        return math.sqrt(max(r * r - zc * zc, 0.0))

    hanging = {i for i, p in paths(result, Feature.OVERHANG_PERIMETER) if p.length > 0}
    for i in range(1, 100):
        grow = radius(i) - radius(i - 1)
        if abs(grow - w / 2) < 0.02:
            continue  # on the edge: sampling decides
        assert (i in hanging) == (grow > w / 2), (i, grow)
    assert hanging  # the bottom cap



def test_a_vertical_cylinder_has_no_overhangs():
    _, result = slice_with(frep.cylinder(8.0, 10.0))
    assert not list(paths(result, Feature.OVERHANG_PERIMETER))
