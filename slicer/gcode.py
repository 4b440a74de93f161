"""Stage 3: toolpaths to Marlin G-code text. The only module that writes G-code."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from slicer.settings import Profile
from slicer.toolpaths import Feature, Island, LayerPlan, Path, ToolpathStack

__all__ = ["GcodeProgram", "GcodeStats", "emit_gcode", "extrusion_per_mm", "format_duration"]

VERSION = "0.1.0"


@dataclass(frozen=True)
class GcodeStats:
    """Totals of a G-code program: filament (mm, g, cost) and estimated time (s)."""

    layers: int
    filament_mm: float
    filament_g: float
    filament_cost: float
    time_s: float
    retractions: int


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


def _move_time(length: float, speed: float, accel: float) -> float:
    """Trapezoidal move from rest to rest: time to cover ``length`` at ``speed``."""
    if length <= 0:
        return 0.0
    if length >= speed * speed / accel:
        return length / speed + speed / accel
    return 2.0 * math.sqrt(length / accel)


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


class _Writer:
    """Accumulates moves for one layer, tracking nozzle state, E and time."""

    def __init__(self, profile: Profile, state: _Nozzle) -> None:
        self.p = profile
        self.s = state
        self.out: list[str] = []
        self.time = 0.0
        self.filament = 0.0
        self.retractions = 0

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

    def retract(self) -> None:
        r = self.p.retraction
        if self.s.retracted or r.length <= 0:
            return
        self.out.append(f"G1{self._e(-r.length)}{self._f(r.speed)}")
        self.time += r.length / r.speed
        self.retractions += 1
        self.s.retracted = True
        if r.z_hop > 0:
            self.out.append(f"G1 Z{self.s.z + r.z_hop:.3f}{self._f(self.p.speed.travel)}")

    def unretract(self) -> None:
        r = self.p.retraction
        if not self.s.retracted:
            return
        if r.z_hop > 0:
            self.out.append(f"G1 Z{self.s.z:.3f}{self._f(self.p.speed.travel)}")
        self.out.append(f"G1{self._e(r.length)}{self._f(r.speed)}")
        self.time += r.length / r.speed
        self.s.retracted = False

    def lift_to(self, z: float) -> None:
        self.s.z = z
        self.out.append(f"G1 Z{z:.3f}{self._f(self.p.speed.travel)}")

    def travel(self, x: float, y: float, retract: bool) -> None:
        d = math.hypot(x - self.s.x, y - self.s.y)
        if d < 1e-4:
            return
        if retract:
            self.retract()
        v = self.p.speed.travel
        self.out.append(f"G0 X{x:.3f} Y{y:.3f}{self._f(v)}")
        self.time += _move_time(d, v, self.p.machine.max_acceleration)
        self.s.x, self.s.y = x, y

    def extrude(self, path: Path, height: float, speed: float) -> None:
        pts = path.points
        if path.closed:
            pts = np.vstack((pts, pts[:1]))
        self.unretract()
        k = extrusion_per_mm(path.width, height, self.p.filament.diameter)
        f = self._f(speed)
        for (x0, y0), (x1, y1) in zip(pts[:-1], pts[1:], strict=True):
            d = math.hypot(x1 - x0, y1 - y0)
            if d < 1e-5:
                continue
            self.out.append(f"G1 X{x1:.3f} Y{y1:.3f}{self._e(d * k)}{f}")
            f = ""
            self.filament += d * k
        self.s.x, self.s.y = float(pts[-1][0]), float(pts[-1][1])
        self.time += _move_time(path.length, speed, self.p.machine.max_acceleration)


def _speed(profile: Profile, feature: Feature, first_layer: bool) -> float:
    sp = profile.speed
    v = {
        Feature.EXTERNAL_PERIMETER: sp.external_perimeter,
        Feature.PERIMETER: sp.perimeter,
        Feature.INTERNAL_INFILL: sp.infill,
        Feature.SOLID_INFILL: sp.solid_infill,
        Feature.TOP_SOLID_INFILL: sp.top_solid_infill,
        Feature.SKIRT: sp.skirt,
    }[feature]
    return min(v, sp.first_layer) if first_layer else v


def _stays_inside(area: BaseGeometry | None, a: tuple[float, float],
                  b: tuple[float, float]) -> bool:
    """Whether the travel from ``a`` to ``b`` stays over the island (no retraction needed)."""
    return area is not None and bool(area.covers(LineString([a, b])))


def _travel_area(island: Island | None, w: float) -> BaseGeometry | None:
    if island is None:
        return None
    area = island.outline.buffer(w / 2)
    shapely.prepare(area)
    return area


def _layer_marks(plan: LayerPlan) -> list[str]:
    return [";LAYER_CHANGE", f";Z:{plan.z:.3f}", f";HEIGHT:{plan.height:.3f}",
            f";LAYER:{plan.index}"]


def _layer_block(plan: LayerPlan, profile: Profile, state: _Nozzle) -> _Writer:
    """The moves of one layer (its annotations and M73 are added by the caller)."""
    wr = _Writer(profile, state)
    first = plan.index == 0
    w = profile.print.extrusion_width
    if state.extruded:
        wr.retract()
    wr.lift_to(plan.z)
    if plan.index == 1:
        t = profile.temperature
        if t.nozzle != t.nozzle_first_layer:
            wr.out.append(f"M104 S{t.nozzle:g} ; nozzle temperature after the first layer")
        if t.bed != t.bed_first_layer:
            wr.out.append(f"M140 S{t.bed:g} ; bed temperature after the first layer")
    feature = None
    for island, paths in [(None, plan.skirt)] + [(isl, isl.paths) for isl in plan.islands]:
        entered = False
        area = _travel_area(island, w)
        for path in paths:
            start = (float(path.points[0][0]), float(path.points[0][1]))
            inside = entered and _stays_inside(area, (state.x, state.y), start)
            wr.travel(*start, retract=not inside)
            if path.feature is not feature:
                feature = path.feature
                wr.out.append(f";TYPE:{feature.value}")
                wr.out.append(f";WIDTH:{path.width:.3f}")
            wr.extrude(path, plan.height, _speed(profile, path.feature, first))
            state.extruded = True
            entered = island is not None
    return wr


def _expand(template: str, profile: Profile) -> str:
    values = profile.values()

    def sub(m: re.Match) -> str:
        v = values[m.group(1)]
        return f"{v:g}" if isinstance(v, float) else str(v)

    text = re.sub(r"\{([^{}]*)\}", sub, template).strip("\n")
    return text + "\n" if text else ""


def emit_gcode(toolpaths: ToolpathStack, profile: Profile, model_name: str = "model",
               progress: Callable[[int, int], None] | None = None) -> GcodeProgram:
    """Write ``toolpaths`` as Marlin G-code with viewer annotations and M73 progress."""
    state = _Nozzle()
    writers = []
    for i, plan in enumerate(toolpaths.layers):
        writers.append(_layer_block(plan, profile, state))
        if progress is not None:
            progress(i + 1, len(toolpaths.layers))
    total = sum(w.time for w in writers)
    done = 0.0
    blocks = []
    for plan, wr in zip(toolpaths.layers, writers, strict=True):
        pct = int(100 * done / total) if total > 0 else 0
        remaining = max(0, math.ceil((total - done) / 60))
        lines = [*_layer_marks(plan), f"M73 P{pct} R{remaining}", *wr.out]
        blocks.append("\n".join(lines) + "\n")
        done += wr.time
    filament = sum(w.filament for w in writers)
    fil = profile.filament
    grams = filament * math.pi * fil.diameter ** 2 / 4 / 1000 * fil.density
    stats = GcodeStats(len(writers), filament, grams, grams / 1000 * fil.cost, total,
                       sum(w.retractions for w in writers))
    return GcodeProgram(_header(profile, model_name), _start(profile), tuple(blocks),
                        _end(profile, stats), stats)


def _header(profile: Profile, model_name: str) -> str:
    pr = profile.print
    return "\n".join([
        f"; generated by frepslice {VERSION}",
        f"; model: {model_name}",
        f"; printer: {profile.machine.name} (profile {profile.name})",
        f"; layer_height = {pr.layer_height:g}",
        f"; extrusion_width = {pr.extrusion_width:g}",
        f"; perimeters = {pr.perimeters}",
        f"; fill_density = {pr.infill_density * 100:g}%",
        f"; resolution = {pr.resolution:g}",
    ]) + "\n"


def _start(profile: Profile) -> str:
    mode = "M82 ; absolute extrusion" if profile.gcode.absolute_extrusion else \
        "M83 ; relative extrusion"
    return _expand(profile.gcode.start, profile) + f"G21 ; millimetres\nG90\n{mode}\nG92 E0\n"


def _end(profile: Profile, stats: GcodeStats) -> str:
    return (
        "M73 P100 R0\n"
        + _expand(profile.gcode.end, profile)
        + f"; filament used [mm] = {stats.filament_mm:.2f}\n"
        + f"; filament used [g] = {stats.filament_g:.2f}\n"
        + f"; filament cost = {stats.filament_cost:.2f}\n"
        + f"; total layers count = {stats.layers}\n"
        + f"; estimated printing time (normal mode) = {format_duration(stats.time_s)}\n"
    )
