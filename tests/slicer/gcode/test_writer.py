"""The array writer against the move-by-move rules it replaced: tiny moves, F, E modes, arcs.

Each case writes paths with :class:`~slicer.gcode.moves.Writer` and follows
the rules one move at a time here (a move under 10 nm from the last point
written is dropped; F only when it changes; E relative or running), then reads
the G-code back and compares move for move.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from slicer.gcode.arcs import Arc, fit_arcs
from slicer.gcode.estimate import MotionLog, block_times
from slicer.gcode.moves import Nozzle, Writer
from slicer.gcode.read import read_moves
from slicer.gcode.segments import MIN_MOVE, layer_segments, path_flow
from slicer.plan.toolpaths import Feature, Path
from slicer.settings.fdm import apply_overrides, load_profile

HEIGHT = 0.2


def _profile(*sets: str):
    return apply_overrides(load_profile("prusa-mk3s"), list(sets))


def _path(points, closed=False, width=0.45, feature=Feature.PERIMETER) -> Path:
    return Path(feature, np.asarray(points, float), closed, width)


def _write(profile, paths, speeds, nozzle=None, retract_between=False):
    """The writer's G-code for ``paths``, each entered where the nozzle already is."""
    x, y = nozzle or paths[0].points[0].tolist()
    state = Nozzle(x, y)
    wr = Writer(profile, state)
    segs = layer_segments(paths, HEIGHT, profile.filament.diameter)
    for p, (path, v) in enumerate(zip(paths, speeds, strict=True)):
        if retract_between and p:
            wr.retract()
        wr.extrude(segs, p, path.points, path.closed, path.feature.value, v)
    wr.finish()
    mode = "M82" if profile.gcode.absolute_extrusion else "M83"
    return wr, f"{mode}\nG92 E0\nG1 X{x:.3f} Y{y:.3f}\n" + wr.text(), state


def _rules(profile, paths, speeds, nozzle=None, retract_between=False):
    """The moves as the per-move writer made them: (x, y, filament, F or None)."""
    x, y = (float(c) for c in (nozzle or paths[0].points[0]))
    f_now, out = None, []
    r = profile.retraction
    for p, (path, v) in enumerate(zip(paths, speeds, strict=True)):
        if retract_between and p:
            out.append(("retract", -r.length, round(r.speed * 60)))
            f_now = round(r.speed * 60)
        if retract_between and p:
            out.append(("retract", r.length, None))
        k = path_flow(path, HEIGHT, profile.filament.diameter)
        pts = np.vstack((path.points, path.points[:1])) if path.closed else path.points
        f = round(v * 60)
        pending = None if f == f_now else f
        f_now = f
        for x1, y1 in pts[1:].tolist():
            d = math.hypot(x1 - x, y1 - y)
            if d < MIN_MOVE:
                continue
            out.append((x1, y1, d * k, pending))
            pending = None
            x, y = x1, y1
    return out


def _check(moves, expected, profile):
    """The extrusions read back are the expected ones, to the digits written."""
    got = moves[1:]  # after the positioning move
    assert len(got) == len(expected)
    f = None
    for m, exp in zip(got, expected, strict=True):
        if exp[0] == "retract":
            assert m.length == 0 and m.de == pytest.approx(exp[1], abs=1e-5)
        else:
            assert m.x == pytest.approx(exp[0], abs=5e-4) and m.y == pytest.approx(exp[1],
                                                                                abs=5e-4)
            assert m.de == pytest.approx(exp[2], abs=2e-5)  # running E rounds each value
        if exp[-1] is not None:
            f = exp[-1]
        if f is not None:
            assert m.f == f


TINY = [  # steps of 4 um: two are dropped, the third is 12 um from the last written point
    _path([(10, 10), (10.000004, 10), (10.000008, 10), (10.000012, 10), (12, 10)]),
    _path([(12, 10), (12, 10), (12, 12)]),  # a repeated point
    _path([(12, 12)], closed=True),  # closes onto itself: nothing
    _path([(12, 12), (14, 12), (14, 14), (12.000001, 12.000001)], closed=True),
]


@pytest.mark.parametrize("absolute", [False, True])
@pytest.mark.parametrize("retract", [False, True])
def test_tiny_moves_f_and_e_follow_the_per_move_rules(absolute, retract):
    profile = _profile(f"gcode.absolute_extrusion={str(absolute).lower()}")
    speeds = [30.0, 30.0, 45.0, 20.0]
    wr, text, state = _write(profile, TINY, speeds, retract_between=retract)
    expected = _rules(profile, TINY, speeds, retract_between=retract)
    _check(read_moves(text), expected, profile)
    assert wr.filament == pytest.approx(sum(e[2] for e in expected if e[0] != "retract"))
    written = [e for e in expected if e[0] != "retract"]
    assert (state.x, state.y) == (written[-1][0], written[-1][1])
    if absolute:
        assert state.e == pytest.approx(read_moves(text)[-1].e, abs=1e-5)


def test_nozzle_off_the_first_point_measures_from_the_nozzle():
    # 6 um off: the first move is measured from the nozzle, not from the path's first point
    profile = _profile()
    paths = [_path([(10, 10), (10.000001, 10), (11, 10)]), _path([(11, 10), (11, 11)])]
    for nozzle in [(10.000006, 10.0), (10.0, 10.0), (9.99, 10.0)]:
        _, text, _ = _write(profile, paths, [30.0, 30.0], nozzle=nozzle)
        _check(read_moves(text), _rules(profile, paths, [30.0, 30.0], nozzle=nozzle), profile)


def test_f_is_written_only_when_it_changes():
    profile = _profile()
    paths = [_path([(0, 0), (1, 0)]), _path([(1, 0), (2, 0)]), _path([(2, 0), (3, 0)]),
             _path([(3, 0), (3, 0.000001)]), _path([(3, 0), (4, 0)])]
    speeds = [30.0, 30.0, 40.0, 50.0, 50.0]  # the fourth writes nothing, yet sets F 3000
    _, text, _ = _write(profile, paths, speeds)
    lines = [ln for ln in text.splitlines() if ln.startswith("G1 X") and " E" in ln]
    assert [ln.split(" F")[1] if " F" in ln else None for ln in lines] == \
        ["1800", None, "2400", None]


def test_written_text_equals_the_per_move_formatting():
    profile = _profile()
    rng = np.random.default_rng(3)
    paths = [_path(np.cumsum(rng.normal(0, 0.3, (40, 2)), axis=0) + 100, closed=bool(i % 2))
             for i in range(6)]
    paths[2] = _path(np.round(paths[2].points * 2000) / 2000)  # values on rounding ties
    wr, text, _ = _write(profile, paths, [25.0] * 6)
    want = []
    for x, y, de, f in _rules(profile, paths, [25.0] * 6):
        want.append(f"G1 X{x:.3f} Y{y:.3f} E{de:.5f}" + (f" F{f}" if f else ""))
    assert wr.text() == "\n".join(want)


def _circle_path(n=40, r=5.0):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = np.column_stack((50 + r * np.cos(t), 50 + r * np.sin(t)))
    return _path(np.vstack((pts, [[60, 50], [60, 60], [60.000001, 60]])))


def test_arcs_follow_the_fitted_moves():
    profile = _profile("arc_fitting=true")
    path = _circle_path()
    wr, text, state = _write(profile, [path, _path([(60.000001, 60), (61, 61)])], [30.0, 30.0])
    fitted = fit_arcs(path.points, profile.gcode.arc_tolerance)
    arcs = [mv for mv in fitted if isinstance(mv, Arc)]
    assert arcs
    moves = [m for m in read_moves(text) if m.de > 0]
    assert sum(m.code in ("G2", "G3") for m in moves) == len(arcs)
    k = path_flow(path, HEIGHT, profile.filament.diameter)
    for m in moves:
        assert m.de == pytest.approx(m.length * k, rel=1e-3, abs=2e-5)
    ends = [mv.end if isinstance(mv, Arc) else mv for mv in fitted]
    ends = [e for e, prev in zip(ends, [tuple(path.points[0]), *ends[:-1]], strict=True)
            if math.dist(e, prev) >= MIN_MOVE]
    assert [(m.x, m.y) for m in moves[:len(ends)]] == \
        [pytest.approx(e, abs=5e-4) for e in ends]
    total = sum(mv.length if isinstance(mv, Arc) else 0.0 for mv in fitted)
    assert wr.filament >= total * k


def test_runs_of_moves_time_as_single_moves():
    rng = np.random.default_rng(5)
    n = 300
    length = rng.uniform(0.01, 5, n)
    ang = np.cumsum(rng.normal(0, 0.6, n))
    u = np.column_stack((np.cos(ang), np.sin(ang)))
    speed = np.where(np.arange(n) < 150, 40.0, 60.0)
    label = ["Travel" if i % 50 == 0 else "Perimeter" for i in range(n)]
    one, runs = MotionLog(jerk=8.0), MotionLog(jerk=8.0)
    for i in range(n):
        one.move(float(length[i]), tuple(u[i]), tuple(u[i]), float(speed[i]), 1000.0, label[i])
        if i == 200:
            one.pause(0.5, "Retract")
    cuts = sorted({0, n, 150, 201, *range(0, n, 50), *range(1, n, 50)})
    for a, b in zip(cuts, cuts[1:], strict=False):
        runs.moves(length[a:b], u[a:b], u[a:b], float(speed[a]), 1000.0, label[a])
        if b == 201:
            runs.pause(0.5, "Retract")
    assert runs.times() == one.times()


def test_look_ahead_rounds_reach_the_loop_result(monkeypatch):
    rng = np.random.default_rng(7)
    n = 2000
    length = rng.uniform(0.001, 0.05, n)  # tiny moves: long chains of slowing down
    speed = np.full(n, 200.0)
    accel = np.full(n, 500.0)
    corner = np.concatenate(([0.0], rng.uniform(0, 200, n - 1), [0.0]))
    corner[rng.integers(1, n, 20)] = 0.0
    fast = block_times(length, speed, accel, corner)
    monkeypatch.setattr("slicer.gcode.estimate.ROUNDS", 0)  # the plain loop only
    assert np.array_equal(block_times(length, speed, accel, corner), fast)
    v = corner.copy()
    two_al = 2.0 * accel * length
    for i in range(n - 1, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] * v[i + 1] + two_al[i]))
    for i in range(n):
        v[i + 1] = min(v[i + 1], math.sqrt(v[i] * v[i] + two_al[i]))
    monkeypatch.setattr("slicer.gcode.estimate.ROUNDS", 50)
    assert np.array_equal(block_times(length, speed, accel, v), fast)
