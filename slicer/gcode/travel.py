"""Travel inside the part: routes around holes along the walls instead of over air."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

__all__ = ["Rings", "comb_route"]

#: Rings crossed beyond this count make the route not worth computing: retract instead.
MAX_RINGS = 8

_POINT = int(shapely.GeometryType.POINT)  # a plain int: numpy compares it without enum lookups


class Rings:
    """The rings of a region (its outline, then its holes) as combing walks them: the
    geometries (n,), their lengths and bounds (n, 4), and each ring's vertices and the
    distance along it at each, found when a route first follows that ring."""

    def __init__(self, region: Polygon) -> None:
        self.geoms = np.array([region.exterior, *region.interiors], dtype=object)
        self.lengths = shapely.length(self.geoms).tolist()
        self.bounds = shapely.bounds(self.geoms)
        self._walks: dict[int, tuple[list[tuple[float, float]], list[float]]] = {}

    def walk(self, i: int) -> tuple[list[tuple[float, float]], list[float]]:
        """Ring ``i``'s vertices and the distance at each but the last, summed segment by
        segment in the order (and the arithmetic) of :func:`shapely.ops.substring`."""
        if i not in self._walks:
            coords = [tuple(c) for c in shapely.get_coordinates(self.geoms[i]).tolist()]
            dist, at = [], 0.0
            for (x1, y1), (x2, y2) in zip(coords, coords[1:], strict=False):
                dist.append(at)
                at += ((x2 - x1) ** 2 + (y2 - y1) ** 2) ** 0.5
            self._walks[i] = (coords, dist)
        return self._walks[i]

    def along(self, i: int, s: float, dist: float) -> list[tuple[float, float]]:
        """Points along ring ``i`` from arc length ``s`` for ``dist`` mm (wrapping round)."""
        total = self.lengths[i]
        if s + dist <= total:
            return self._substring(i, s, s + dist)
        return self._substring(i, s, total) + self._substring(i, 0.0, s + dist - total)

    def _substring(self, i: int, start: float, end: float) -> list[tuple[float, float]]:
        """The points of :func:`shapely.ops.substring` of ring ``i`` from ``start`` to
        ``end`` (0 <= start <= end), the same floats without building the geometry."""
        ring, total = self.geoms[i], self.lengths[i]
        if start == end or (start >= total and end >= total):
            d = start if start == end else total
            return [tuple(shapely.get_coordinates(shapely.line_interpolate_point(ring, d))[0])]
        ends = shapely.get_coordinates(shapely.line_interpolate_point(ring, [start, end]))
        coords, at = self.walk(i)
        out = [(float(ends[0, 0]), float(ends[0, 1]))]
        for p, d in zip(coords, at, strict=False):
            if d >= end:
                break
            if start < d:
                out.append(p)
        out.append((float(ends[1, 0]), float(ends[1, 1])))
        return out


def comb_route(region: Polygon, allowed: BaseGeometry, a: tuple[float, float],
               b: tuple[float, float], rings: Rings | None = None, *,
               straight: bool | None = None) -> np.ndarray | None:
    """A travel from ``a`` to ``b`` that stays within ``allowed``, as (n, 2) points.

    The straight move when ``allowed`` covers it; else each stretch where the
    move would leave the part is replaced by the shorter way round the ring of
    ``region`` it crosses (a hole, or a bay of the outline). None when no such
    route stays within ``allowed`` (the caller retracts). ``rings`` are
    ``region``'s (:class:`Rings`), kept by a caller that combs it often;
    ``straight`` whether ``allowed`` covers the straight move, if the caller
    has found it out.
    """
    line = LineString([a, b])
    if straight or (straight is None and allowed.covers(line)):
        return np.array([a, b])
    rings = Rings(region) if rings is None else rings
    crossings = _crossings(line, rings)
    if not crossings or len(crossings) > MAX_RINGS:
        return None
    crossings.sort(key=lambda c: c[0])
    t = [c[0] for c in crossings] + [c[1] for c in crossings]
    ends = shapely.line_interpolate_point(line, t)
    k = len(crossings)
    which = [c[2] for c in crossings]
    s = shapely.line_locate_point(rings.geoms[which + which], ends).tolist()
    pts = [a]
    for (_, _, i), s0, s1 in zip(crossings, s[:k], s[k:], strict=True):
        total = rings.lengths[i]
        forward = (s1 - s0) % total
        if forward <= total / 2:
            pts.extend(rings.along(i, s0, forward))
        else:
            pts.extend(rings.along(i, s1, total - forward)[::-1])
    pts.append(b)
    route = np.array(pts, dtype=float)
    if len(route) > 2 and allowed.covers(LineString(route)):
        return route
    return None


def _crossings(line: LineString, rings: Rings) -> list[tuple[float, float, int]]:
    """(first, last distance along ``line``, ring) of each ring it crosses at two points
    or more."""
    (x0, y0), (x1, y1) = shapely.get_coordinates(line).tolist()
    lo, hi = rings.bounds[:, :2], rings.bounds[:, 2:]
    # Only rings whose boxes meet the line's can meet it: the rest would give nothing.
    near = np.flatnonzero((lo[:, 0] <= max(x0, x1)) & (hi[:, 0] >= min(x0, x1))
                          & (lo[:, 1] <= max(y0, y1)) & (hi[:, 1] >= min(y0, y1)))
    hits = shapely.intersection(line, rings.geoms[near])
    parts, owner = shapely.get_parts(hits, return_index=True)
    owner = near[owner]
    points = shapely.get_type_id(parts) == _POINT
    if not points.any():
        return []
    t = shapely.line_locate_point(line, parts[points])
    owner = owner[points]
    out = []
    for i in np.unique(owner).tolist():
        ts = t[owner == i]
        if len(ts) >= 2:
            out.append((float(ts.min()), float(ts.max()), i))
    return out
