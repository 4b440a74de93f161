"""Line geometry shared by the fill patterns: line parts of a geometry, areas without slivers."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from frep.contours import polygons_of

__all__ = ["SLIVER_AREA", "segments_of", "without_slivers"]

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
    out = []
    for g in shapely.get_parts(geom):
        if isinstance(g, LineString):
            if g.length > 1e-6:
                out.append(np.asarray(g.coords)[:, :2])
        elif hasattr(g, "geoms"):
            out.extend(segments_of(g))
    return out
