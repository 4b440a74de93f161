"""The topmost plane each ray crosses: exactly the point-in-region test, highest plane first."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import Polygon

from frep.box import Box
from slicer.preview.render import camera_for
from slicer.preview.stack import ray_origins
from slicer.preview.terrace import Plane, first_planes

BOX = Box.of((-12.0, -12.0, 0.0), (12.0, 12.0, 10.0))
SQUARE = Polygon([(-8, -8), (8, -8), (8, 8), (-8, 8)], [[(-4, -4), (4, -4), (4, 4), (-4, 4)]])
ISLAND = Polygon([(-2, -2), (2, -2), (2, 2), (-2, 2)])
STAR = Polygon([(10 * np.cos(a) * (0.4 + 0.6 * (i % 2)), 10 * np.sin(a) * (0.4 + 0.6 * (i % 2)))
                for i, a in enumerate(np.linspace(0, 2 * np.pi, 14, endpoint=False))])


def crossings(cam, s, z):
    """Where each ray of ``cam`` crosses the plane ``z``: (n, 2)."""
    o = ray_origins(cam, s, np.arange(cam.width * s * cam.height * s))
    d = np.asarray(cam.direction)
    return (o + ((z - o[:, 2]) / d[2])[:, None] * d)[:, :2]


APART = (affinity.translate(affinity.scale(STAR, 0.5, 0.5), -5.0),
         affinity.translate(ISLAND, 7.0))


@pytest.mark.parametrize("regions", [(SQUARE,), (SQUARE, ISLAND), (STAR,), APART],
                         ids=["hole", "island-in-hole", "star", "two-apart"])
@pytest.mark.parametrize(("w", "h", "s"), [(16, 16, 4), (220, 124, 2)])
def test_a_plane_is_crossed_where_its_regions_hold_the_point(regions, w, h, s):
    cam = camera_for(BOX, "iso", w, h, 0.04)
    got = first_planes([Plane(3.0, regions)], cam, s) > 0
    xy = crossings(cam, s, 3.0)
    want = shapely.contains_xy(shapely.union_all(regions), xy[:, 0], xy[:, 1])
    assert got.sum() > 0 and np.array_equal(got, want)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-8, 8), st.floats(-8, 8), st.floats(1, 6)), min_size=1,
                max_size=5))
def test_the_highest_plane_holding_the_point_wins(discs):
    cam = camera_for(BOX, "iso", 40, 30, 0.04)
    planes = [Plane(1.0 + i, (shapely.Point(x, y).buffer(r, 8),))
              for i, (x, y, r) in enumerate(discs)]
    got = first_planes(planes, cam, 2)
    want = np.zeros_like(got)
    for i, plane in enumerate(planes):
        xy = crossings(cam, 2, plane.z)
        want[shapely.contains_xy(plane.regions[0], xy[:, 0], xy[:, 1])] = i + 1
    assert np.array_equal(got, want)


def test_an_offset_places_the_planes_as_the_bed_does():
    cam = camera_for(BOX, "iso", 60, 40, 0.04)
    here = first_planes([Plane(3.0, (STAR,))], cam, 2)
    moved = affinity.translate(STAR, 100.0, 50.0)
    there = first_planes([Plane(8.0, (moved,))], cam, 2, offset=(100.0, 50.0, 5.0))
    assert here.sum() > 0 and np.array_equal(here, there)
