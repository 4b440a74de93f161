"""Perimeters: closed loops by inward offsets of a layer region."""

from __future__ import annotations

import numpy as np
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from slicer.toolpaths import Feature, Path

__all__ = ["loops_of", "plan_perimeters", "polygons_of"]


def polygons_of(geom: BaseGeometry) -> list[Polygon]:
    """The polygons of any shapely geometry (empty list for empty or non-areal)."""
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    if isinstance(geom, MultiPolygon):
        return list(geom.geoms)
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]


def loops_of(geom: BaseGeometry, feature: Feature, width: float) -> list[Path]:
    """Every ring of ``geom`` as a closed path: outer rings CCW, holes CW."""
    out = []
    for poly in polygons_of(geom):
        poly = orient(poly, sign=1.0)
        for ring in (poly.exterior, *poly.interiors):
            pts = np.asarray(ring.coords)[:-1, :2]
            if len(pts) >= 3:
                out.append(Path(feature, pts, True, width))
    return out


def plan_perimeters(region: Polygon, count: int, width: float) -> tuple[list[Path], BaseGeometry]:
    """Perimeter loops of ``region`` and the area left inside them.

    The external loop runs half a width inside the contour, so the printed edge
    lies on the model's surface; each further loop is one width further in.

    Returns
    -------
    paths : list of Path
        Innermost loops first, external loops last (the outer surface is laid
        against already printed material).
    inner : shapely geometry
        The area inside the innermost loop's extrusion, for infill.
    """
    paths_by_depth: list[list[Path]] = []
    for k in range(count):
        ring_area = region.buffer(-(0.5 + k) * width, join_style="mitre", mitre_limit=3.0)
        if ring_area.is_empty:
            break
        feature = Feature.EXTERNAL_PERIMETER if k == 0 else Feature.PERIMETER
        paths_by_depth.append(loops_of(ring_area, feature, width))
    inner = region.buffer(-count * width, join_style="mitre", mitre_limit=3.0)
    paths = [p for depth in reversed(paths_by_depth) for p in depth]
    return paths, inner
