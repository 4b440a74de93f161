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


def _circle(a: list[float], b: list[float], c: list[float]
            ) -> tuple[tuple[float, float], float] | None:
    """Centre and radius of the circle through ``a``, ``b``, ``c`` ([x, y] each), or None
    when they are in line (in Python floats: the same double arithmetic numpy scalars
    do, without their cost per operation)."""
    (ax, ay), (bx, by), (cx, cy) = a, b, c
    d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    if abs(d) < 1e-12:
        return None
    aa, bb, cc = ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy
    ux = (aa * (by - cy) + bb * (cy - ay) + cc * (ay - by)) / d
    uy = (aa * (cx - bx) + bb * (ax - cx) + cc * (bx - ax)) / d
    return (ux, uy), float(np.hypot(ax - ux, ay - uy))


def _fit(pts: np.ndarray, i: int, j: int, tol: float) -> Arc | None:
    """The arc through vertices ``i..j`` if every vertex and chord is within ``tol``."""
    run = pts[i:j + 1]
    a, b, c = run[[0, len(run) // 2, -1]].tolist()
    circ = _circle(a, b, c)
    if circ is None:
        return None
    centre, r = circ
    if r > MAX_RADIUS:
        return None
    rel = run - centre
    step = run[1:] - run[:-1]
    chords = np.hypot(step[:, 0], step[:, 1])
    if (chords > 2 * r).any():
        return None
    radial = np.abs(np.hypot(rel[:, 0], rel[:, 1]) - r)
    sagitta = r - np.sqrt(np.maximum(r * r - chords * chords / 4, 0))
    # The polyline's chords and vertices both stay within tol of the arc.
    if radial.max() + sagitta.max() > tol:
        return None
    cross = rel[:-1, 0] * rel[1:, 1] - rel[:-1, 1] * rel[1:, 0]
    if not ((cross > 0).all() or (cross < 0).all()):
        return None
    dots = (rel[:-1] * rel[1:]).sum(axis=1)
    sweep = float(np.abs(np.arctan2(cross, dots)).sum())
    if sweep >= 2 * math.pi - 1e-6:
        return None
    return Arc((c[0], c[1]), centre, bool(cross[0] > 0), sweep, r)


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
