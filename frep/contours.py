"""Planar contours: rings nested into oriented polygons with holes, and the polygons of any geometry."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

__all__ = ["polygons_of", "rings_to_polygons"]


def polygons_of(geom: BaseGeometry) -> list[Polygon]:
    """The polygons of any shapely geometry (empty list for empty or non-areal)."""
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    if isinstance(geom, MultiPolygon):
        return list(geom.geoms)
    out: list[Polygon] = []
    for g in getattr(geom, "geoms", []):
        out.extend(polygons_of(g))
    return out


def rings_to_polygons(rings: list[np.ndarray]) -> list[Polygon]:
    """Nest rings by containment into polygons with holes, outer CCW and holes CW.

    A ring inside an even number of others bounds a solid; inside an odd number, a
    hole of the smallest ring around it.
    """
    polys: list[Polygon] = []
    for ring in rings:
        p = Polygon(ring)
        if p.area <= 0:
            continue
        polys.extend([p] if p.is_valid else _repair(p))
    if not polys:
        return []
    order = sorted(range(len(polys)), key=lambda i: -polys[i].area)
    polys = [polys[i] for i in order]
    tree = shapely.STRtree(polys)
    reps = [shapely.Point(p.exterior.coords[0]) for p in polys]
    parent = [-1] * len(polys)
    depth = [0] * len(polys)
    for i, pt in enumerate(reps):
        # Candidates are larger (earlier) rings whose area holds this ring's point.
        cands = [int(j) for j in tree.query(pt) if j < i and polys[int(j)].contains(pt)]
        if cands:
            j = max(cands)  # the smallest enclosing ring comes last in area order
            parent[i] = j
            depth[i] = depth[j] + 1
    result = []
    for i, p in enumerate(polys):
        if depth[i] % 2 == 0:
            holes = [polys[k].exterior.coords for k in range(len(polys)) if parent[k] == i]
            result.append(orient(Polygon(p.exterior.coords, holes), sign=1.0))
    return result


def _repair(p: Polygon) -> list[Polygon]:
    """Split a self-touching ring (from a degenerate saddle) into valid pieces."""
    fixed = shapely.make_valid(p)
    return [g for g in getattr(fixed, "geoms", [fixed]) if isinstance(g, Polygon) and g.area > 0]
