"""Support rows by scanline: the same lines as clipping each line to the area."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from slicer.plan.infill import hatch_rows
from slicer.plan.support_lines import scan_rows


def _clipped(poly: Polygon, spacing: float, angle: float) -> np.ndarray:
    rows = [seg[[0, -1]] for _, seg in hatch_rows(poly, spacing, angle)]
    return _sorted(rows)


def _sorted(rows: list[np.ndarray]) -> np.ndarray:
    """(n, 2, 2) rows in a fixed order: by their first point, then their last."""
    if not rows:
        return np.zeros((0, 2, 2))
    arr = np.array(rows)
    flat = arr.reshape(len(arr), 4).round(6)
    return arr[np.lexsort(flat.T[::-1])]


def _same(poly: Polygon, spacing: float, angle: float) -> None:
    got, want = _sorted(scan_rows(poly, spacing, angle)), _clipped(poly, spacing, angle)
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, atol=1e-6)


RING = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(3, 3), (3, 7), (7, 7), (7, 3)]])
COMB = shapely.union_all([box(0, 0.5, 12, 2.3), *(box(x, 0.5, x + 2, 9) for x in (0, 5, 10))])
STAR = Polygon([(np.cos(t) * r, np.sin(t) * r) for t, r in
                zip(np.linspace(0, 2 * np.pi, 16, endpoint=False), [6, 2.5] * 8, strict=True)])


@pytest.mark.parametrize("poly", [RING, COMB, STAR], ids=["hole", "comb", "star"])
@pytest.mark.parametrize(("spacing", "angle"), [(2.0, 0.0), (0.65, 90.0), (1.3, 30.0)])
def test_rows_are_the_clipped_lines(poly, spacing, angle):
    _same(poly, spacing, angle)


def test_rows_on_a_flat_bottom_or_top_are_left_out():
    # A 4 mm square on the 2 mm grid: y = 0 and y = 4 run along its edges.
    rows = scan_rows(box(0, 0, 4, 4), 2.0, 0.0)
    assert [float(r[0, 1]) for r in rows] == [2.0]
    np.testing.assert_allclose(rows[0], [[0, 2], [4, 2]])


def test_rows_run_in_the_direction_of_the_angle():
    for angle in (0.0, 90.0, 135.0):
        d = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
        for r in scan_rows(STAR, 1.0, angle):
            assert (r[1] - r[0]) @ d > 0


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.lists(st.tuples(st.floats(-20, 20), st.floats(-20, 20)), min_size=3, max_size=12),
       st.floats(0.5, 4.0), st.floats(0.3, 3.0), st.sampled_from([0.0, 45.0, 90.0, 17.0]))
def test_rows_of_unions_of_discs_are_the_clipped_lines(centres, radius, spacing, angle):
    area = shapely.union_all([shapely.Point(c).buffer(radius, quad_segs=4) for c in centres])
    for poly in getattr(area, "geoms", [area]):
        _same(poly, spacing, angle)
