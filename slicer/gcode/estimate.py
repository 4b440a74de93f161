"""Print time from a trapezoidal motion model: accelerations, feed rates, corner speeds."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["MotionLog", "block_times", "corner_speeds"]

#: Whole-array relaxation rounds tried before the look-ahead falls back to one loop.
ROUNDS = 6


def corner_limits(u_out: np.ndarray, u_in: np.ndarray, jerk: float) -> np.ndarray:
    """Largest speed the turn at each corner between consecutive moves allows, mm/s.

    ``u_out`` (n, 2) is the unit direction at the end of the move before each
    corner, ``u_in`` (n, 2) the direction at the start of the move after it.
    With a classic jerk limit the velocity vector may change by ``jerk`` at
    once: at speed v through a turn of angle theta that change is
    ``2 v sin(theta / 2)``. Straight on: infinity.
    """
    cos = np.clip((u_out * u_in).sum(axis=1), -1.0, 1.0)
    half_sin = np.sqrt((1.0 - cos) / 2.0)
    with np.errstate(divide="ignore"):
        return np.where(half_sin > 1e-9, jerk / (2.0 * half_sin), np.inf)


def corner_speeds(u_out: np.ndarray, u_in: np.ndarray, v_prev: np.ndarray, v_next: np.ndarray,
                  jerk: float) -> np.ndarray:
    """Largest speed through each corner between consecutive moves, mm/s: the turn's
    limit (:func:`corner_limits`) and neither move's feed rate ``v_prev``, ``v_next`` (n,)."""
    return np.minimum(np.minimum(v_prev, v_next), corner_limits(u_out, u_in, jerk))


def _backward(v: np.ndarray, two_al: np.ndarray) -> None:
    """``v[i] = min(v[i], sqrt(v[i + 1]^2 + two_al[i]))`` from the last move to the first.

    The result is the one solution of those equations, so whole-array rounds
    reach it exactly, usually in one or two; a long chain of slowing moves
    falls back to the plain loop (over floats), which gives the same numbers.
    """
    for _ in range(ROUNDS):
        new = np.minimum(v[:-1], np.sqrt(v[1:] * v[1:] + two_al))
        if np.array_equal(new, v[:-1]):
            return
        v[:-1] = new
    w, c = v.tolist(), two_al.tolist()
    sqrt = math.sqrt
    for i in range(len(c) - 1, -1, -1):
        s = sqrt(w[i + 1] * w[i + 1] + c[i])
        if s < w[i]:
            w[i] = s
    v[:] = w


def _forward(v: np.ndarray, two_al: np.ndarray) -> None:
    """``v[i + 1] = min(v[i + 1], sqrt(v[i]^2 + two_al[i]))`` from the first move on."""
    for _ in range(ROUNDS):
        new = np.minimum(v[1:], np.sqrt(v[:-1] * v[:-1] + two_al))
        if np.array_equal(new, v[1:]):
            return
        v[1:] = new
    w, c = v.tolist(), two_al.tolist()
    sqrt = math.sqrt
    for i in range(len(c)):
        s = sqrt(w[i] * w[i] + c[i])
        if s < w[i + 1]:
            w[i + 1] = s
    v[:] = w


def block_times(length: np.ndarray, speed: np.ndarray, accel: np.ndarray,
                corner: np.ndarray) -> np.ndarray:
    """Time of each move of a chain, mm and mm/s: trapezoids between corner speeds.

    ``corner`` (n + 1,) holds the speed limit at each move's start (``corner[i]``)
    and end (``corner[i + 1]``); the chain starts and ends at rest when the
    first and last are 0. A backward and a forward pass make the speeds
    reachable within each move's length at its acceleration (a planner's
    look-ahead), then each move accelerates, cruises and decelerates.
    """
    n = len(length)
    if n == 0:
        return np.zeros(0)
    v = np.minimum(corner.astype(float).copy(), np.inf)
    two_al = 2.0 * accel * length
    _backward(v, two_al)  # decelerate in time for what comes next
    _forward(v, two_al)  # and accelerate no faster than the machine can
    v0, v1 = v[:-1], v[1:]
    vmax = speed
    da = np.maximum(vmax * vmax - v0 * v0, 0) / (2 * accel)
    dd = np.maximum(vmax * vmax - v1 * v1, 0) / (2 * accel)
    cruise = length - da - dd
    peak = np.sqrt(np.maximum((two_al + v0 * v0 + v1 * v1) / 2.0, 0))
    peak = np.minimum(peak, vmax)
    t_trap = (vmax - v0) / accel + (vmax - v1) / accel + np.maximum(cruise, 0) / vmax
    t_tri = (peak - v0) / accel + (peak - v1) / accel
    return np.where(cruise >= 0, t_trap, t_tri)


@dataclass(frozen=True)
class _Chain:
    """What the estimate needs of a log's moves at any feed rates: lengths (n,), the turn
    limit at each inner corner (n - 1,) zeroed where a pause stops the chain, each
    move's acceleration (n,) and label code (n,), the labels in order of first use, and
    each run's move count."""

    length: np.ndarray
    limit: np.ndarray
    accel: np.ndarray
    code: np.ndarray
    names: list[str]
    counts: np.ndarray


@dataclass
class MotionLog:
    """The moves of one stretch of G-code, for the time estimate.

    ``move`` adds an XY move (line or arc: its start and end directions) and
    ``moves`` a run of them as arrays; ``pause`` a move the planner cannot
    blend (retraction, z move), which stops the chain. ``times`` returns
    seconds per label. What does not depend on the feed rates is worked out
    once, so the same moves at other speeds (:meth:`with_speeds`) cost only
    the look-ahead.
    """

    jerk: float
    #: Runs of moves: (lengths (n,), start and end directions (n, 2), n, speed,
    #: acceleration, label), one speed, acceleration and label per run.
    runs: list[tuple] = field(default_factory=list)
    count: int = 0
    stops: list[int] = field(default_factory=list)  # move indices that start at rest
    fixed: dict[str, float] = field(default_factory=dict)
    _times: dict[str, float] | None = None
    _chain: _Chain | None = None

    def move(self, length: float, u_in: tuple[float, float], u_out: tuple[float, float],
             speed: float, accel: float, label: str) -> None:
        """Record one XY move of ``length`` mm at ``speed`` mm/s."""
        if length <= 0:
            return
        self.runs.append(((length,), (u_in,), (u_out,), 1, speed, accel, label))
        self.count += 1
        self._times = self._chain = None

    def moves(self, length: np.ndarray, u_in: np.ndarray, u_out: np.ndarray, speed: float,
              accel: float, label: str) -> None:
        """Record a run of XY moves: ``length`` (n,) mm, directions ``u_in``, ``u_out``
        (n, 2) at their start and end, all at ``speed`` mm/s (every length above 0)."""
        n = len(length)
        if n:
            self.runs.append((length, u_in, u_out, n, speed, accel, label))
            self.count += n
            self._times = self._chain = None

    def with_speeds(self, speeds: dict[int, float]) -> MotionLog:
        """The same moves with runs ``i`` at ``speeds[i]`` mm/s."""
        runs = list(self.runs)
        for i, v in speeds.items():
            runs[i] = (*runs[i][:4], v, *runs[i][5:])
        chain = self._chained() if self.count else None
        return MotionLog(self.jerk, runs, self.count, self.stops, self.fixed, _chain=chain)

    def pause(self, seconds: float, label: str) -> None:
        """Record a move that starts and ends at rest and takes ``seconds``."""
        self.stops.append(self.count)
        self.fixed[label] = self.fixed.get(label, 0.0) + seconds
        self._times = self._chain = None

    def times(self) -> dict[str, float]:
        """Seconds spent per label (features, ``Travel``, ``Retract``...)."""
        if self._times is None:
            self._times = self._compute()
        return dict(self._times)

    def _chained(self) -> _Chain:
        if self._chain is not None:
            return self._chain
        n = self.count
        lengths, u_in, u_out, counts, _, accels, labels = zip(*self.runs, strict=True)
        counts = np.asarray(counts)
        length = np.concatenate(lengths).astype(float, copy=False)
        accel = np.repeat(np.asarray(accels, dtype=float), counts)
        limit = np.zeros(0)
        if n > 1:
            start = np.concatenate(u_in).reshape(n, 2)
            end = np.concatenate(u_out).reshape(n, 2)
            limit = corner_limits(end[:-1], start[1:], self.jerk)
            limit[[s - 1 for s in self.stops if 0 < s < n]] = 0.0
        index = {name: i for i, name in enumerate(dict.fromkeys(labels))}
        code = np.repeat(np.fromiter(map(index.__getitem__, labels), int, len(labels)), counts)
        self._chain = _Chain(length, limit, accel, code, list(index), counts)
        return self._chain

    def _compute(self) -> dict[str, float]:
        out = dict(self.fixed)
        n = self.count
        if n == 0:
            return out
        ch = self._chained()
        speed = np.repeat(np.fromiter((r[4] for r in self.runs), float, len(self.runs)),
                          ch.counts)
        corner = np.zeros(n + 1)
        # The stops' limits are 0: a move after a pause starts at rest.
        corner[1:-1] = np.minimum(np.minimum(speed[:-1], speed[1:]), ch.limit)
        t = block_times(ch.length, speed, ch.accel, corner)
        for c, label in enumerate(ch.names):
            out[label] = out.get(label, 0.0) + float(t[ch.code == c].sum())
        return out
