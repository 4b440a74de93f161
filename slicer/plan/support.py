"""FDM support: overhangs steeper than a threshold, grown down to the bed or the model."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from frep.contours import polygons_of
from slicer.parallel import Job, Workers, as_executor
from slicer.plan.infill import order_lines
from slicer.plan.lines import SLIVER_AREA
from slicer.plan.support_lines import scan_rows
from slicer.plan.toolpaths import Feature, Island, Path
from slicer.plan.walls import opening
from slicer.settings.fdm import Process

__all__ = ["SupportColumns", "SupportLayer", "iter_support", "overhangs", "plan_support",
           "support_columns", "support_islands"]

_EMPTY = Polygon()
_MITRE = {"cap_style": shapely.BufferCapStyle.round, "join_style": shapely.BufferJoinStyle.mitre,
          "mitre_limit": 3.0}

#: Support outlines are kept within this distance (mm) of the exact ones: the
#: model's contours carry a vertex per sampling pitch, which support, held
#: ``support_xy_gap`` away, has no use for, and every offset pays for (at 0.05
#: rather than 0.02 mm the Rind's support areas have 31% fewer vertices and
#: their clean-up costs a fifth less). The model's outline and the support's are
#: both simplified, so the model is grown by twice this: support keeps at least
#: its gap, and on average this much more.
TOLERANCE = 0.05

#: A new overhang is closed with the column within this many closing radii of it:
#: a gap narrower than two radii between them lies within two radii of the
#: overhang, and the margin keeps the closing's erosion off the cut.
_NEAR = 2.5


@dataclass(frozen=True)
class SupportLayer:
    """One layer's support: the sparse body and the dense interface under the model."""

    body: BaseGeometry
    interface: BaseGeometry


def overhangs(regions: list[BaseGeometry], height: float | Sequence[float],
              angle: float) -> list[BaseGeometry]:
    """The part of each layer that overhangs more than ``angle`` degrees from vertical.

    A point of layer ``i`` overhangs when it lies farther than ``height tan(angle)``
    outside layer ``i - 1``; the result is the part of layer ``i`` outside layer
    ``i - 1`` within that distance of such points. The first layer sits on the bed.
    ``height`` is one height for all layers (mm) or each layer's own.
    """
    heights = [height] * len(regions) if isinstance(height, int | float) else list(height)
    out: list[BaseGeometry] = [_EMPTY]
    for h, below, here in zip(heights[1:], regions[:-1], regions[1:], strict=True):
        reach = h * math.tan(math.radians(angle))
        steep = here.difference(below.buffer(reach)) if not here.is_empty else _EMPTY
        if steep.is_empty:
            out.append(_EMPTY)
            continue
        # The whole unsupported band next to a steep edge, from the edge below out:
        # the bands of successive layers then meet, and columns are solid.
        out.append(steep.buffer(reach * 1.01).intersection(here.difference(below)))
    return out


def _simplified(area: BaseGeometry) -> BaseGeometry:
    """``area`` within :data:`TOLERANCE`, with fewer vertices; as it is if simplifying
    would make it invalid (parts that touch can cross once moved)."""
    simple = area.simplify(TOLERANCE, preserve_topology=False)
    return simple if simple.is_valid else area


def _opened(area: BaseGeometry, radius: float) -> BaseGeometry:
    """:func:`opening` of ``area``, made valid where GEOS's offset of a simplified
    outline crosses itself (seen on the Rind's columns)."""
    out = opening(area, radius)
    return out if out.is_valid else shapely.make_valid(out)


def _closed(area: BaseGeometry, radius: float) -> BaseGeometry:
    """``area`` with its notches and holes narrower than ``2 radius`` filled (dilate,
    then erode)."""
    return area.buffer(radius, **_MITRE).buffer(-radius, **_MITRE)


def _joined(column: BaseGeometry, overhang: BaseGeometry, radius: float) -> BaseGeometry:
    """``column`` and ``overhang`` as one area, closed by ``radius`` where they meet.

    The column was closed when each earlier overhang joined it, so new notches
    and holes narrower than ``2 radius`` can only lie between it and the new
    overhang: only the column's part near the overhang is closed with it, not
    the whole column again (which grows with every layer).
    """
    if column.is_empty:
        return _closed(overhang, radius)
    # Coarse arcs do: they cut inside the round zone by under a tenth of its radius.
    near = column.intersection(overhang.buffer(_NEAR * radius, quad_segs=2))
    return column.union(_closed(near.union(overhang), radius))


def _union(geoms: list[BaseGeometry]) -> BaseGeometry:
    geoms = [g for g in geoms if not g.is_empty]
    return shapely.union_all(geoms) if geoms else _EMPTY


@dataclass(frozen=True)
class SupportColumns:
    """Where support stands in every layer of a stack, before it is cleaned up.

    The columns need every layer above them, so they are found for the whole
    stack at once; :meth:`layer` then makes one layer's body and interface (the
    costly part, thin pieces removed), so a stack printed as it is planned pays
    for each layer only when it gets there.
    """

    areas: tuple[BaseGeometry, ...]
    regions: tuple[BaseGeometry, ...]
    gap: int
    proc: Process

    def layer(self, k: int) -> SupportLayer:
        """Layer ``k``'s support: the top ``support_interface_layers`` under the model
        are the dense interface, the rest the sparse body."""
        r = self.proc.extrusion_width / 2
        area = _opened(self.areas[k], r)
        if area.is_empty:
            return SupportLayer(_EMPTY, _EMPTY)
        lo = k + 1 + self.gap
        above = _union(list(self.regions[lo:lo + self.proc.support_interface_layers]))
        interface = _opened(area.intersection(above), r) if not above.is_empty else _EMPTY
        body = _opened(area.difference(interface), r) if not interface.is_empty else area
        return SupportLayer(body, interface)


def support_columns(regions: Sequence[BaseGeometry], height: float | Sequence[float],
                    proc: Process) -> SupportColumns:
    """Support columns per layer, bottom up (empty when ``proc.support_material`` is ``none``).

    Columns hang below every overhang, ``support_z_gap`` (in whole layers) under
    it, and stop where they meet the model (``everywhere``). A column is closed
    by half a line width as each layer's overhang joins it: the overhangs of
    successive layers meet in a staircase, whose notches and slivers between
    steps no support line prints, and which made every later offset of the
    column several times slower. With ``build-plate``, a column that would
    meet the model anywhere below is dropped. Support keeps
    ``support_xy_gap`` plus half a line from the model in every layer within the
    z gap, so no support line overlaps the model. ``height`` is the layer height
    (mm), or each layer's own when they vary: overhangs are judged by each
    layer's, the gap counted in layers of the median height.
    """
    n = len(regions)
    typical = height if isinstance(height, int | float) else float(np.median(height))
    gap = round(proc.support_z_gap / typical)
    if proc.support_material == "none" or n == 0:
        return SupportColumns((_EMPTY,) * n, tuple(regions), gap, proc)
    w = proc.extrusion_width
    over = overhangs(list(regions), height, proc.support_angle)
    clear = proc.support_xy_gap + w / 2
    areas: list[BaseGeometry] = [_EMPTY] * n
    col: BaseGeometry = _EMPTY
    for k in range(n - 1, -1, -1):
        j = k + 1 + gap
        if j < n and not over[j].is_empty:
            col = _joined(col, over[j], w / 2)
        if col.is_empty:
            continue
        col = col.difference(regions[k])  # a column ends on the model
        near = _simplified(_union(list(regions[max(0, k - gap):k + gap + 1])))
        areas[k] = _simplified(col.difference(near.buffer(clear + 2 * TOLERANCE)))
    if proc.support_material == "build-plate":
        shadow: BaseGeometry = _EMPTY
        for k in range(n):
            shadow = shadow.union(regions[k]) if not regions[k].is_empty else shadow
            if not areas[k].is_empty:
                areas[k] = _simplified(areas[k].difference(
                    _simplified(shadow).buffer(clear + 2 * TOLERANCE)))
    return SupportColumns(tuple(areas), tuple(regions), gap, proc)


def iter_support(columns: SupportColumns,
                 workers: Workers = None) -> Iterator[SupportLayer]:
    """Every layer's support, bottom up, made by ``workers`` ahead of the reader.

    Layers do not depend on each other once the columns are known, so other
    processes (``workers``: an executor or a number of local processes; default
    one per core) make them while the planner works on the layers below; the
    result does not depend on ``workers``. Local processes inherit the columns
    by the fork; a cluster's workers get them once each. Closing the iterator
    stops the work.
    """
    job = Job(_support_layer, columns, min_per_worker=4)
    return as_executor(workers).map(job, range(len(columns.areas)))


def _support_layer(columns: SupportColumns, k: int) -> SupportLayer:
    return columns.layer(k)


def plan_support(regions: list[BaseGeometry], height: float, proc: Process) -> list[SupportLayer]:
    """Support areas per layer, bottom up: :func:`support_columns`, every layer made."""
    columns = support_columns(regions, height, proc)
    return [columns.layer(k) for k in range(len(regions))]


def _travel_outline(poly: Polygon, width: float) -> Polygon:
    """``poly`` within a third of ``width``, as the outline the G-code's travel keeps to.

    Support's outlines step like the overhangs above them, a vertex every few
    tenths of a millimetre, and the travel areas (the outline grown and shrunk)
    cost more than the support's lines: simplified, they cost half (the Rind).
    The lines are cut to the exact area; travel near the outline stays at least
    ``support_xy_gap`` less a third of a line from the model.
    """
    simple = poly.simplify(width / 3, preserve_topology=False)  # ten times faster
    return simple if isinstance(simple, Polygon) and simple.is_valid and not simple.is_empty \
        else poly


def support_islands(layer: SupportLayer, proc: Process, index: int, width: float,
                    start: tuple[float, float]) -> list[Island]:
    """Support paths of one layer, by connected area, in print order.

    The body is hatched at ``support_spacing`` (``grid``: both directions); the
    interface at ``support_interface_spacing``, across the body's lines. Each
    island's outline is its area simplified (:func:`_travel_outline`).
    """
    out = []
    pos = (float(start[0]), float(start[1]))
    for geom, feature in ((layer.body, Feature.SUPPORT),
                          (layer.interface, Feature.SUPPORT_INTERFACE)):
        if feature is Feature.SUPPORT:
            angles = [0.0, 90.0] if proc.support_pattern == "grid" else [0.0]
            spacing = proc.support_spacing
        else:
            angles = [90.0 if index % 2 == 0 else 0.0]
            spacing = proc.support_interface_spacing
        for poly in polygons_of(geom):
            if poly.area <= SLIVER_AREA:
                continue
            rows = [seg for a in angles for seg in scan_rows(poly, spacing, a)]
            lines = order_lines(rows, pos)
            if lines:
                out.append(Island(_travel_outline(poly, width),
                                  tuple(Path(feature, ln, False, width) for ln in lines)))
                pos = (float(lines[-1][-1][0]), float(lines[-1][-1][1]))
    return out
