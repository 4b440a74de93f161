"""Infill: parallel lines clipped to an area (rectilinear, monotonic), line ordering, patterns."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry.base import BaseGeometry

from slicer.plan import patterns as ip
from slicer.plan.lines import line_parts, without_slivers
from slicer.plan.toolpaths import Feature, Path

__all__ = ["fill_pattern", "hatch", "hatch_rows", "order_lines"]

def hatch_rows(area: BaseGeometry, spacing: float, angle: float) -> list[tuple[int, np.ndarray]]:
    """Lines ``spacing`` mm apart at ``angle`` degrees clipped to ``area``, with their row.

    Lines lie on a grid fixed in bed coordinates (multiples of ``spacing`` across
    the direction), so sparse infill stacks from layer to layer. Each (2, 2) line
    runs in the direction of ``angle``; its row counts across.
    """
    if area.is_empty or spacing <= 0:
        return []
    area = without_slivers(area)
    if area.is_empty:
        return []
    rotated = affinity.rotate(area, -angle, origin=(0, 0))
    x0, y0, x1, y1 = rotated.bounds
    k0, k1 = math.floor(y0 / spacing), math.ceil(y1 / spacing)
    ks = np.arange(k0, k1 + 1)
    ks = ks[(ks * spacing > y0) & (ks * spacing < y1)]
    if ks.size == 0:
        return []
    ends = np.zeros((ks.size, 2, 2))  # each row's line from x0 - 1 to x1 + 1, in one call
    ends[:, 0, 0], ends[:, 1, 0] = x0 - 1, x1 + 1
    ends[:, :, 1] = (ks * spacing)[:, None]
    lines = shapely.linestrings(ends)
    clipped = shapely.intersection(lines, rotated)
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    rot = np.array([[c, s], [-s, c]])
    return [(int(ks[i]), seg @ rot) for i, seg in line_parts(clipped)]


def hatch(area: BaseGeometry, spacing: float, angle: float, feature: Feature,
          width: float, start: tuple[float, float] = (0.0, 0.0), *,
          monotonic: bool = False, area_mm2: float = 0.0) -> list[Path]:
    """Parallel lines over ``area`` as paths: nearest-first, or ``monotonic``.

    Monotonic order prints the lines strictly across the area, row after row
    (alternating direction), so each line is laid against the one printed just
    before it and top surfaces look uniform.
    """
    rows = hatch_rows(area, spacing, angle)
    if not rows:
        return []
    if monotonic:
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        rows.sort(key=lambda r: (r[0], float(r[1][0] @ (c, s))))
        if rows and _dist(rows[-1][1][-1], start) < _dist(rows[0][1][0], start):
            rows.reverse()
        arrays = []
        for n, (_, seg) in enumerate(rows):
            arrays.append(seg if n % 2 == 0 else seg[::-1])
    else:
        arrays = order_lines([r[1] for r in rows], start)
    return [Path(feature, a, False, width, area_mm2) for a in arrays]


def _dist(p: np.ndarray, q: tuple[float, float]) -> float:
    return math.hypot(float(p[0]) - q[0], float(p[1]) - q[1])


def order_lines(lines: list[np.ndarray], start: tuple[float, float]) -> list[np.ndarray]:
    """Greedy nearest-end ordering: each next line starts at the end nearest the nozzle."""
    if not lines:
        return []
    n = len(lines)
    # Heads then tails, by coordinate: one distance call a step for both ends.
    ends = np.array([ln[0] for ln in lines] + [ln[-1] for ln in lines])
    xs, ys = ends[:, 0].copy(), ends[:, 1].copy()
    px, py = float(start[0]), float(start[1])
    out = []
    for _ in range(n):
        # The first nearest end: a head before a tail at the same distance. Lines
        # taken are moved to infinity, out of reach.
        j = int(np.argmin(np.hypot(xs - px, ys - py)))
        i = j if j < n else j - n
        line = lines[i] if j < n else lines[i][::-1]
        xs[i] = xs[n + i] = np.inf
        out.append(line)
        px, py = float(line[-1][0]), float(line[-1][1])
    return out


def fill_pattern(area: BaseGeometry, pattern: str, density: float, width: float,
                 angle: float, layer: int, z: float, start: tuple[float, float],
                 feature: Feature = Feature.INTERNAL_INFILL, *,
                 spacing: float | None = None) -> list[Path]:
    """Sparse infill of ``area`` in ``pattern`` at ``density`` (0..1 of the area covered).

    Lines of ``width`` each fill a band ``spacing`` mm wide (their bead spacing,
    :func:`slicer.plan.flow.bead_spacing`; ``width`` when not given). Line
    spacings are chosen so that the bands cover ``density`` of the area:
    ``spacing / density`` for one family of parallel lines, ``k`` times that for
    ``k`` families (grid, triangles); honeycomb and gyroid by their line length
    per unit area. At density 1 the lines of one family abut.
    """

    area = without_slivers(area)
    if area.is_empty or density <= 0:
        return []
    band = width if spacing is None else spacing
    if pattern == "rectilinear":
        return hatch(area, band / density, angle + 90.0 * (layer % 2), feature, width, start)
    if pattern in ("grid", "triangles"):
        k = 2 if pattern == "grid" else 3
        rows: list[np.ndarray] = []
        for j in range(k):
            rows.extend(seg for _, seg in hatch_rows(area, k * band / density,
                                                     angle + j * 180.0 / k))
        return [Path(feature, a, False, width) for a in order_lines(rows, start)]
    if pattern == "concentric":
        loops = ip.concentric(area, band / density)
        return [Path(feature, p, True, width) for p in ip.order_loops(loops, start)]
    if pattern == "honeycomb":
        lines = ip.honeycomb(area, band, density)
    else:
        lines = ip.gyroid(area, band, density, z)
    return [Path(feature, a, False, width) for a in order_lines(lines, start)]
