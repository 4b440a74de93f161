"""Print time from a trapezoidal motion model: accelerations, feed rates, corner speeds."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["MotionLog", "block_times", "corner_speeds"]


def corner_speeds(u_out: np.ndarray, u_in: np.ndarray, v_prev: np.ndarray, v_next: np.ndarray,
                  jerk: float) -> np.ndarray:
    """Largest speed through each corner between consecutive moves, mm/s.

    ``u_out`` (n, 2) is the unit direction at the end of the move before each
    corner, ``u_in`` (n, 2) the direction at the start of the move after it.
    With a classic jerk limit the velocity vector may change by ``jerk`` at
    once: at speed v through a turn of angle theta that change is
    ``2 v sin(theta / 2)``.
    """
    cos = np.clip((u_out * u_in).sum(axis=1), -1.0, 1.0)
    half_sin = np.sqrt((1.0 - cos) / 2.0)
    with np.errstate(divide="ignore"):
        limit = np.where(half_sin > 1e-9, jerk / (2.0 * half_sin), np.inf)
    return np.minimum(np.minimum(v_prev, v_next), limit)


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
    for i in range(n - 1, -1, -1):  # decelerate in time for what comes next
        v[i] = min(v[i], math.sqrt(v[i + 1] * v[i + 1] + two_al[i]))
    for i in range(n):  # and accelerate no faster than the machine can
        v[i + 1] = min(v[i + 1], math.sqrt(v[i] * v[i] + two_al[i]))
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


@dataclass
class MotionLog:
    """The moves of one stretch of G-code, for the time estimate.

    ``move`` adds an XY move (line or arc: its start and end directions);
    ``pause`` a move the planner cannot blend (retraction, z move), which stops
    the chain. ``times`` returns seconds per label.
    """

    jerk: float
    lengths: list[float] = field(default_factory=list)
    speeds: list[float] = field(default_factory=list)
    accels: list[float] = field(default_factory=list)
    u_in: list[tuple[float, float]] = field(default_factory=list)
    u_out: list[tuple[float, float]] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)
    stops: list[int] = field(default_factory=list)  # move indices that start at rest
    fixed: dict[str, float] = field(default_factory=dict)

    def move(self, length: float, u_in: tuple[float, float], u_out: tuple[float, float],
             speed: float, accel: float, label: str) -> None:
        """Record one XY move of ``length`` mm at ``speed`` mm/s."""
        if length <= 0:
            return
        self.lengths.append(length)
        self.speeds.append(speed)
        self.accels.append(accel)
        self.u_in.append(u_in)
        self.u_out.append(u_out)
        self.labels.append(label)

    def pause(self, seconds: float, label: str) -> None:
        """Record a move that starts and ends at rest and takes ``seconds``."""
        self.stops.append(len(self.lengths))
        self.fixed[label] = self.fixed.get(label, 0.0) + seconds

    def times(self) -> dict[str, float]:
        """Seconds spent per label (features, ``Travel``, ``Retract``...)."""
        out = dict(self.fixed)
        n = len(self.lengths)
        if n == 0:
            return out
        length = np.asarray(self.lengths)
        speed = np.asarray(self.speeds)
        accel = np.asarray(self.accels)
        corner = np.zeros(n + 1)
        if n > 1:
            corner[1:-1] = corner_speeds(np.asarray(self.u_out[:-1]), np.asarray(self.u_in[1:]),
                                         speed[:-1], speed[1:], self.jerk)
        stops = [s for s in self.stops if 0 < s < n]
        corner[stops] = 0.0
        t = block_times(length, speed, accel, corner)
        for label in set(self.labels):
            mask = np.fromiter((lb == label for lb in self.labels), bool, n)
            out[label] = out.get(label, 0.0) + float(t[mask].sum())
        return out
