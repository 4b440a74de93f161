"""Medial lines of thin areas: the same on either distance path, as wide as a ring."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from slicer.plan import walls
from slicer.plan.toolpaths import Feature


def _ring(r: float, t: float) -> shapely.Polygon:
    """An annulus of mid radius ``r`` and width ``t``, mm."""
    centre = shapely.Point(0.0, 0.0)
    return centre.buffer(r + t / 2, quad_segs=64).difference(centre.buffer(r - t / 2, quad_segs=64))


AREAS = {
    "strip": shapely.box(0.0, 0.0, 60.0, 0.5),
    "ring": _ring(15.0, 0.6),
    "bent": shapely.LineString([(0, 0), (30, 0), (30, 20)]).buffer(0.3, cap_style="flat",
                                                                     join_style="mitre"),
}


@pytest.mark.parametrize("name", sorted(AREAS))
def test_the_segment_tree_measures_as_geos_does(name: str, monkeypatch: pytest.MonkeyPatch):
    poly = shapely.segmentize(AREAS[name], 0.1)
    rng = np.random.default_rng(7)
    x0, y0, x1, y1 = poly.bounds
    xy = np.column_stack((rng.uniform(x0, x1, 2000), rng.uniform(y0, y1, 2000)))
    xy = np.concatenate((xy, shapely.get_coordinates(poly)))  # on the boundary too
    want = shapely.distance(poly.boundary, shapely.points(xy))
    monkeypatch.setattr(walls, "_TREE_PAIRS", 0)
    assert np.array_equal(walls._boundary_distance(poly, xy), want)


@pytest.mark.parametrize("name", sorted(AREAS))
def test_medial_lines_are_the_same_through_the_tree(name: str, monkeypatch: pytest.MonkeyPatch):
    out = []
    for pairs in (0, 10**12):  # the tree, then GEOS alone
        monkeypatch.setattr(walls, "_TREE_PAIRS", pairs)
        out.append(walls.centerlines(AREAS[name], 0.2, 1.0, Feature.GAP_FILL))
    tree, plain = out
    assert tree and len(tree) == len(plain)
    for a, b in zip(tree, plain, strict=True):
        assert np.array_equal(a.points, b.points) and a.width == b.width


def test_a_ring_is_one_line_as_wide_as_the_ring():
    width, r = 0.6, 15.0
    lines = walls.centerlines(_ring(r, width), 0.2, 1.0, Feature.GAP_FILL)
    assert len(lines) == 1
    line = lines[0]
    assert line.width == pytest.approx(width, abs=0.01)
    assert shapely.LineString(line.points).length == pytest.approx(2 * np.pi * r, rel=0.03)
    # The line runs down the middle: half the width from either side.
    radius = np.hypot(line.points[:, 0], line.points[:, 1])
    assert np.abs(radius - r).max() < 0.05
