"""Toolpath artifacts: extrusion paths by feature type, grouped by island and layer."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

__all__ = ["Feature", "Island", "LayerPlan", "Path", "ToolpathStack"]


class Feature(enum.Enum):
    """What a path prints; the value is the ``;TYPE:`` annotation G-code viewers read."""

    EXTERNAL_PERIMETER = "External perimeter"
    PERIMETER = "Perimeter"
    INTERNAL_INFILL = "Internal infill"
    SOLID_INFILL = "Solid infill"
    TOP_SOLID_INFILL = "Top solid infill"
    OVERHANG_PERIMETER = "Overhang perimeter"
    GAP_FILL = "Gap fill"
    BRIDGE_INFILL = "Bridge infill"
    SUPPORT = "Support material"
    SUPPORT_INTERFACE = "Support material interface"
    SKIRT = "Skirt/Brim"


@dataclass(frozen=True, eq=False)
class Path:
    """One extrusion polyline.

    ``points`` is (n, 2) float in bed millimetres; a closed path returns to its first
    point after the last. ``width`` is the extrusion width, mm. ``area`` is the
    bead's cross-section in mm^2 when it is not the flat bead of ``width`` and the
    layer height (a bridge is a round bead), else 0.
    """

    feature: Feature
    points: np.ndarray
    closed: bool
    width: float
    area: float = 0.0

    @property
    def length(self) -> float:
        """Extruded length in mm, closing segment included."""
        pts = self.points
        if self.closed:
            pts = np.vstack((pts, pts[:1]))
        return float(np.hypot(*np.diff(pts, axis=0).T).sum())


@dataclass(frozen=True, eq=False)
class Island:
    """A connected solid region of a layer and its paths in print order."""

    outline: Polygon
    paths: tuple[Path, ...]


@dataclass(frozen=True, eq=False)
class LayerPlan:
    """Everything printed on one layer: skirt and brim first, support, then the islands.

    ``support`` holds the support islands (printed before the part, whose
    overhangs they carry); ``narrow`` the parts of the layer's regions
    narrower than one extrusion width, which walls cannot fill as designed;
    ``floating`` counts the islands that start here with nothing below them
    (no layer, no support): they would be printed in mid-air.
    """

    index: int
    z: float
    height: float
    skirt: tuple[Path, ...]
    islands: tuple[Island, ...]
    support: tuple[Island, ...] = ()
    narrow: tuple[Polygon, ...] = ()
    floating: int = 0


@dataclass(frozen=True, eq=False)
class ToolpathStack:
    """The toolpaths of every layer, bottom up."""

    layers: tuple[LayerPlan, ...]
