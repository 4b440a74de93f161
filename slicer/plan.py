"""Stage 2: layer regions to toolpaths (perimeters, skins, infill, skirt, order)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from slicer.infill import hatch
from slicer.layers import LayerStack
from slicer.perimeters import loops_of, plan_perimeters
from slicer.settings import Process
from slicer.toolpaths import Feature, Island, LayerPlan, Path, ToolpathStack

__all__ = ["plan_layers", "skin_areas"]

Progress = Callable[[int, int], None]
_EMPTY = Polygon()


def _union(polys: Sequence[Polygon]) -> BaseGeometry:
    return shapely.union_all(list(polys)) if polys else _EMPTY


def skin_areas(regions: list[BaseGeometry], i: int, top: int,
               bottom: int) -> tuple[BaseGeometry, BaseGeometry]:
    """Areas of layer ``i`` that must be solid: (exposed to the top, solid in all).

    A point is solid when any of the ``top`` layers above or ``bottom`` layers below
    lacks it (layers outside the stack are empty). The first result is the part
    with nothing directly above (printed as top solid infill).
    """
    here = regions[i]
    n = len(regions)

    def covered(ks: range) -> BaseGeometry:
        acc = here
        for k in ks:
            if k < 0 or k >= n:
                return _EMPTY
            acc = acc.intersection(regions[k])
        return acc

    above = covered(range(i + 1, i + 1 + top)) if top else here
    below = covered(range(i - bottom, i)) if bottom else here
    solid = here.difference(above.intersection(below))
    exposed = here.difference(regions[i + 1]) if i + 1 < n else here
    return exposed.intersection(solid) if top else _EMPTY, solid


def _island_paths(region: Polygon, solid: BaseGeometry, exposed: BaseGeometry,
                  proc: Process, index: int, start: tuple[float, float]) -> list[Path]:
    w = proc.extrusion_width
    paths, inner = plan_perimeters(region, proc.perimeters, w)
    if inner.is_empty:
        return paths
    angle = proc.infill_angle + 90.0 * (index % 2)
    last = paths[-1].points[0] if paths else np.asarray(start)
    top_area = inner.intersection(exposed)
    solid_area = inner.intersection(solid).difference(top_area)
    sparse_area = inner.difference(solid)
    pos = (float(last[0]), float(last[1]))
    out = list(paths)
    for area, feature, spacing in (
        (solid_area, Feature.SOLID_INFILL, w),
        (top_area, Feature.TOP_SOLID_INFILL, w),
        (sparse_area, Feature.INTERNAL_INFILL,
         w / proc.infill_density if proc.infill_density > 0 else 0.0),
    ):
        lines = hatch(area, spacing, angle, feature, w, pos)
        if lines:
            out.extend(lines)
            pos = (float(lines[-1].points[-1][0]), float(lines[-1].points[-1][1]))
    return out


def _skirt(stack: LayerStack, proc: Process) -> tuple[Path, ...]:
    if proc.skirt_loops == 0 or not stack.layers or not stack.layers[0].regions:
        return ()
    hull = MultiPolygon(list(stack.layers[0].regions)).convex_hull
    w = proc.extrusion_width
    loops = []
    for k in range(proc.skirt_loops):
        ring = hull.buffer(proc.skirt_distance + w / 2 + k * w, quad_segs=8)
        loops.extend(loops_of(ring, Feature.SKIRT, w))
    return tuple(reversed(loops))  # outermost first, towards the part


def _order_regions(regions: Sequence[Polygon], pos: tuple[float, float]) -> list[Polygon]:
    left = list(regions)
    out = []
    while left:
        dists = [r.exterior.distance(shapely.Point(pos)) for r in left]
        r = left.pop(int(np.argmin(dists)))
        out.append(r)
        c = r.exterior.coords[0]
        pos = (c[0], c[1])
    return out


def _with_seams(paths: list[Path], pos: tuple[float, float]) -> list[Path]:
    """Start each closed loop at its vertex nearest the nozzle (the "nearest" seam)."""
    out = []
    cur = np.asarray(pos, dtype=float)
    for p in paths:
        if p.closed:
            k = int(np.argmin(np.hypot(*(p.points - cur).T)))
            p = Path(p.feature, np.roll(p.points, -k, axis=0), True, p.width)
            cur = p.points[0]
        else:
            cur = p.points[-1]
        out.append(p)
    return out


def plan_layers(stack: LayerStack, proc: Process, progress: Progress | None = None,
                ) -> ToolpathStack:
    """Turn every layer's regions into ordered toolpaths."""
    regions = [_union(layer.regions) for layer in stack.layers]
    plans = []
    pos = (0.0, 0.0)
    for i, layer in enumerate(stack.layers):
        exposed, solid = skin_areas(regions, i, proc.top_layers, proc.bottom_layers)
        skirt = _skirt(stack, proc) if i == 0 else ()
        if skirt:
            pos = tuple(skirt[-1].points[0])  # type: ignore[assignment]
        islands = []
        for region in _order_regions(layer.regions, pos):
            paths = _with_seams(_island_paths(region, solid, exposed, proc, i, pos), pos)
            if paths:
                islands.append(Island(region, tuple(paths)))
                end = paths[-1].points[-1 if not paths[-1].closed else 0]
                pos = (float(end[0]), float(end[1]))
        plans.append(LayerPlan(layer.index, layer.z, layer.height, skirt, tuple(islands)))
        if progress is not None:
            progress(i + 1, len(stack.layers))
    return ToolpathStack(tuple(plans))
