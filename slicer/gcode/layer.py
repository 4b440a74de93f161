"""G-code of one layer: features at their speeds, travel with combing, minimum layer time."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from slicer.gcode.moves import Nozzle, Writer, bed_temp, nozzle_temp
from slicer.gcode.segments import Segments, layer_segments
from slicer.gcode.travel import Rings, comb_route
from slicer.plan.toolpaths import Feature, Island, LayerPlan, Path
from slicer.settings.fdm import Profile

#: The speed setting of each feature, by ``;TYPE:`` label.
_SPEED_OF = {
    Feature.EXTERNAL_PERIMETER.value: "external_perimeter",
    Feature.PERIMETER.value: "perimeter",
    Feature.OVERHANG_PERIMETER.value: "bridge",
    Feature.INTERNAL_INFILL.value: "infill",
    Feature.SOLID_INFILL.value: "solid_infill",
    Feature.TOP_SOLID_INFILL.value: "top_solid_infill",
    Feature.GAP_FILL.value: "gap_fill",
    Feature.BRIDGE_INFILL.value: "bridge",
    Feature.SUPPORT.value: "support",
    Feature.SUPPORT_INTERFACE.value: "support_interface",
    Feature.SKIRT.value: "skirt",
}


def _speeds(profile: Profile, labels: set[str], first_layer: bool) -> dict[str, float]:
    """The feed rate (mm/s) of the features of ``labels``, at most the first layer's there."""
    sp = profile.speed
    out = {label: getattr(sp, _SPEED_OF[label]) for label in labels}
    return {k: min(v, sp.first_layer) for k, v in out.items()} if first_layer else out


#: Features printed over air, with the bridge fan (by ``;TYPE:`` label).
_OVER_AIR = frozenset((Feature.BRIDGE_INFILL.value, Feature.OVERHANG_PERIMETER.value))

#: Each feature's label by the member's id.
_LABEL = {id(f): f.value for f in Feature}


@dataclass
class _Area:
    """Where travel needs no retraction (the island and half a line around it), and
    the island shrunk by a line width, whose rings combed travel follows (found
    when a travel first needs it); the comb routes found, by travel (the same
    travel on a layer with the same island takes the same route)."""

    allowed: BaseGeometry
    outline: BaseGeometry
    width: float
    combs: dict[tuple[tuple[float, float], tuple[float, float]], np.ndarray | None] = \
        field(default_factory=dict)

    @functools.cached_property
    def route(self) -> Polygon | None:
        """The largest part of the island shrunk by a line width, or None."""
        inner = self.outline.buffer(-self.width).simplify(self.width / 4)
        parts = [g for g in shapely.get_parts(inner)
                 if isinstance(g, Polygon) and not g.is_empty]
        return max(parts, key=lambda g: g.area) if parts else None

    @functools.cached_property
    def rings(self) -> Rings:
        """The rings of :attr:`route`, for combing (only asked for when there is one)."""
        return Rings(self.route)


def _travel_areas(islands: list[Island], w: float) -> list[_Area]:
    """The travel areas of ``islands``, their buffers taken in one call."""
    if not islands:
        return []
    outlines = np.array([isl.outline for isl in islands], dtype=object)
    allowed = shapely.buffer(outlines, w / 2, quad_segs=16)
    shapely.prepare(allowed)
    return [_Area(a, isl.outline, w) for a, isl in zip(allowed.tolist(), islands, strict=True)]


class TravelAreas:
    """The travel areas of the layer written last, kept for the next: an island whose
    outline has the same coordinates (and line width) there gets the same area, its
    buffers and comb rings already made (prisms repeat them layer after layer)."""

    def __init__(self) -> None:
        self._last: dict[tuple[float, ...], list[_Area]] = {}

    def of(self, islands: list[Island], w: float) -> list[_Area]:
        """The travel area of each of ``islands``, at line width ``w``."""
        outlines = [isl.outline for isl in islands]
        # Area and bounds find the candidates cheaply; equal coordinates decide.
        keys = [(*k, w) for k in np.column_stack((shapely.area(outlines),
                                                  shapely.bounds(outlines))).tolist()] \
            if islands else []
        found: list[_Area | None] = [
            next((a for a in self._last.get(k, ()) if shapely.equals_exact(a.outline, o, 0.0)),
                 None) for k, o in zip(keys, outlines, strict=True)]
        new = [i for i, a in enumerate(found) if a is None]
        for i, area in zip(new, _travel_areas([islands[i] for i in new], w), strict=True):
            found[i] = area
        self._last = {}
        for k, area in zip(keys, found, strict=True):
            self._last.setdefault(k, []).append(area)
        return found


@dataclass
class _LayerWork:
    """What writing a layer needs at any speed: its paths in print order as arrays,
    the travel areas, and whether the straight travel into each path stays inside
    (``inside[p]``, for the nozzle at the end of the path before, ``None`` when the
    travel needs no such test)."""

    groups: list[tuple[_Area | None, range]]
    paths: list[Path]
    segs: Segments
    inside: list[bool | None]
    features: list[Feature]
    labels: list[str]
    widths: list[float]
    over_air: list[bool]
    speeds: dict[str, float]  # feed rate per feature, mm/s, before any slowing down


def _layer_work(plan: LayerPlan, profile: Profile, w: float, cache: TravelAreas
                ) -> _LayerWork:
    spans, paths = [], []
    for island, group in [(None, plan.skirt)] + [(isl, isl.paths)
                                                 for isl in (*plan.support, *plan.islands)]:
        spans.append((island, range(len(paths), len(paths) + len(group))))
        paths.extend(group)
    # Travel stays within an island only after its first path: one path needs no area.
    travelled = [isl for isl, span in spans if isl is not None and len(span) > 1]
    areas = dict(zip(map(id, travelled), cache.of(travelled, w), strict=True))
    groups = [(areas.get(id(isl)), span) for isl, span in spans]
    segs = layer_segments(paths, plan.height, profile.filament.diameter)
    inside: list[bool | None] = [None] * len(paths)
    for area, span in groups:
        if area is None:
            continue
        ends = np.array([segs.end[p - 1] for p in span[1:]])
        starts = np.array([segs.start[p] for p in span[1:]])
        lines = shapely.linestrings(np.stack((ends, starts), axis=1))
        inside[span.start + 1:span.stop] = shapely.covers(area.allowed, lines).tolist()
    features = [p.feature for p in paths]
    # Enum members hash in Python; their ids and values are looked up instead.
    labels = [_LABEL[id(f)] for f in features]
    speeds = _speeds(profile, set(labels), plan.index == 0)
    return _LayerWork(groups, paths, segs, inside, features, labels,
                      [p.width for p in paths], [lb in _OVER_AIR for lb in labels], speeds)


def _route(work: _LayerWork, p: int, area: _Area, here: tuple[float, float],
           start: tuple[float, float], combing: bool) -> np.ndarray | bool | None:
    """The travel into path ``p`` within the island: True for the straight move, a
    combed route (n, 2), or None (the travel leaves it: retract)."""
    straight = work.inside[p] if here == work.segs.end[p - 1] else None
    if straight is None:
        straight = area.allowed.covers(shapely.LineString([here, start]))
    if straight:
        return True
    if not combing or area.route is None:
        return None
    key = (here, start)
    if key not in area.combs:
        area.combs[key] = comb_route(area.route, area.allowed, here, start, area.rings,
                                     straight=False)
    return area.combs[key]


def layer_marks(plan: LayerPlan, flavor: str) -> list[str]:
    """The comments (and Klipper status) that open a layer for viewers and hosts."""
    marks = [";LAYER_CHANGE", f";Z:{plan.z:.3f}", f";HEIGHT:{plan.height:.3f}",
             f";LAYER:{plan.index}"]
    if flavor == "klipper":
        marks.append(f"SET_PRINT_STATS_INFO CURRENT_LAYER={plan.index + 1}")
    return marks


def _layer_block(plan: LayerPlan, profile: Profile, state: Nozzle, work: _LayerWork) -> Writer:
    """The moves of one layer at full speed (its annotations and M73 are added by the
    caller; :meth:`Writer.slowed` slows it down)."""
    wr = Writer(profile, state)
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
    speeds = work.speeds
    fan = layer_fan
    for area, span in work.groups:
        entered = False
        for p in span:
            start = segs.start[p]
            route = _route(work, p, area, (state.x, state.y), start, rc.combing) \
                if entered else None
            if route is None:
                short = math.hypot(start[0] - state.x, start[1] - state.y) < rc.min_travel
                wr.travel_to(start[0], start[1], not (short and state.extruded))
            elif route is True:
                wr.travel_to(start[0], start[1], False)
            else:
                wr.travel(route, retract=False)
            kind = work.features[p]
            if kind is not feature or abs(work.widths[p] - width) > 5e-4:
                if kind is not feature:
                    feature = kind
                    wr.line(f";TYPE:{work.labels[p]}")
                width = work.widths[p]
                wr.line(f";WIDTH:{width:.3f}")
            want = bridge_fan if work.over_air[p] else layer_fan
            if want != fan:  # the same fan twice writes nothing
                wr.fan(want)
                fan = want
            path = work.paths[p]
            label = work.labels[p]
            wr.extrude(segs, p, path.points, path.closed, label, speeds[label])
            state.extruded = True
            entered = area is not None
    wr.finish()
    return wr


def timed_layer(plan: LayerPlan, profile: Profile, state: Nozzle,
                areas: TravelAreas | None = None) -> Writer:
    """The layer's moves, slowed down when they would take less than the minimum layer
    time; ``areas`` carries travel areas on from the layer before."""
    cache = TravelAreas() if areas is None else areas
    work = _layer_work(plan, profile, profile.print.width_on(plan.index), cache)
    wr = _layer_block(plan, profile, state, work)
    t = sum(wr.log.times().values())
    goal = profile.cooling.min_layer_time
    if 0 < t < goal and plan.index > 0:
        wr = wr.slowed(t / goal)
    return wr
