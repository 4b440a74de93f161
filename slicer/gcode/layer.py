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
from slicer.gcode.travel import comb_route
from slicer.plan.toolpaths import Feature, Island, LayerPlan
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


def layer_marks(plan: LayerPlan, flavor: str) -> list[str]:
    """The comments (and Klipper status) that open a layer for viewers and hosts."""
    marks = [";LAYER_CHANGE", f";Z:{plan.z:.3f}", f";HEIGHT:{plan.height:.3f}",
             f";LAYER:{plan.index}"]
    if flavor == "klipper":
        marks.append(f"SET_PRINT_STATS_INFO CURRENT_LAYER={plan.index + 1}")
    return marks


def _layer_block(plan: LayerPlan, profile: Profile, state: Nozzle, scale: float) -> Writer:
    """The moves of one layer (its annotations and M73 are added by the caller)."""
    wr = Writer(profile, state, scale)
    first = plan.index == 0
    w = profile.print.width_on(plan.index)
    c = profile.cooling
    if state.extruded:
        wr.retract()
    wr.lift_to(plan.z)
    if plan.index == 1:
        t = profile.temperature
        if t.nozzle != t.nozzle_first_layer:
            wr.out.append(nozzle_temp(wr.flavor, t.nozzle) + " ; after the first layer")
        if t.bed != t.bed_first_layer:
            wr.out.append(bed_temp(wr.flavor, t.bed) + " ; after the first layer")
    layer_fan = c.fan_speed if plan.index >= c.disable_fan_first_layers else 0.0
    wr.fan(layer_fan)
    feature, width = None, 0.0
    groups = [(None, plan.skirt)] + [(isl, isl.paths) for isl in (*plan.support, *plan.islands)]
    rc = profile.retraction
    for island, paths in groups:
        entered = False
        area = _travel_area(island, w)
        for path in paths:
            start = (float(path.points[0][0]), float(path.points[0][1]))
            here = (state.x, state.y)
            route = None
            if entered and area is not None:
                straight = np.array([here, start])
                if area.allowed.covers(shapely.LineString(straight)):
                    route = straight
                elif rc.combing and area.route is not None:
                    route = comb_route(area.route, area.allowed, here, start)
            short = math.hypot(start[0] - here[0], start[1] - here[1]) < rc.min_travel
            wr.travel(route if route is not None else np.array([here, start]),
                      retract=route is None and not (short and state.extruded))
            if path.feature is not feature or abs(path.width - width) > 5e-4:
                if path.feature is not feature:
                    feature = path.feature
                    wr.out.append(f";TYPE:{feature.value}")
                width = path.width
                wr.out.append(f";WIDTH:{width:.3f}")
            if path.feature is Feature.BRIDGE_INFILL or path.feature is \
                    Feature.OVERHANG_PERIMETER:
                wr.fan(c.bridge_fan_speed if plan.index >= c.disable_fan_first_layers else 0)
            else:
                wr.fan(layer_fan)
            v = _speed(profile, path.feature, first)
            wr.extrude(path, plan.height, max(v * scale, min(v, c.min_print_speed)))
            state.extruded = True
            entered = island is not None
    return wr


def timed_layer(plan: LayerPlan, profile: Profile, state: Nozzle) -> Writer:
    """The layer's moves, slowed down when they would take less than the minimum layer time."""
    before = dataclasses.replace(state)
    wr = _layer_block(plan, profile, state, 1.0)
    t = sum(wr.log.times().values())
    goal = profile.cooling.min_layer_time
    if 0 < t < goal and plan.index > 0:
        for f in dataclasses.fields(state):
            setattr(state, f.name, getattr(before, f.name))
        wr = _layer_block(plan, profile, state, t / goal)
    return wr
