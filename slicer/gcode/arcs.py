"""Arc fitting: runs of polyline vertices replaced by circular arcs within a tolerance."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Arc", "arc_points", "fit_arcs"]

#: Arcs flatter than this radius (mm) are left as lines: no shorter, no gain.
MAX_RADIUS = 1000.0

#: Fewest polyline segments an arc replaces.
MIN_SEGMENTS = 3


@dataclass(frozen=True)
class Arc:
    """A circular arc from the previous point to ``end`` around ``centre``.

    ``ccw`` is the direction (G3 when true, G2 otherwise); ``sweep`` the angle
    turned, radians (positive); ``length`` the arc's length, mm.
    """

    end: tuple[float, float]
    centre: tuple[float, float]
    ccw: bool
    sweep: float
    radius: float

    @property
    def length(self) -> float:
        """Length along the arc, mm."""
        return self.radius * self.sweep


def _circle(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float] | None:
    d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    if abs(d) < 1e-12:
        return None
    aa, bb, cc = a @ a, b @ b, c @ c
    ux = (aa * (b[1] - c[1]) + bb * (c[1] - a[1]) + cc * (a[1] - b[1])) / d
    uy = (aa * (c[0] - b[0]) + bb * (a[0] - c[0]) + cc * (b[0] - a[0])) / d
    centre = np.array([ux, uy])
    return centre, float(np.hypot(*(a - centre)))


def _fit(pts: np.ndarray, i: int, j: int, tol: float) -> Arc | None:
    """The arc through vertices ``i..j`` if every vertex and chord is within ``tol``."""
    run = pts[i:j + 1]
    circ = _circle(run[0], run[len(run) // 2], run[-1])
    if circ is None:
        return None
    centre, r = circ
    if r > MAX_RADIUS:
        return None
    rel = run - centre
    radial = np.abs(np.hypot(rel[:, 0], rel[:, 1]) - r)
    chords = np.hypot(*np.diff(run, axis=0).T)
    if np.any(chords > 2 * r):
        return None
    sagitta = r - np.sqrt(np.maximum(r * r - chords * chords / 4, 0))
    # The polyline's chords and vertices both stay within tol of the arc.
    if radial.max() + sagitta.max() > tol:
        return None
    cross = rel[:-1, 0] * rel[1:, 1] - rel[:-1, 1] * rel[1:, 0]
    if not (np.all(cross > 0) or np.all(cross < 0)):
        return None
    dots = (rel[:-1] * rel[1:]).sum(axis=1)
    sweep = float(np.abs(np.arctan2(cross, dots)).sum())
    if sweep >= 2 * math.pi - 1e-6:
        return None
    return Arc((float(run[-1][0]), float(run[-1][1])), (float(centre[0]), float(centre[1])),
               bool(cross[0] > 0), sweep, r)


def fit_arcs(pts: np.ndarray, tol: float) -> list[tuple[float, float] | Arc]:
    """The polyline ``pts`` (n, 2) as moves: end points (lines) and :class:`Arc` runs.

    Greedy from the start: the longest run of at least ``MIN_SEGMENTS`` segments
    that one arc replaces within ``tol`` (found by doubling, then bisection),
    else one line segment.
    """
    out: list[tuple[float, float] | Arc] = []
    n = len(pts)
    i = 0
    while i < n - 1:
        j = i + MIN_SEGMENTS
        best = _fit(pts, i, j, tol) if j < n else None
        if best is None:
            out.append((float(pts[i + 1][0]), float(pts[i + 1][1])))
            i += 1
            continue
        good, step = j, MIN_SEGMENTS
        bad = n
        while True:
            k = min(good + step, n - 1)
            if k == good:
                break
            arc = _fit(pts, i, k, tol)
            if arc is None:
                bad = k
                break
            good, best, step = k, arc, step * 2
        while bad - good > 1:
            mid = (good + bad) // 2
            arc = _fit(pts, i, mid, tol)
            if arc is None:
                bad = mid
            else:
                good, best = mid, arc
        out.append(best)
        i = good
    return out


def arc_points(start: tuple[float, float], arc: Arc, step: float = 0.05) -> np.ndarray:
    """Points along ``arc`` from ``start``, about ``step`` mm apart, (m, 2)."""
    cx, cy = arc.centre
    a0 = math.atan2(start[1] - cy, start[0] - cx)
    n = max(2, math.ceil(arc.length / step) + 1)
    sign = 1.0 if arc.ccw else -1.0
    t = a0 + sign * np.linspace(0.0, arc.sweep, n)
    return np.column_stack([cx + arc.radius * np.cos(t), cy + arc.radius * np.sin(t)])
