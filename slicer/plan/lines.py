"""Line geometry shared by the fill patterns: line parts of a geometry, areas without slivers."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from frep.contours import polygons_of

__all__ = ["SLIVER_AREA", "line_parts", "segments_of", "without_slivers"]

#: Polygons with less area (mm^2) than this are slivers, not areas to fill.
SLIVER_AREA = 1e-6


def _joined(parts: list[Polygon]) -> BaseGeometry:
    return shapely.MultiPolygon(parts) if len(parts) > 1 else parts[0]


def without_slivers(area: BaseGeometry) -> BaseGeometry:
    """``area`` without its zero-area slivers (rings that go out and back, which
    differences of nearly equal areas leave): GEOS clips a line to one at the
    line's whole length."""
    parts = [g for g in polygons_of(area) if g.area > SLIVER_AREA]
    return _joined(parts) if parts else Polygon()


def segments_of(geom: BaseGeometry) -> list[np.ndarray]:
    """Every line part of ``geom`` as an (n, 2) array (points and empty parts dropped)."""
    if geom.is_empty:
        return []
    return [seg for _, seg in line_parts(np.array([geom]))]


def line_parts(geoms: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """The line parts of each of ``geoms`` (g,) as (index into ``geoms``, (n, 2) array),
    in order, points and empty parts dropped: :func:`segments_of` of every one,
    read in a few calls for all (one per part costs more than the clipping)."""
    parts, which = shapely.get_parts(geoms, return_index=True)
    kinds = shapely.get_type_id(parts)
    if (kinds >= 4).any():  # collections within collections: part by part
        return [(int(i), seg) for i, g in zip(which, parts, strict=True)
                for seg in _nested(g)]
    keep = ((kinds == 1) | (kinds == 2)) & (shapely.length(parts) > 1e-6)
    if not keep.any():
        return []
    coords, k = shapely.get_coordinates(parts[keep], return_index=True)
    cuts = [0, *(np.flatnonzero(k[1:] != k[:-1]) + 1).tolist(), len(coords)]
    return [(int(i), coords[a:b]) for i, a, b in zip(which[keep], cuts[:-1], cuts[1:], strict=True)]


def _nested(g: BaseGeometry) -> list[np.ndarray]:
    if isinstance(g, LineString):
        return [np.asarray(g.coords)[:, :2]] if g.length > 1e-6 else []
    if hasattr(g, "geoms"):
        return [seg for sub in g.geoms for seg in _nested(sub)]
    return []
