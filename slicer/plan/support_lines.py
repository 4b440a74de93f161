"""Support lines: parallel rows across a polygon by scanline, joined into zigzags."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from slicer.plan.infill import order_lines

__all__ = ["LINK_REACH", "link_lines", "scan_rows"]

#: Consecutive lines are joined when the link between them is at most this many
#: line spacings long (the step to the next row along a sloping edge).
LINK_REACH = 3.0

#: The link is tested this far (mm) inside its ends, which lie on the outline,
#: where rounding puts them a hair inside or outside.
_INSET = 1e-3


def _rings(poly: Polygon) -> list[np.ndarray]:
    return [np.asarray(r.coords)[:, :2] for r in (poly.exterior, *poly.interiors)]


def scan_rows(poly: Polygon, spacing: float, angle: float) -> list[np.ndarray]:
    """Lines ``spacing`` mm apart at ``angle`` degrees across ``poly``, as (2, 2) arrays.

    The lines lie on a grid fixed in bed coordinates (multiples of ``spacing``
    across the direction), as :func:`slicer.plan.infill.hatch_rows` lays them, so
    support stacks from layer to layer; each runs in the direction of ``angle``.
    Found by crossing every edge with every row at once (each row's crossings,
    sorted along it, pair into inside stretches) instead of clipping each line.
    """
    if poly.is_empty or spacing <= 0:
        return []
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    rot = np.array([[c, s], [-s, c]])  # rows of the frame: along, across
    a_list, b_list = [], []
    for ring in _rings(poly):
        q = ring @ rot.T
        a_list.append(q[:-1])
        b_list.append(q[1:])
    a, b = np.concatenate(a_list), np.concatenate(b_list)
    lo, hi = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
    # Rows k with lo <= k spacing < hi: a vertex on a row is counted once.
    k0 = np.ceil(lo / spacing).astype(np.int64)
    count = np.maximum(np.ceil(hi / spacing).astype(np.int64) - k0, 0)
    if not count.any():
        return []
    edge = np.repeat(np.arange(len(a)), count)
    k = k0[edge] + (np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count))
    y = k * spacing
    ea, eb = a[edge], b[edge]
    x = ea[:, 0] + (y - ea[:, 1]) * (eb[:, 0] - ea[:, 0]) / (eb[:, 1] - ea[:, 1])
    order = np.lexsort((x, k))
    k, x, y = k[order], x[order], y[order]
    # A valid polygon crosses each row an even number of times: pair them up.
    k, x, y = k[: len(k) // 2 * 2], x[: len(x) // 2 * 2], y[: len(y) // 2 * 2]
    x0, x1, yy = x[0::2], x[1::2], y[0::2]
    keep = (k[0::2] == k[1::2]) & (x1 - x0 > 1e-6)
    x0, x1, yy = x0[keep], x1[keep], yy[keep]
    ends = np.stack((np.column_stack((x0, yy)), np.column_stack((x1, yy))), axis=1) @ rot
    return list(ends)


def link_lines(lines: list[np.ndarray], poly: Polygon, spacing: float,
               start: tuple[float, float]) -> list[np.ndarray]:
    """``lines`` in print order, nearest end first, as polylines: each line is joined
    to the next by a link within ``poly`` at most :data:`LINK_REACH` spacings long,
    straight where the straight link stays inside, else along the outline.

    Joined, the lines of an area print as zigzags, without the travel and
    retraction between lines; the links run along the outline (its side by the
    model too, where straight links would cut the corner into the gap), like the
    connected zigzags of other slicers' support. Lines too far apart stay
    apart, with a travel between them.
    """
    ordered = order_lines(lines, start)
    if len(ordered) < 2:
        return ordered
    tails = np.array([ln[-1] for ln in ordered[:-1]])
    heads = np.array([ln[0] for ln in ordered[1:]])
    reach = LINK_REACH * spacing
    links = _straight_links(tails, heads, poly, reach)
    links.update(_outline_links(tails, heads, poly, reach, skip=links.keys()))
    out: list[np.ndarray] = []
    run = [ordered[0]]
    for j in range(len(tails)):
        link = links.get(j)
        if link is None:
            out.append(np.concatenate(run))
            run = []
        elif len(link):
            run.append(link)
        run.append(ordered[j + 1])
    out.append(np.concatenate(run))
    return out


def _straight_links(tails: np.ndarray, heads: np.ndarray, poly: Polygon,
                    reach: float) -> dict[int, np.ndarray]:
    """The links (no points between the ends) whose straight line lies within ``poly``."""
    d = heads - tails
    length = np.hypot(d[:, 0], d[:, 1])
    near = np.flatnonzero((length <= reach) & (length > 2 * _INSET))
    if not near.size:
        return {}
    u = d[near] / length[near, None]
    inner = np.stack((tails[near] + _INSET * u, heads[near] - _INSET * u), axis=1)
    shapely.prepare(poly)
    ok = shapely.covers(poly, shapely.linestrings(inner))
    return {int(j): _NO_POINTS for j in near[ok]}


_NO_POINTS = np.zeros((0, 2))


def _outline_links(tails: np.ndarray, heads: np.ndarray, poly: Polygon, reach: float,
                   skip: object) -> dict[int, np.ndarray]:
    """Links along the ring of ``poly`` both ends lie on, the shorter way round, when
    that is at most ``reach`` mm: the ring's vertices between the ends, (m, 2)."""
    want = np.array([j for j in range(len(tails)) if j not in skip  # type: ignore[operator]
                     and math.dist(tails[j], heads[j]) <= reach], dtype=np.int64)
    out: dict[int, np.ndarray] = {}
    if not want.size:
        return out
    for ring in _rings(poly):
        line = shapely.LineString(ring)
        a, b = shapely.points(tails[want]), shapely.points(heads[want])
        on = (shapely.distance(line, a) < 1e-6) & (shapely.distance(line, b) < 1e-6)
        if not on.any():
            continue
        sa = shapely.line_locate_point(line, a[on])
        sb = shapely.line_locate_point(line, b[on])
        steps = np.hypot(*np.diff(ring, axis=0).T)
        at = np.concatenate(([0.0], np.cumsum(steps)))  # arc length of each vertex
        total = float(at[-1])
        for j, s0, s1 in zip(want[on], sa, sb, strict=True):
            forward = (s1 - s0) % total
            if min(forward, total - forward) > reach:
                continue
            if forward <= total - forward:
                out[int(j)] = _between(ring, at, s0, forward)
            else:
                out[int(j)] = _between(ring, at, s1, total - forward)[::-1]
        want = want[~on]
        if not want.size:
            break
    return out


def _between(ring: np.ndarray, at: np.ndarray, s: float, length: float) -> np.ndarray:
    """The vertices of the closed ``ring`` (n, 2; last = first) strictly within the
    ``length`` mm of it that start at arc length ``s``, in order, (m, 2)."""
    total = at[-1]
    e = s + length
    if e <= total:
        idx = np.flatnonzero((at > s) & (at < e))
    else:  # round past the first vertex
        idx = np.concatenate((np.flatnonzero(at[:-1] > s), np.flatnonzero(at[:-1] < e - total)))
    return ring[idx]
