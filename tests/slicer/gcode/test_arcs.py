"""Arc fitting: arcs stay within tolerance of the polylines they replace, and shrink files."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point

import frep
from slicer.gcode.arcs import Arc, arc_points, fit_arcs
from slicer.gcode.read import read_moves
from tests.helpers.gcode import assert_flow
from tests.helpers.slicing import slice_with


def _index(pts: np.ndarray, point) -> int:
    """Index of the vertex ``point`` (arcs and lines end on vertices of the polyline)."""
    d = np.hypot(*(pts - np.asarray(point)).T)
    k = int(np.argmin(d))
    assert d[k] < 1e-9
    return k


def _check_within(pts: np.ndarray, moves, tol: float) -> int:
    """Every arc within ``tol`` of the polyline it replaces, both ways; returns arc count."""
    line = LineString(pts)
    cur = (float(pts[0][0]), float(pts[0][1]))
    at = 0
    arcs = 0
    for mv in moves:
        end = mv.end if isinstance(mv, Arc) else mv
        k = _index(pts, end)
        assert k > at  # moves go forward along the polyline
        if isinstance(mv, Arc):
            arcs += 1
            on_arc = arc_points(cur, mv, step=0.02)
            assert np.hypot(*(on_arc[-1] - np.asarray(mv.end))) < 1e-6
            assert max(line.distance(Point(*p)) for p in on_arc) <= tol + 1e-6
            arc_line = LineString(on_arc)
            # The vertices the arc stands for lie within tol of it.
            assert all(arc_line.distance(Point(*p)) <= tol + 1e-6 for p in pts[at + 1:k])
        cur, at = end, k
    assert np.hypot(cur[0] - pts[-1][0], cur[1] - pts[-1][1]) < 1e-9
    return arcs


@seed(7)
@settings(max_examples=40, deadline=None)
@given(r=st.floats(0.5, 50), n=st.integers(8, 200), sweep=st.floats(0.3, 6.0),
       noise=st.floats(0, 0.01), tol=st.sampled_from([0.005, 0.02, 0.05]))
def test_arcs_stay_within_tolerance(r, n, sweep, noise, tol):
    rng = np.random.default_rng(1)
    t = np.linspace(0, sweep, n)
    pts = np.column_stack([r * np.cos(t), r * np.sin(t)]) + rng.normal(0, noise, (n, 2))
    moves = fit_arcs(pts, tol)
    _check_within(pts, moves, tol)
    sagitta = r * (1 - math.cos(sweep / (n - 1) / 2))
    if noise < tol / 8 and sagitta < tol / 2:
        assert any(isinstance(m, Arc) for m in moves)


def test_straight_and_zigzag_lines_stay_lines():
    zig = np.array([[i, (i % 2) * 1.0] for i in range(10)], dtype=float)
    assert not any(isinstance(m, Arc) for m in fit_arcs(zig, 0.02))
    straight = np.column_stack([np.linspace(0, 10, 20), np.zeros(20)])
    assert not any(isinstance(m, Arc) for m in fit_arcs(straight, 0.02))


def test_arc_fitting_shrinks_the_sphere_program():
    _, base = slice_with(frep.cylinder(10, 2))
    prof, arcs = slice_with(frep.cylinder(10, 2), "arc_fitting=true", "arc_tolerance=0.02")
    text = arcs.gcode.text()
    assert "G2 " in text or "G3 " in text
    assert "G2 " not in base.gcode.text() and "G3 " not in base.gcode.text()
    assert arcs.gcode.stats.lines < 0.7 * base.gcode.stats.lines
    assert len(text) < 0.8 * len(base.gcode.text())
    # Same filament (E follows the arc length) and every arc within the flow model.
    assert arcs.gcode.stats.filament_mm == pytest.approx(base.gcode.stats.filament_mm, rel=0.01)
    moves = read_moves(text)
    assert_flow(moves, prof)
    # Arc end points stay on the cylinder's perimeter circles.
    cx, cy = prof.machine.bed_x / 2, prof.machine.bed_y / 2
    ext = [m for m in moves if m.code in ("G2", "G3") and m.feature == "External perimeter"]
    assert ext
    for m in ext:
        assert math.hypot(m.x - cx, m.y - cy) == pytest.approx(10 - 0.225, abs=0.02)
