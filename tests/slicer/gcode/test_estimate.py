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


def _moves(rng: np.random.Generator, n: int) -> list[tuple]:
    """``n`` random steps of a log: runs of moves, single moves and pauses."""
    out = []
    for _ in range(n):
        kind = rng.choice(["run", "single", "pause"], p=[0.5, 0.35, 0.15])
        m = int(rng.integers(1, 6)) if kind == "run" else 1
        ang = rng.uniform(0, 2 * math.pi, m)
        u = np.column_stack((np.cos(ang), np.sin(ang)))
        out.append((kind, rng.uniform(0.01, 20, m), u, float(rng.choice([20.0, 45.0, 150.0])),
                    float(rng.choice([800.0, 1250.0])),
                    str(rng.choice(["Perimeter", "Travel", "Solid infill"]))))
    return out


def _log(steps: list[tuple], singles_as_runs: bool, speeds: dict[int, float] | None = None
         ) -> MotionLog:
    log, run = MotionLog(jerk=8.0), 0
    for kind, length, u, v, a, label in steps:
        if kind == "pause":
            log.pause(float(length[0]) / 50, "Retract")
            continue
        v = (speeds or {}).get(run, v)
        run += 1
        if kind == "single" and not singles_as_runs:
            log.move(float(length[0]), tuple(u[0]), tuple(u[0]), v, a, label)
        else:
            log.moves(length, u, u, v, a, label)
    return log


@pytest.mark.parametrize("seed_", range(6))
def test_single_moves_and_runs_time_alike(seed_):
    steps = _moves(np.random.default_rng(seed_), 60)
    kept = _log(steps, singles_as_runs=False).times()
    as_runs = _log(steps, singles_as_runs=True).times()
    # The same floats, labels in the same order (their sum is the layer's time).
    assert list(kept.items()) == list(as_runs.items())


@pytest.mark.parametrize("seed_", range(6))
def test_slowed_log_times_as_a_fresh_one(seed_):
    rng = np.random.default_rng(100 + seed_)
    steps = [s for s in _moves(rng, 60) if s[0] != "single"] + _moves(rng, 20)
    log = _log(steps, singles_as_runs=False)
    log.times()  # the geometry is worked out here and shared by the slowed copy
    speeds = {i: float(rng.uniform(2, 15)) for i in range(len(log.runs)) if rng.random() < 0.6}
    slowed = log.with_speeds(speeds).times()
    fresh = _log(steps, singles_as_runs=False, speeds=speeds).times()
    assert list(slowed.items()) == list(fresh.items())
    assert sum(slowed.values()) > sum(log.times().values())
