"""Time estimate (trapezoidal motion), per-feature split, filament length, weight and cost."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frep
from slicer.gcode.estimate import MotionLog, block_times, corner_speeds
from slicer.gcode.read import read_moves
from tests.helpers.slicing import slice_with


@pytest.mark.parametrize(("length", "v", "a"), [(100.0, 50.0, 1000.0), (1.0, 50.0, 1000.0),
                                                 (10.0, 100.0, 500.0)])
def test_single_move_from_rest_to_rest(length, v, a):
    t = block_times(np.array([length]), np.array([v]), np.array([a]), np.zeros(2))[0]
    if length >= v * v / a:  # reaches the feed rate: accelerate, cruise, brake
        expected = length / v + v / a
    else:  # a triangle: half the way accelerating, half braking
        expected = 2 * math.sqrt(length / a)
    assert t == pytest.approx(expected)


def test_corners():
    u = np.array([[1.0, 0.0]])
    v = np.array([50.0])
    assert corner_speeds(u, u, v, v, 8.0)[0] == 50.0  # straight on: no slowing
    right = corner_speeds(u, np.array([[0.0, 1.0]]), v, v, 8.0)[0]
    assert right == pytest.approx(8.0 / (2 * math.sin(math.pi / 4)))
    back = corner_speeds(u, -u, v, v, 8.0)[0]
    assert back == pytest.approx(4.0)


def test_collinear_chain_is_one_long_move():
    log = MotionLog(jerk=8.0)
    for _ in range(10):
        log.move(10.0, (1.0, 0.0), (1.0, 0.0), 50.0, 1000.0, "Perimeter")
    one = block_times(np.array([100.0]), np.array([50.0]), np.array([1000.0]), np.zeros(2))[0]
    assert log.times()["Perimeter"] == pytest.approx(one)


def test_stats_split_by_feature_and_filament():
    prof, result = slice_with(frep.cylinder(8, 3))
    moves = read_moves(result.gcode.text())
    st = result.gcode.stats
    assert sum(st.time_by_feature.values()) == pytest.approx(st.time_s)
    assert {"External perimeter", "Perimeter", "Internal infill", "Travel"} <= \
        set(st.time_by_feature)
    extruded = sum(m.de for m in moves if m.de > 0 and m.length > 0 and m.layer >= 0)
    assert st.filament_mm == pytest.approx(extruded, rel=1e-3)
    fil = prof.filament
    grams = st.filament_mm * math.pi * fil.diameter ** 2 / 4 / 1000 * fil.density
    assert st.filament_g == pytest.approx(grams) and st.filament_cost == pytest.approx(
        grams / 1000 * fil.cost)
    text = result.gcode.text()
    assert "; estimated time [External perimeter] = " in text
    # Lower bound: every extrusion at its feed rate, no acceleration.
    lower = sum(m.length / (m.f / 60) for m in moves if m.de > 0 and m.length > 0)
    assert st.time_s > lower


def test_faster_machine_prints_faster():
    slow = slice_with(frep.cylinder(8, 2), "max_acceleration=300", "min_layer_time=0")
    fast = slice_with(frep.cylinder(8, 2), "max_acceleration=5000", "min_layer_time=0")
    assert fast[1].gcode.stats.time_s < slow[1].gcode.stats.time_s
