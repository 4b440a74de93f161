"""Time G-code writing and the print-time estimate on gallery models (run by hand).

    python bench/gcode_writing.py [-p PROFILE] [--arcs] [MODEL ...]

For each model (default sphere, torus and sphere-spirals) the layers are
sampled and planned once, then timed in CPU seconds of this process (the
machine may be shared), best of five (the per-move versions best of three):

- ``stage``: the whole G-code stage (:func:`~slicer.gcode.emit_gcode`: travel
  areas and combing, moves, text, estimate, M73), lines per second;
- ``writing``: every extrusion path written from its layer's arrays (moves,
  numbers, text), lines per second, against a per-move writer kept here (one
  f-string and one motion-log call per move, as the writer was before it took
  whole arrays), whose text must be the same;
- ``text``: of that, the layers' text alone (one ``%`` over each layer's
  numbers), the ceiling of the writing;
- ``estimate``: the motion model over the same moves, against the same model
  stepped one move at a time (its look-ahead over numpy scalars, labels by a
  Python test per move), whose seconds must be the same.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from frep import gallery
from slicer.gcode import emit_gcode
from slicer.gcode.estimate import MotionLog, corner_speeds
from slicer.gcode.moves import Nozzle, Writer
from slicer.gcode.segments import layer_segments, path_flow
from slicer.plan.planner import plan_layers
from slicer.plan.toolpaths import Path, ToolpathStack
from slicer.sample.layers import slice_layers
from slicer.settings.fdm import Profile, apply_overrides, load_profile


def _best(fn, repeat: int = 5):
    out, best = None, math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return out, best


def _layers(stack: ToolpathStack, profile: Profile
            ) -> list[tuple[float, list[Path], list[float], list[str]]]:
    """Each layer's height, paths in print order, their feed rates and labels (found here,
    outside the timed writing)."""
    out = []
    for plan in stack.layers:
        paths = [*plan.skirt, *(p for isl in (*plan.support, *plan.islands) for p in isl.paths)]
        out.append((plan.height, paths, _speeds(profile, paths),
                    [p.feature.value for p in paths]))
    return out


def _speeds(profile: Profile, paths: list[Path]) -> list[float]:
    """A feed rate per path that changes with its feature, so F is written now and then."""
    names = sorted({p.feature.value for p in paths})
    return [profile.speed.perimeter + 5.0 * names.index(p.feature.value) for p in paths]


def write_arrays(profile: Profile, layers) -> tuple[list[str], list[MotionLog], list[Writer]]:
    """Every layer's extrusions by the array writer (each path from its first point)."""
    texts, logs, writers = [], [], []
    for height, paths, speeds, labels in layers:
        wr = Writer(profile, Nozzle())
        segs = layer_segments(paths, height, profile.filament.diameter)
        for p, (path, v, label) in enumerate(zip(paths, speeds, labels, strict=True)):
            wr.s.x, wr.s.y = segs.start[p]
            wr.extrude(segs, p, path.points, path.closed, label, v)
        wr.finish()
        texts.append(wr.text())
        logs.append(wr.log)
        writers.append(wr)
    return texts, logs, writers


def text_again(writers: list[Writer]) -> list[str]:
    """The finished layers' text, formatted once more."""
    for wr in writers:
        wr._text = None
    return [wr.text() for wr in writers]


def write_per_move(profile: Profile, layers) -> list[str]:
    """The same, one move at a time: the reference the array writer must equal."""
    texts = []
    absolute = profile.gcode.absolute_extrusion
    m = profile.machine
    for height, paths, speeds, labels in layers:
        e, f_now = 0.0, None  # each layer from a fresh nozzle, as write_arrays does
        out: list[str] = []
        log = _PerMoveLog()
        for path, v, label in zip(paths, speeds, labels, strict=True):
            pts = np.vstack((path.points, path.points[:1])) if path.closed else path.points
            k = path_flow(path, height, profile.filament.diameter)
            x0, y0 = float(pts[0][0]), float(pts[0][1])
            f = round(v * 60.0)
            fs = "" if f == f_now else f" F{f}"
            f_now = f
            for x1, y1 in ((float(x), float(y)) for x, y in pts[1:]):
                d = math.hypot(x1 - x0, y1 - y0)
                if d < 1e-5:
                    continue
                u = ((x1 - x0) / d, (y1 - y0) / d)
                if absolute:
                    e += d * k
                out.append(f"G1 X{x1:.3f} Y{y1:.3f} E{e if absolute else d * k:.5f}{fs}")
                fs = ""
                log.move(d, u, v, m.max_acceleration, label)
                x0, y0 = x1, y1
        texts.append("\n".join(out))
    return texts


class _PerMoveLog:
    """The motion log one move at a time, as it was kept before runs of arrays."""

    def __init__(self) -> None:
        self.lengths, self.u, self.speeds, self.accels, self.labels = [], [], [], [], []

    def move(self, d: float, u, v: float, a: float, label: str) -> None:
        self.lengths.append(d)
        self.u.append(u)
        self.speeds.append(v)
        self.accels.append(a)
        self.labels.append(label)


def estimate_per_move(log: MotionLog) -> dict[str, float]:
    """Seconds per label of ``log``'s moves, the look-ahead stepped over numpy scalars."""
    runs = log.runs
    length = np.concatenate([r[0] for r in runs])
    u_in = np.concatenate([r[1] for r in runs]).reshape(-1, 2)
    u_out = np.concatenate([r[2] for r in runs]).reshape(-1, 2)
    labels = [r[6] for r in runs for _ in range(r[3])]
    speed = np.repeat([r[4] for r in runs], [r[3] for r in runs]).astype(float)
    accel = np.repeat([r[5] for r in runs], [r[3] for r in runs]).astype(float)
    n = len(length)
    corner = np.zeros(n + 1)
    corner[1:-1] = corner_speeds(u_out[:-1], u_in[1:], speed[:-1], speed[1:], log.jerk)
    corner[[s for s in log.stops if 0 < s < n]] = 0.0
    v = corner.copy()
    two_al = 2.0 * accel * length
    for i in range(n - 1, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] * v[i + 1] + two_al[i]))
    for i in range(n):
        v[i + 1] = min(v[i + 1], math.sqrt(v[i] * v[i] + two_al[i]))
    v0, v1 = v[:-1], v[1:]
    da = np.maximum(speed * speed - v0 * v0, 0) / (2 * accel)
    dd = np.maximum(speed * speed - v1 * v1, 0) / (2 * accel)
    cruise = length - da - dd
    peak = np.minimum(np.sqrt(np.maximum((two_al + v0 * v0 + v1 * v1) / 2.0, 0)), speed)
    t = np.where(cruise >= 0, (speed - v0) / accel + (speed - v1) / accel
                 + np.maximum(cruise, 0) / speed, (peak - v0) / accel + (peak - v1) / accel)
    out = dict(log.fixed)
    for label in dict.fromkeys(labels):
        mask = np.fromiter((lb == label for lb in labels), bool, n)
        out[label] = out.get(label, 0.0) + float(t[mask].sum())
    return out


def bench(name: str, profile: Profile) -> None:
    shape = gallery.get(name).build()
    m = profile.machine
    t0 = time.perf_counter()
    layers = slice_layers(shape, layer_height=profile.print.layer_height,
                          pitch=profile.print.resolution, bed=(m.bed_x, m.bed_y, m.max_z),
                          first_layer_height=profile.print.first_layer_height)
    stack = plan_layers(layers, profile.print, nozzle=m.nozzle_diameter)
    planning = time.perf_counter() - t0
    prog, t_stage = _best(lambda: emit_gcode(stack, profile, name))
    lines = prog.stats.lines
    print(f"{name}: {len(stack.layers)} layers, sampling and planning {planning:.2f} s (wall)")
    print(f"  stage     {lines:>8} lines {t_stage:7.3f} s {lines / t_stage / 1e6:6.3f} M lines/s")
    work = _layers(stack, profile)
    (texts, logs, writers), t_arr = _best(lambda: write_arrays(profile, work))
    ref, t_ref = _best(lambda: write_per_move(profile, work), 3)
    assert texts == ref, "the array writer and the per-move writer disagree"
    n = sum(t.count("\n") + 1 for t in texts if t)
    print(f"  writing   {n:>8} lines {t_arr:7.3f} s {n / t_arr / 1e6:6.3f} M lines/s"
          f"   per move {t_ref:.3f} s {n / t_ref / 1e6:.3f} M lines/s, x{t_ref / t_arr:.1f}")
    again, t_text = _best(lambda: text_again(writers))
    assert again == texts
    print(f"  text      {n:>8} lines {t_text:7.3f} s {n / t_text / 1e6:6.3f} M lines/s")

    def fresh() -> list[dict[str, float]]:
        for log in logs:  # nothing kept from the run before, geometry included
            log._times = log._chain = None
        return [log.times() for log in logs]

    new, t_est = _best(fresh)
    old, t_old = _best(lambda: [estimate_per_move(log) for log in logs if log.count > 1], 3)
    assert [t for t, log in zip(new, logs, strict=True) if log.count > 1] == old, \
        "the estimates disagree"
    moves = sum(log.count for log in logs)
    print(f"  estimate  {moves:>8} moves {t_est:7.3f} s {moves / t_est / 1e6:6.3f} M moves/s"
          f"   per move {t_old:.3f} s, x{t_old / t_est:.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-p", "--profile", default="prusa-mk3s")
    ap.add_argument("--arcs", action="store_true", help="the stage with arc fitting on")
    ap.add_argument("models", nargs="*", default=["sphere", "torus", "sphere-spirals"])
    args = ap.parse_args()
    profile = apply_overrides(load_profile(args.profile), ["thumbnails=''"] +
                              (["arc_fitting=true"] if args.arcs else []))
    print(f"profile {args.profile}{' with arcs' if args.arcs else ''}")
    for name in args.models:
        bench(name, profile)


if __name__ == "__main__":
    main()
