"""Rectilinear infill: parallel lines clipped to an area, ordered to shorten travel."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, MultiLineString
from shapely.geometry.base import BaseGeometry

from slicer.toolpaths import Feature, Path

__all__ = ["hatch", "order_lines"]


def _segments(geom: BaseGeometry) -> list[np.ndarray]:
    if geom.is_empty:
        return []
    parts = getattr(geom, "geoms", [geom])
    out = []
    for g in parts:
        if isinstance(g, LineString) and g.length > 1e-6:
            out.append(np.asarray(g.coords)[:, :2])
        elif hasattr(g, "geoms"):
            out.extend(_segments(g))
    return out


def hatch(area: BaseGeometry, spacing: float, angle: float, feature: Feature,
          width: float, start: tuple[float, float] = (0.0, 0.0)) -> list[Path]:
    """Lines ``spacing`` mm apart at ``angle`` degrees, clipped to ``area``.

    Lines lie on a grid fixed in bed coordinates (multiples of ``spacing`` across
    the direction), so sparse infill stacks from layer to layer.
    """
    if area.is_empty or spacing <= 0:
        return []
    rotated = affinity.rotate(area, -angle, origin=(0, 0))
    x0, y0, x1, y1 = rotated.bounds
    k0, k1 = math.floor(y0 / spacing), math.ceil(y1 / spacing)
    ys = np.arange(k0, k1 + 1) * spacing
    ys = ys[(ys > y0) & (ys < y1)]
    if ys.size == 0:
        return []
    lines = MultiLineString([[(x0 - 1, y), (x1 + 1, y)] for y in ys])
    clipped = shapely.intersection(lines, rotated)
    segs = [affinity.rotate(LineString(s), angle, origin=(0, 0)) for s in _segments(clipped)]
    arrays = [np.asarray(s.coords)[:, :2] for s in segs]
    return [Path(feature, a, False, width) for a in order_lines(arrays, start)]


def order_lines(lines: list[np.ndarray], start: tuple[float, float]) -> list[np.ndarray]:
    """Greedy nearest-end ordering: each next line starts at the end nearest the nozzle."""
    if not lines:
        return []
    heads = np.array([ln[0] for ln in lines])
    tails = np.array([ln[-1] for ln in lines])
    left = np.ones(len(lines), dtype=bool)
    pos = np.asarray(start, dtype=float)
    out = []
    for _ in range(len(lines)):
        dh = np.where(left, np.hypot(*(heads - pos).T), np.inf)
        dt = np.where(left, np.hypot(*(tails - pos).T), np.inf)
        i_h, i_t = int(np.argmin(dh)), int(np.argmin(dt))
        if dh[i_h] <= dt[i_t]:
            line, i = lines[i_h], i_h
        else:
            line, i = lines[i_t][::-1], i_t
        left[i] = False
        out.append(line)
        pos = line[-1]
    return out
