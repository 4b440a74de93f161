"""Stage 3: toolpaths to G-code text for Marlin, Klipper or RepRapFirmware. The only writer."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from slicer.arcs import Arc, fit_arcs
from slicer.estimate import MotionLog
from slicer.settings import Profile
from slicer.toolpaths import Feature, Island, LayerPlan, Path, ToolpathStack
from slicer.travel import comb_route

__all__ = ["GcodeProgram", "GcodeStats", "emit_gcode", "extrusion_per_mm", "format_duration",
           "start_block"]

VERSION = "0.2.0"


@dataclass(frozen=True)
class GcodeStats:
    """Totals of a G-code program: filament (mm, g, cost), estimated time (s) and its
    split by ``;TYPE:`` (plus ``Travel``, ``Retract``, ``Layer change``)."""

    layers: int
    filament_mm: float
    filament_g: float
    filament_cost: float
    time_s: float
    retractions: int
    time_by_feature: dict[str, float] = field(default_factory=dict)
    lines: int = 0


@dataclass(frozen=True)
class GcodeProgram:
    """The header, the start block, one text block per layer, and the end block."""

    header: str
    start: str
    layers: tuple[str, ...]
    end: str
    stats: GcodeStats

    def lines(self) -> Iterator[str]:
        """Every line of the program, without newlines."""
        for block in (self.header, self.start, *self.layers, self.end):
            yield from block.splitlines()

    def text(self) -> str:
        """The whole program as text."""
        return "".join(b if b.endswith("\n") or not b else b + "\n"
                       for b in (self.header, self.start, *self.layers, self.end))


def extrusion_per_mm(width: float, height: float, filament_diameter: float) -> float:
    """Filament length per mm of an extruded line of ``width`` x ``height`` (mm).

    The line's cross-section is a rectangle with semicircular sides
    (``(w - h) h + pi h^2 / 4``), over the filament's cross-section.
    """
    area = (width - height) * height + math.pi * height * height / 4
    return area / (math.pi * filament_diameter * filament_diameter / 4)


def format_duration(seconds: float) -> str:
    """``1h 2m 3s`` style, as G-code viewers and print hosts read it."""
    s = int(round(seconds))
    d, s = divmod(s, 86400)
    h, s = divmod(s, 3600)
    m, s = divmod(s, 60)
    parts = [f"{d}d"] if d else []
    if d or h:
        parts.append(f"{h}h")
    if d or h or m:
        parts.append(f"{m}m")
    parts.append(f"{s}s")
    return " ".join(parts)


# -- flavours: the commands that differ between firmwares ---------------------------------

def _progress(flavor: str, pct: int, minutes: int) -> str:
    return f"M73 P{pct}" if flavor in ("marlin", "klipper") else f"M73 P{pct} R{minutes}"


def _fan(flavor: str, speed: float) -> str:
    if flavor == "reprapfirmware":
        return f"M106 P0 S{speed:.2f}"
    return "M107" if speed <= 0 else f"M106 S{round(255 * speed)}"


def _nozzle_temp(flavor: str, t: float) -> str:
    if flavor == "klipper":
        return f"SET_HEATER_TEMPERATURE HEATER=extruder TARGET={t:g}"
    if flavor == "reprapfirmware":
        return f"M568 P0 S{t:g} A2"
    return f"M104 S{t:g}"


def _bed_temp(flavor: str, t: float) -> str:
    if flavor == "klipper":
        return f"SET_HEATER_TEMPERATURE HEATER=heater_bed TARGET={t:g}"
    return f"M140 S{t:g}"


@dataclass
class _Nozzle:
    """Where the machine is, carried from layer to layer while the program is written."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    e: float = 0.0
    f: int | None = None
    retracted: bool = False
    extruded: bool = False
    fan: float | None = None


def _unit(dx: float, dy: float) -> tuple[float, float]:
    d = math.hypot(dx, dy)
    return (dx / d, dy / d) if d > 0 else (1.0, 0.0)


class _Writer:
    """Accumulates the moves of one layer, tracking nozzle state, E and motion."""

    def __init__(self, profile: Profile, state: _Nozzle, scale: float = 1.0) -> None:
        self.p = profile
        self.s = state
        self.scale = scale  # extrusion speeds times this (slowing down short layers)
        self.out: list[str] = []
        self.log = MotionLog(profile.machine.max_jerk)
        self.filament = 0.0
        self.retractions = 0
        m = profile.machine
        self.accel = m.max_acceleration
        self.travel_accel = m.travel_acceleration or m.max_acceleration
        self.flavor = m.flavor

    def _f(self, mm_s: float) -> str:
        f = round(mm_s * 60.0)
        if f == self.s.f:
            return ""
        self.s.f = f
        return f" F{f}"

    def _e(self, delta: float) -> str:
        if self.p.gcode.absolute_extrusion:
            self.s.e += delta
            return f" E{self.s.e:.5f}"
        return f" E{delta:.5f}"

    def fan(self, speed: float) -> None:
        if self.s.fan is None or abs(self.s.fan - speed) > 1e-9:
            self.out.append(_fan(self.flavor, speed))
            self.s.fan = speed

    def _z(self, z: float) -> None:
        dz = max(abs(z - self.s.z), 0.01)
        self.out.append(f"G1 Z{z:.3f}{self._f(self.p.machine.max_z_speed)}")
        self.log.pause(dz / self.p.machine.max_z_speed, "Layer change")

    def retract(self) -> None:
        r = self.p.retraction
        if self.s.retracted or (r.length <= 0 and not r.firmware):
            return
        if r.firmware:
            self.out.append("G10")
        else:
            self.out.append(f"G1{self._e(-r.length)}{self._f(r.speed)}")
        self.log.pause(r.length / r.speed, "Retract")
        self.retractions += 1
        self.s.retracted = True
        if r.z_hop > 0:
            self.out.append(f"G1 Z{self.s.z + r.z_hop:.3f}{self._f(self.p.machine.max_z_speed)}")
            self.log.pause(r.z_hop / self.p.machine.max_z_speed, "Retract")

    def unretract(self) -> None:
        r = self.p.retraction
        if not self.s.retracted:
            return
        if r.z_hop > 0:
            self.out.append(f"G1 Z{self.s.z:.3f}{self._f(self.p.machine.max_z_speed)}")
            self.log.pause(r.z_hop / self.p.machine.max_z_speed, "Retract")
        if r.firmware:
            self.out.append("G11")
        else:
            self.out.append(f"G1{self._e(r.length)}{self._f(r.speed)}")
        self.log.pause(r.length / r.speed, "Retract")
        self.s.retracted = False

    def lift_to(self, z: float) -> None:
        hop = self.p.retraction.z_hop if self.s.retracted else 0.0
        self._z(z + hop)
        self.s.z = z

    def travel(self, route: np.ndarray, retract: bool) -> None:
        """Travel through the points of ``route`` (n, 2), its first being the nozzle."""
        end = route[-1]
        d = math.hypot(end[0] - self.s.x, end[1] - self.s.y)
        if d < 1e-4 and len(route) <= 2:
            return
        if retract:
            self.retract()
        v = self.p.speed.travel
        for x, y in route[1:]:
            seg = math.hypot(x - self.s.x, y - self.s.y)
            if seg < 1e-4:
                continue
            u = _unit(x - self.s.x, y - self.s.y)
            self.out.append(f"G0 X{x:.3f} Y{y:.3f}{self._f(v)}")
            self.log.move(seg, u, u, v, self.travel_accel, "Travel")
            self.s.x, self.s.y = float(x), float(y)

    def extrude(self, path: Path, height: float, speed: float) -> None:
        pts = path.points
        if path.closed:
            pts = np.vstack((pts, pts[:1]))
        self.unretract()
        fil_area = math.pi * self.p.filament.diameter ** 2 / 4
        k = path.area / fil_area if path.area > 0 else \
            extrusion_per_mm(path.width, height, self.p.filament.diameter)
        label = path.feature.value
        f = self._f(speed)
        g = self.p.gcode
        moves = fit_arcs(pts, g.arc_tolerance) if g.arc_fitting and len(pts) > 3 else \
            [(float(x), float(y)) for x, y in pts[1:]]
        for mv in moves:
            x0, y0 = self.s.x, self.s.y
            if isinstance(mv, Arc):
                x1, y1 = mv.end
                d = mv.length
                i, j = mv.centre[0] - x0, mv.centre[1] - y0
                sign = 1.0 if mv.ccw else -1.0
                u_in = (-sign * j / mv.radius, sign * i / mv.radius)
                ex, ey = x1 - mv.centre[0], y1 - mv.centre[1]
                u_out = (-sign * ey / mv.radius, sign * ex / mv.radius)
                code = "G3" if mv.ccw else "G2"
                self.out.append(f"{code} X{x1:.3f} Y{y1:.3f} I{i:.3f} J{j:.3f}"
                                f"{self._e(d * k)}{f}")
            else:
                x1, y1 = mv
                d = math.hypot(x1 - x0, y1 - y0)
                if d < 1e-5:
                    continue
                u_in = u_out = _unit(x1 - x0, y1 - y0)
                self.out.append(f"G1 X{x1:.3f} Y{y1:.3f}{self._e(d * k)}{f}")
            f = ""
            self.filament += d * k
            self.log.move(d, u_in, u_out, speed, self.accel, label)
            self.s.x, self.s.y = x1, y1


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


def _layer_marks(plan: LayerPlan, flavor: str) -> list[str]:
    marks = [";LAYER_CHANGE", f";Z:{plan.z:.3f}", f";HEIGHT:{plan.height:.3f}",
             f";LAYER:{plan.index}"]
    if flavor == "klipper":
        marks.append(f"SET_PRINT_STATS_INFO CURRENT_LAYER={plan.index + 1}")
    return marks


def _layer_block(plan: LayerPlan, profile: Profile, state: _Nozzle, scale: float) -> _Writer:
    """The moves of one layer (its annotations and M73 are added by the caller)."""
    wr = _Writer(profile, state, scale)
    first = plan.index == 0
    w = profile.print.width_on(plan.index)
    c = profile.cooling
    if state.extruded:
        wr.retract()
    wr.lift_to(plan.z)
    if plan.index == 1:
        t = profile.temperature
        if t.nozzle != t.nozzle_first_layer:
            wr.out.append(_nozzle_temp(wr.flavor, t.nozzle) + " ; after the first layer")
        if t.bed != t.bed_first_layer:
            wr.out.append(_bed_temp(wr.flavor, t.bed) + " ; after the first layer")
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


def _timed_layer(plan: LayerPlan, profile: Profile, state: _Nozzle) -> _Writer:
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


def _expand(template: str, profile: Profile) -> str:
    values = profile.values()

    def sub(m: re.Match) -> str:
        v = values[m.group(1)]
        return f"{v:g}" if isinstance(v, float) else str(v)

    text = re.sub(r"\{([^{}]*)\}", sub, template).strip("\n")
    return text + "\n" if text else ""


def emit_gcode(toolpaths: ToolpathStack, profile: Profile, model_name: str = "model",
               progress: Callable[[int, int], None] | None = None,
               thumbnails: str = "") -> GcodeProgram:
    """Write ``toolpaths`` as G-code for the profile's firmware, with viewer annotations,
    progress (M73), fan and cooling, and time and filament estimates."""
    state = _Nozzle()
    writers = []
    for i, plan in enumerate(toolpaths.layers):
        writers.append(_timed_layer(plan, profile, state))
        if progress is not None:
            progress(i + 1, len(toolpaths.layers))
    by_feature: dict[str, float] = {}
    times = []
    for wr in writers:
        t = wr.log.times()
        times.append(sum(t.values()))
        for k, v in t.items():
            by_feature[k] = by_feature.get(k, 0.0) + v
    total = sum(times)
    done = 0.0
    blocks = []
    flavor = profile.machine.flavor
    for plan, wr, t in zip(toolpaths.layers, writers, times, strict=True):
        pct = int(100 * done / total) if total > 0 else 0
        remaining = max(0, math.ceil((total - done) / 60))
        lines = [*_layer_marks(plan, flavor), _progress(flavor, pct, remaining), *wr.out]
        blocks.append("\n".join(lines) + "\n")
        done += t
    filament = sum(w.filament for w in writers)
    fil = profile.filament
    grams = filament * math.pi * fil.diameter ** 2 / 4 / 1000 * fil.density
    # Thumbnail comments go first, where printers and print hosts look for them.
    header, start = thumbnails + _header(profile, model_name), _start(profile, len(writers))
    stats = GcodeStats(len(writers), filament, grams, grams / 1000 * fil.cost, total,
                       sum(w.retractions for w in writers), by_feature)
    end = _end(profile, stats)
    n_lines = sum(b.count("\n") for b in (header, start, *blocks, end))
    return GcodeProgram(header, start, tuple(blocks), end,
                        dataclasses.replace(stats, lines=n_lines))


def _header(profile: Profile, model_name: str) -> str:
    pr = profile.print
    return "\n".join([
        f"; generated by frepslice {VERSION}",
        f"; model: {model_name}",
        f"; printer: {profile.machine.name} (profile {profile.name})",
        f"; flavor = {profile.machine.flavor}",
        f"; layer_height = {pr.layer_height:g}",
        f"; extrusion_width = {pr.extrusion_width:g}",
        f"; perimeters = {pr.perimeters}",
        f"; fill_density = {pr.infill_density * 100:g}%",
        f"; fill_pattern = {pr.infill_pattern}",
        f"; support_material = {pr.support_material}",
        f"; resolution = {pr.resolution:g}",
    ]) + "\n"


def _start(profile: Profile, layers: int = 0) -> str:
    mode = "M82 ; absolute extrusion" if profile.gcode.absolute_extrusion else \
        "M83 ; relative extrusion"
    extra = f"SET_PRINT_STATS_INFO TOTAL_LAYER={layers}\n" \
        if profile.machine.flavor == "klipper" and layers else ""
    return (_expand(profile.gcode.start, profile) + f"G21 ; millimetres\nG90\n{mode}\nG92 E0\n"
            + extra)


def start_block(profile: Profile) -> str:
    """The start G-code as far as it can be written before slicing (no layer count)."""
    return _start(profile, 0)


def _end(profile: Profile, stats: GcodeStats) -> str:
    flavor = profile.machine.flavor
    per = "".join(f"; estimated time [{k}] = {format_duration(v)}\n"
                  for k, v in sorted(stats.time_by_feature.items()) if v > 0.5)
    return (
        _progress(flavor, 100, 0) + "\n"
        + _fan(flavor, 0.0) + "\n"
        + _expand(profile.gcode.end, profile)
        + f"; filament used [mm] = {stats.filament_mm:.2f}\n"
        + f"; filament used [g] = {stats.filament_g:.2f}\n"
        + f"; filament cost = {stats.filament_cost:.2f}\n"
        + f"; total layers count = {stats.layers}\n"
        + f"; retractions = {stats.retractions}\n"
        + per
        + f"; estimated printing time (normal mode) = {format_duration(stats.time_s)}\n"
    )
