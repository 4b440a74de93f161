"""Sampled fields to closed contours, and contours to nested, oriented polygons."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient
from skimage import measure

__all__ = ["grid_contours", "rings_to_polygons"]


def grid_contours(values: np.ndarray, x0: float, y0: float, pitch: float) -> list[np.ndarray]:
    """Closed zero-level rings of a sampled field, with sub-sample (linear) accuracy.

    Parameters
    ----------
    values : (ny, nx) float
        Field samples, ``values[j, i]`` at ``(x0 + i * pitch, y0 + j * pitch)``; the
        border must be outside (< 0) so every ring closes.
    x0, y0, pitch : float
        Grid origin and spacing in millimetres.

    Returns
    -------
    list of (m, 2) float
        Rings in millimetres, first point repeated at the end.
    """
    rings = []
    # Inside (>= 0) samples are connected diagonally, matching the polygon
    # reading of ambiguous saddle cells: two inside corners joined.
    for c in measure.find_contours(values, 0.0, fully_connected="high"):
        if len(c) < 4:
            continue
        ring = np.column_stack((x0 + c[:, 1] * pitch, y0 + c[:, 0] * pitch))
        rings.append(ring)
    return rings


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
