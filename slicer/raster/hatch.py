"""Scan vectors for a powder-bed layer: beam-compensated contours and hatch lines."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from frep.contours import polygons_of

__all__ = ["LayerScan", "hatch_angle", "hatch_lines", "offset_regions", "scan_layer"]


@dataclass(frozen=True)
class LayerScan:
    """One layer's vectors (bed coordinates, mm).

    ``contours`` are closed rings (first point repeated) with a CLI direction:
    1 for outer contours (counter-clockwise), 0 for holes (clockwise).
    ``hatches`` is (n, 4): start x, start y, end x, end y.
    """

    contours: tuple[tuple[np.ndarray, int], ...]
    hatches: np.ndarray
    regions: tuple[Polygon, ...]


def hatch_angle(layer: int, first: float, step: float) -> float:
    """Hatch direction of ``layer`` in degrees, in [0, 180)."""
    return (first + layer * step) % 180.0


def offset_regions(regions: list[Polygon], inset: float) -> list[Polygon]:
    """``regions`` shrunk by ``inset`` mm, oriented (outer CCW, holes CW); vanished ones go."""
    out: list[Polygon] = []
    for p in regions:
        # Round joins: the erosion by a disc, the path of a beam touching the surface.
        q = p.buffer(-inset, quad_segs=8) if inset else p
        out.extend(orient(r, sign=1.0) for r in polygons_of(q) if r.area > 0)
    return out


def hatch_lines(regions: list[Polygon], spacing: float, angle: float,
                stripe: float = 0.0) -> np.ndarray:
    """Parallel lines ``spacing`` apart at ``angle`` degrees, clipped to ``regions``.

    Lines lie on a lattice fixed in the bed frame (``(k + 1/2) spacing`` from the origin
    across the hatch direction), so layers with the same angle repeat it. Consecutive
    lines run in opposite directions. With ``stripe`` > 0 the regions are cut into
    stripes that wide across the lines, hatched stripe by stripe.

    Returns
    -------
    (n, 4) float64
        Segments ``(x0, y0, x1, y1)`` in scan order.
    """
    if not regions:
        return np.zeros((0, 4))
    area = MultiPolygon(regions) if len(regions) > 1 else regions[0]
    # Rotate the regions so that the hatches run along x, hatch, rotate back.
    rot = affinity.rotate(area, -angle, origin=(0.0, 0.0))
    xmin, ymin, xmax, ymax = rot.bounds
    k0 = math.floor(ymin / spacing - 0.5)
    k1 = math.ceil(ymax / spacing - 0.5)
    ys = (np.arange(k0, k1 + 1) + 0.5) * spacing
    if stripe > 0:
        m0, m1 = math.floor(xmin / stripe), math.ceil(xmax / stripe)
        bands = [(m * stripe, (m + 1) * stripe) for m in range(m0, m1)]
    else:
        bands = [(xmin - 1.0, xmax + 1.0)]
    segs: list[np.ndarray] = []
    flip = False
    shapely.prepare(rot)
    for a, b in bands:
        lines = shapely.linestrings([[[a, y], [b, y]] for y in ys])
        for piece in shapely.intersection(lines, rot):
            for line in getattr(piece, "geoms", [piece]):
                if not isinstance(line, LineString) or line.is_empty or line.length <= 0:
                    continue
                c = np.asarray(line.coords)[[0, -1]]
                segs.append(c[::-1].ravel() if flip else c.ravel())
                flip = not flip
    if not segs:
        return np.zeros((0, 4))
    s = np.array(segs)
    t = math.radians(angle)
    cos, sin = math.cos(t), math.sin(t)
    out = np.empty_like(s)
    out[:, 0::2] = s[:, 0::2] * cos - s[:, 1::2] * sin
    out[:, 1::2] = s[:, 0::2] * sin + s[:, 1::2] * cos
    return out


def scan_layer(regions: list[Polygon], index: int, *, beam_diameter: float,
               contour_offset: float, spacing: float, angle: float, angle_step: float,
               stripe: float = 0.0) -> LayerScan:
    """Contours offset inward by the beam radius (plus ``contour_offset``) and hatches
    filling them, at the angle of layer ``index``."""
    inner = offset_regions(regions, beam_diameter / 2 + contour_offset)
    contours: list[tuple[np.ndarray, int]] = []
    for p in inner:
        contours.append((np.asarray(p.exterior.coords), 1))
        contours.extend((np.asarray(h.coords), 0) for h in p.interiors)
    hatches = hatch_lines(inner, spacing, hatch_angle(index, angle, angle_step), stripe)
    return LayerScan(tuple(contours), hatches, tuple(inner))
