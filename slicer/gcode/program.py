"""Whole G-code programs: header, start, layers with progress, end and totals."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from slicer import __version__
from slicer.gcode.layer import TravelAreas, layer_marks, timed_layer
from slicer.gcode.moves import Nozzle, Writer, fan_command, progress_command
from slicer.plan.toolpaths import LayerPlan, ToolpathStack
from slicer.settings.fdm import Profile

#: The version written in every G-code header, from the package metadata.
VERSION = __version__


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
    state, areas = Nozzle(), TravelAreas()
    writers = []
    for i, plan in enumerate(toolpaths.layers):
        writers.append(timed_layer(plan, profile, state, areas))
        if progress is not None:
            progress(i + 1, len(toolpaths.layers))
    times = [sum(wr.log.times().values()) for wr in writers]
    total = sum(times)
    done = 0.0
    blocks = []
    for plan, wr, t in zip(toolpaths.layers, writers, times, strict=True):
        pct = int(100 * done / total) if total > 0 else 0
        blocks.append(_block(plan, wr, profile, pct, max(0, math.ceil((total - done) / 60))))
        done += t
    # Thumbnail comments go first, where printers and print hosts look for them.
    header, start = thumbnails + _header(profile, model_name), _start(profile, len(writers))
    stats = _stats(writers, profile)
    end = _end(profile, stats)
    n_lines = sum(b.count("\n") for b in (header, start, *blocks, end))
    return GcodeProgram(header, start, tuple(blocks), end,
                        dataclasses.replace(stats, lines=n_lines))


def stream_gcode(plans: Iterable[LayerPlan], count: int, profile: Profile,
                 model_name: str = "model", *, start_sent: bool = False,
                 weights: Sequence[float] | None = None) -> Iterator[str]:
    """:func:`emit_gcode` one layer at a time: each layer's text as soon as its plan arrives.

    Yields the header, the start block, one block per layer and the end block
    (with ``start_sent``, only what :func:`start_block` left out of the start).
    The moves equal :func:`emit_gcode`'s; only M73 differs, since the total time
    is not known while layers are still coming: its percentage counts layers
    and its remaining time scales the estimate of the layers so far by the
    ``weights`` (``count`` relative costs, guessed ahead) of the layers to come
    over those done, or by their number without weights.
    """
    if weights is None or len(weights) != count:
        weights = [1.0] * count
    after = np.cumsum(np.asarray(weights, dtype=float)[::-1])[::-1]  # weight of i and above
    early = start_block(profile)
    start = _start(profile, count)
    if not start_sent:
        yield _header(profile, model_name)
    yield start[len(early):] if start_sent and start.startswith(early) else start
    state, areas = Nozzle(), TravelAreas()
    writers = []
    done = 0.0
    for i, plan in enumerate(plans):
        wr = timed_layer(plan, profile, state, areas)
        writers.append(wr)
        remaining = 0.0
        if 0 < i < count and after[0] > after[i]:
            remaining = done * after[i] / (after[0] - after[i])
        yield _block(plan, wr, profile, int(100 * i / count) if count else 0,
                     max(0, math.ceil(remaining / 60)))
        done += sum(wr.log.times().values())
    yield _end(profile, _stats(writers, profile))


def _block(plan: LayerPlan, wr: Writer, profile: Profile, pct: int, minutes: int) -> str:
    flavor = profile.machine.flavor
    lines = [*layer_marks(plan, flavor), progress_command(flavor, pct, minutes)]
    body = wr.text()
    return "\n".join(lines) + ("\n" + body + "\n" if body else "\n")


def _stats(writers: list[Writer], profile: Profile) -> GcodeStats:
    by_feature: dict[str, float] = {}
    for wr in writers:
        for k, v in wr.log.times().items():
            by_feature[k] = by_feature.get(k, 0.0) + v
    filament = sum(w.filament for w in writers)
    fil = profile.filament
    grams = filament * math.pi * fil.diameter ** 2 / 4 / 1000 * fil.density
    return GcodeStats(len(writers), filament, grams, grams / 1000 * fil.cost,
                      sum(by_feature.values()), sum(w.retractions for w in writers), by_feature)


def _header(profile: Profile, model_name: str) -> str:
    pr = profile.print
    return "\n".join([
        f"; generated by frepslice {VERSION}",
        f"; model: {model_name}",
        f"; printer: {profile.machine.name} (profile {profile.name})",
        f"; flavor = {profile.machine.flavor}",
        f"; layer_height = {pr.layer_height:g}",
        *([f"; adaptive_layers = {pr.layer_height_min:g}-{pr.layer_height_max:g} mm, "
           f"cusp {pr.cusp_height:g} mm"] if pr.adaptive_layers else []),
        f"; extrusion_width = {pr.extrusion_width:g}",
        f"; perimeters = {pr.perimeters}",
        f"; fill_density = {_density_text(pr.infill_density)}",
        f"; fill_pattern = {pr.infill_pattern}",
        f"; support_material = {pr.support_material}",
        f"; resolution = {pr.resolution:g}",
    ]) + "\n"


def _density_text(density: object) -> str:
    """``20%`` for a number, else the field's name (``surface:0.1,0.6,3``)."""
    if isinstance(density, int | float):
        return f"{density * 100:g}%"
    return str(getattr(density, "spec", density))


#: A start G-code that mentions these sets the bed (nozzle) temperature itself.
_SETS_BED = re.compile(r"\bM1(?:40|90)\b|heater_bed|\{temperature\.bed", re.IGNORECASE)
_SETS_NOZZLE = re.compile(r"\bM10[49]\b|\bM568\b|\bM116\b|HEATER=extruder|"
                          r"\{temperature\.nozzle", re.IGNORECASE)


def heat_commands(profile: Profile) -> str:
    """Heat and wait for the bed, then the nozzle, unless the start G-code does either itself.

    A profile whose start G-code only homes (a partial profile, the bare
    defaults) would otherwise extrude cold; one that heats in its own way
    (commands, or a macro given ``{temperature....}``) is left as it is, and
    ``gcode.autoemit_temperatures = false`` turns this off.
    """
    if not profile.gcode.autoemit_temperatures:
        return ""
    flavor, start, t = profile.machine.flavor, profile.gcode.start, profile.temperature
    out = []
    if not _SETS_BED.search(start):
        out += [f"M140 S{t.bed_first_layer:g} ; set bed temperature",
                f"M190 S{t.bed_first_layer:g} ; wait for bed temperature"]
    if not _SETS_NOZZLE.search(start):
        if flavor == "reprapfirmware":
            out += [f"M568 P0 S{t.nozzle_first_layer:g} A2 ; tool 0 temperature",
                    "M116 P0 ; wait for tool 0"]
        else:
            out += [f"M104 S{t.nozzle_first_layer:g} ; set extruder temperature",
                    f"M109 S{t.nozzle_first_layer:g} ; wait for extruder temperature"]
    return "".join(line + "\n" for line in out)


def _start(profile: Profile, layers: int = 0) -> str:
    mode = "M82 ; absolute extrusion" if profile.gcode.absolute_extrusion else \
        "M83 ; relative extrusion"
    extra = f"SET_PRINT_STATS_INFO TOTAL_LAYER={layers}\n" \
        if profile.machine.flavor == "klipper" and layers else ""
    return (heat_commands(profile) + _expand(profile.gcode.start, profile)
            + f"G21 ; millimetres\nG90\n{mode}\nG92 E0\n" + extra)


def start_block(profile: Profile) -> str:
    """The start G-code as far as it can be written before slicing (no layer count)."""
    return _start(profile, 0)


def _end(profile: Profile, stats: GcodeStats) -> str:
    flavor = profile.machine.flavor
    per = "".join(f"; estimated time [{k}] = {format_duration(v)}\n"
                  for k, v in sorted(stats.time_by_feature.items()) if v > 0.5)
    return (
        progress_command(flavor, 100, 0) + "\n"
        + fan_command(flavor, 0.0) + "\n"
        + _expand(profile.gcode.end, profile)
        + f"; filament used [mm] = {stats.filament_mm:.2f}\n"
        + f"; filament used [g] = {stats.filament_g:.2f}\n"
        + f"; filament cost = {stats.filament_cost:.2f}\n"
        + f"; total layers count = {stats.layers}\n"
        + f"; retractions = {stats.retractions}\n"
        + per
        + f"; estimated printing time (normal mode) = {format_duration(stats.time_s)}\n"
    )
