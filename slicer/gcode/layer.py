"""G-code of one layer: features at their speeds, travel with combing, minimum layer time."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from slicer.gcode.moves import Nozzle, Writer, bed_temp, nozzle_temp
from slicer.gcode.segments import Segments, layer_segments
from slicer.gcode.travel import comb_route
from slicer.plan.toolpaths import Feature, Island, LayerPlan, Path
from slicer.settings.fdm import Profile


def _speed(profile: Profile, feature: Feature, first_layer: bool) -> float:
    sp = profile.speed
    v = {
        Feature.EXTERNAL_PERIMETER: sp.external_perimeter,
        Feature.PERIMETER: sp.perimeter,
        Feature.OVERHANG_PERIMETER: sp.bridge,
        Feature.INTERNAL_INFILL: sp.infill,
        Feature.SOLID_INFILL: sp.solid_infill,
        Feature.TOP_SOLID_INFILL: sp.top_solid_infill,
        Feature.GAP_FILL: sp.gap_fill,
        Feature.BRIDGE_INFILL: sp.bridge,
        Feature.SUPPORT: sp.support,
        Feature.SUPPORT_INTERFACE: sp.support_interface,
        Feature.SKIRT: sp.skirt,
    }[feature]
    return min(v, sp.first_layer) if first_layer else v


@dataclass
class _Area:
    """Where travel needs no retraction (the island and half a line around it), and
    the island shrunk by a line width, whose rings combed travel follows."""

    allowed: BaseGeometry
    route: Polygon | None


def _travel_area(island: Island | None, w: float) -> _Area | None:
    if island is None:
        return None
    allowed = island.outline.buffer(w / 2)
    shapely.prepare(allowed)
    inner = island.outline.buffer(-w).simplify(w / 4)
    parts = [g for g in shapely.get_parts(inner) if isinstance(g, Polygon) and not g.is_empty]
    route = max(parts, key=lambda g: g.area) if parts else None
    return _Area(allowed, route)


@dataclass
class _LayerWork:
    """What writing a layer needs at any speed: its paths in print order as arrays,
    the travel areas, and whether the straight travel into each path stays inside
    (``inside[p]``, for the nozzle at the end of the path before, ``None`` when the
    travel needs no such test); comb routes found are kept for a slowed-down rewrite."""

    groups: list[tuple[_Area | None, range]]
    paths: list[Path]
    segs: Segments
    inside: list[bool | None]
    routes: dict[int, tuple[tuple[float, float], np.ndarray | None]]


def _layer_work(plan: LayerPlan, profile: Profile, w: float) -> _LayerWork:
    groups, paths, inside = [], [], []
    for island, group in [(None, plan.skirt)] + [(isl, isl.paths)
                                                 for isl in (*plan.support, *plan.islands)]:
        groups.append((_travel_area(island, w), range(len(paths), len(paths) + len(group))))
        paths.extend(group)
    segs = layer_segments(paths, plan.height, profile.filament.diameter)
    inside = [None] * len(paths)
    for area, span in groups:
        if area is None or len(span) < 2:
            continue
        ends = np.array([segs.end[p - 1] for p in span[1:]])
        starts = np.array([segs.start[p] for p in span[1:]])
        lines = shapely.linestrings(np.stack((ends, starts), axis=1))
        inside[span.start + 1:span.stop] = shapely.covers(area.allowed, lines).tolist()
    return _LayerWork(groups, paths, segs, inside, {})


def _route(work: _LayerWork, p: int, area: _Area, here: tuple[float, float],
           start: tuple[float, float], combing: bool) -> np.ndarray | None:
    """The travel into path ``p`` that stays within the island, or None (retract)."""
    straight = work.inside[p] if here == work.segs.end[p - 1] else None
    if straight is None:
        straight = area.allowed.covers(shapely.LineString([here, start]))
    if straight:
        return np.array([here, start])
    if not combing or area.route is None:
        return None
    known = work.routes.get(p)
    if known is None or known[0] != here:
        known = (here, comb_route(area.route, area.allowed, here, start))
        work.routes[p] = known
    return known[1]


def layer_marks(plan: LayerPlan, flavor: str) -> list[str]:
    """The comments (and Klipper status) that open a layer for viewers and hosts."""
    marks = [";LAYER_CHANGE", f";Z:{plan.z:.3f}", f";HEIGHT:{plan.height:.3f}",
             f";LAYER:{plan.index}"]
    if flavor == "klipper":
        marks.append(f"SET_PRINT_STATS_INFO CURRENT_LAYER={plan.index + 1}")
    return marks


def _layer_block(plan: LayerPlan, profile: Profile, state: Nozzle, scale: float,
                 work: _LayerWork) -> Writer:
    """The moves of one layer (its annotations and M73 are added by the caller)."""
    wr = Writer(profile, state, scale)
    first = plan.index == 0
    c = profile.cooling
    if state.extruded:
        wr.retract()
    wr.lift_to(plan.z)
    if plan.index == 1:
        t = profile.temperature
        if t.nozzle != t.nozzle_first_layer:
            wr.line(nozzle_temp(wr.flavor, t.nozzle) + " ; after the first layer")
        if t.bed != t.bed_first_layer:
            wr.line(bed_temp(wr.flavor, t.bed) + " ; after the first layer")
    layer_fan = c.fan_speed if plan.index >= c.disable_fan_first_layers else 0.0
    wr.fan(layer_fan)
    bridge_fan = c.bridge_fan_speed if plan.index >= c.disable_fan_first_layers else 0
    feature, width = None, 0.0
    rc = profile.retraction
    segs = work.segs
    speeds: dict[Feature, float] = {}
    for area, span in work.groups:
        entered = False
        for p in span:
            path = work.paths[p]
            start = segs.start[p]
            here = (state.x, state.y)
            route = _route(work, p, area, here, start, rc.combing) \
                if entered and area is not None else None
            short = math.hypot(start[0] - here[0], start[1] - here[1]) < rc.min_travel
            wr.travel(route if route is not None else np.array([here, start]),
                      retract=route is None and not (short and state.extruded))
            if path.feature is not feature or abs(path.width - width) > 5e-4:
                if path.feature is not feature:
                    feature = path.feature
                    wr.line(f";TYPE:{feature.value}")
                width = path.width
                wr.line(f";WIDTH:{width:.3f}")
            if path.feature is Feature.BRIDGE_INFILL or path.feature is \
                    Feature.OVERHANG_PERIMETER:
                wr.fan(bridge_fan)
            else:
                wr.fan(layer_fan)
            v = speeds.get(path.feature)
            if v is None:
                v = speeds[path.feature] = _speed(profile, path.feature, first)
            wr.extrude(segs, p, path.points, path.closed, path.feature.value,
                       max(v * scale, min(v, c.min_print_speed)))
            state.extruded = True
            entered = area is not None
    wr.finish()
    return wr


def timed_layer(plan: LayerPlan, profile: Profile, state: Nozzle) -> Writer:
    """The layer's moves, slowed down when they would take less than the minimum layer time."""
    before = dataclasses.replace(state)
    work = _layer_work(plan, profile, profile.print.width_on(plan.index))
    wr = _layer_block(plan, profile, state, 1.0, work)
    t = sum(wr.log.times().values())
    goal = profile.cooling.min_layer_time
    if 0 < t < goal and plan.index > 0:
        for f in dataclasses.fields(state):
            setattr(state, f.name, getattr(before, f.name))
        wr = _layer_block(plan, profile, state, t / goal, work)
    return wr
