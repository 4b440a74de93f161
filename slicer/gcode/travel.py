"""Travel inside the part: routes around holes along the walls instead of over air."""

from __future__ import annotations

import numpy as np
import shapely
from shapely import ops
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

__all__ = ["comb_route"]

#: Rings crossed beyond this count make the route not worth computing: retract instead.
MAX_RINGS = 8


def comb_route(region: Polygon, allowed: BaseGeometry, a: tuple[float, float],
               b: tuple[float, float]) -> np.ndarray | None:
    """A travel from ``a`` to ``b`` that stays within ``allowed``, as (n, 2) points.

    The straight move when ``allowed`` covers it; else each stretch where the
    move would leave the part is replaced by the shorter way round the ring of
    ``region`` it crosses (a hole, or a bay of the outline). None when no such
    route stays within ``allowed`` (the caller retracts).
    """
    line = LineString([a, b])
    if allowed.covers(line):
        return np.array([a, b])
    rings = [region.exterior, *region.interiors]
    crossings = []
    for ring in rings:
        hit = line.intersection(ring)
        if hit.is_empty:
            continue
        ts = [line.project(p) for p in shapely.get_parts(hit) if isinstance(p, Point)]
        if len(ts) >= 2:
            crossings.append((min(ts), max(ts), ring))
    if not crossings or len(crossings) > MAX_RINGS:
        return None
    crossings.sort(key=lambda c: c[0])
    pts = [np.asarray(a, dtype=float)]
    for t0, t1, ring in crossings:
        p0, p1 = line.interpolate(t0), line.interpolate(t1)
        s0, s1 = ring.project(p0), ring.project(p1)
        total = ring.length
        forward = (s1 - s0) % total
        if forward <= total / 2:
            way = _along(ring, s0, forward)
        else:
            way = _along(ring, s1, total - forward)[::-1]
        pts.extend(way)
    pts.append(np.asarray(b, dtype=float))
    route = np.array(pts)
    if len(route) > 2 and allowed.covers(LineString(route)):
        return route
    return None


def _along(ring: BaseGeometry, s: float, dist: float) -> list[np.ndarray]:
    """Points along ``ring`` from arc length ``s`` for ``dist`` mm (wrapping round)."""
    total = ring.length
    if s + dist <= total:
        part = ops.substring(ring, s, s + dist)
        return list(np.asarray(part.coords)[:, :2])
    first = ops.substring(ring, s, total)
    second = ops.substring(ring, 0.0, s + dist - total)
    return list(np.asarray(first.coords)[:, :2]) + list(np.asarray(second.coords)[:, :2])
