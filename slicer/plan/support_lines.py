"""Support lines: parallel rows across a polygon, found by scanline."""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Polygon

__all__ = ["scan_rows"]

#: Rows this close (mm) to the outline's lowest or highest point count as on it.
_EPS = 1e-9


def _rings(poly: Polygon) -> list[np.ndarray]:
    return [np.asarray(r.coords)[:, :2] for r in (poly.exterior, *poly.interiors)]


def scan_rows(poly: Polygon, spacing: float, angle: float) -> list[np.ndarray]:
    """Lines ``spacing`` mm apart at ``angle`` degrees across ``poly``, as (2, 2) arrays.

    The lines lie on a grid fixed in bed coordinates (multiples of ``spacing``
    across the direction), as :func:`slicer.plan.infill.hatch_rows` lays them, so
    support stacks from layer to layer; each runs in the direction of ``angle``.
    Found by crossing every edge with every row at once (each row's crossings,
    sorted along it, pair into inside stretches) instead of clipping each line.
    A row that runs along an edge inside the outline (rows are exact multiples,
    outlines of boxes can be too) keeps only the stretches with area on its far
    side, where clipping keeps the edge too.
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
    # Rows k with lo <= k spacing < hi: a vertex on a row is counted once. Rows
    # through the lowest or highest point (within rounding of the rotation) are
    # left out, as clipping leaves them out: a line along an edge there covers no
    # area.
    bottom, top = lo.min() + _EPS, hi.max() - _EPS
    k0 = np.ceil(np.maximum(lo, bottom) / spacing).astype(np.int64)
    count = np.maximum(np.ceil(np.minimum(hi, top) / spacing).astype(np.int64) - k0, 0)
    if not count.any():
        return []
    edge = np.repeat(np.arange(len(a)), count)
    k = k0[edge] + (np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count))
    y = k * spacing
    ea, eb = a[edge], b[edge]
    x = ea[:, 0] + (y - ea[:, 1]) * (eb[:, 0] - ea[:, 0]) / (eb[:, 1] - ea[:, 1])
    order = np.lexsort((x, k))
    k, x, y = k[order], x[order], y[order]
    # Along each row, crossings 0-1, 2-3, ... bound the stretches inside (a valid
    # polygon crosses a row an even number of times; an odd last one is dropped).
    _, first, per_row = np.unique(k, return_index=True, return_counts=True)
    rank = np.arange(len(k)) - np.repeat(first, per_row)
    i = np.flatnonzero((rank % 2 == 0) & (rank + 1 < np.repeat(per_row, per_row)))
    x0, x1, yy = x[i], x[i + 1], y[i]
    keep = x1 - x0 > 1e-6
    x0, x1, yy = x0[keep], x1[keep], yy[keep]
    ends = np.stack((np.column_stack((x0, yy)), np.column_stack((x1, yy))), axis=1) @ rot
    return list(ends)
