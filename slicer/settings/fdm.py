"""Profiles: one frozen dataclass per concern, loaded from TOML with validation."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from slicer.settings.base import (
    ProfileError,
    build_profile,
    describe_overrides,
    is_builtin,
    override,
    read_profile_data,
    section_values,
    setting,
    shown,
)

__all__ = [
    "DEFAULT_PROFILE",
    "MAX_THUMBNAIL",
    "Filament",
    "GcodeSettings",
    "Machine",
    "Process",
    "Profile",
    "Retraction",
    "Serial",
    "Speeds",
    "Cooling",
    "Temperatures",
    "apply_overrides",
    "override_lines",
    "load_profile",
    "parse_sizes",
]


@dataclass(frozen=True)
class Machine:
    """The printer's geometry and firmware."""

    name: str = setting("generic", "printer name shown in the G-code header")
    bed_x: float = setting(200.0, "bed size in x, mm", lo=10, hi=2000)
    bed_y: float = setting(200.0, "bed size in y, mm", lo=10, hi=2000)
    max_z: float = setting(200.0, "build height, mm", lo=10, hi=2000)
    nozzle_diameter: float = setting(0.4, "nozzle diameter, mm", lo=0.05, hi=3.0)
    flavor: str = setting("marlin2", "G-code flavour",
                     choices=("marlin", "marlin2", "klipper", "reprapfirmware"))
    max_acceleration: float = setting(1000.0, "printing acceleration (time estimates), mm/s^2",
                                 lo=10, hi=100000)
    travel_acceleration: float = setting(0.0, "travel acceleration, mm/s^2 (0: max_acceleration)",
                                    lo=10, hi=100000, zero=True)
    max_jerk: float = setting(8.0, "largest instantaneous speed change at a corner, mm/s",
                         lo=0, hi=1000)
    max_z_speed: float = setting(12.0, "z feed rate for layer changes and z-hop, mm/s",
                            lo=0.5, hi=1000)


@dataclass(frozen=True)
class Filament:
    """The filament's size, density and price."""

    diameter: float = setting(1.75, "filament diameter, mm", lo=0.5, hi=5.0)
    density: float = setting(1.24, "density, g/cm^3", lo=0.1, hi=25)
    cost: float = setting(25.0, "price per kg, in your currency", lo=0, hi=100000)


@dataclass(frozen=True)
class Temperatures:
    """Nozzle and bed temperatures in degrees Celsius."""

    nozzle: float = setting(210.0, "nozzle temperature", lo=0, hi=450)
    nozzle_first_layer: float = setting(215.0, "nozzle temperature on the first layer", lo=0,
                                        hi=450)
    bed: float = setting(60.0, "bed temperature", lo=0, hi=150)
    bed_first_layer: float = setting(60.0, "bed temperature on the first layer", lo=0, hi=150)


@dataclass(frozen=True)
class Process:
    """Layers, walls, skins and infill."""

    layer_height: float = setting(0.2, "layer height, mm", lo=0.01, hi=2.0)
    first_layer_height: float = setting(0.2, "height of the first layer, mm", lo=0.01, hi=2.0)
    resolution: float = setting(0.05, "sampling pitch of the model per layer, mm", lo=0.001, hi=1.0)
    extrusion_width: float = setting(0.45, "extrusion width, mm", lo=0.05, hi=5.0)
    perimeters: int = setting(2, "number of perimeters", lo=0, hi=50)
    top_layers: int = setting(5, "solid layers at the top", lo=0, hi=100)
    bottom_layers: int = setting(4, "solid layers at the bottom", lo=0, hi=100)
    infill_density: float = setting(0.2, "sparse infill density, 0 to 1; or a named field, "
                                    "e.g. \"surface:0.1,0.6,3\" (slicer.settings.density)",
                                    lo=0.01, hi=1, zero=True, field=True)
    infill_angle: float = setting(45.0, "infill direction in degrees; alternates by 90 per layer",
                             lo=-360, hi=360)
    adaptive_layers: bool = setting(False, "choose each layer's height from the surface's "
                                    "slope, between layer_height_min and layer_height_max")
    layer_height_min: float = setting(0.07, "thinnest adaptive layer, mm", lo=0.01, hi=2.0)
    layer_height_max: float = setting(0.3, "thickest adaptive layer, mm", lo=0.01, hi=2.0)
    cusp_height: float = setting(0.03, "largest distance between the stepped print and the "
                                 "true surface that adaptive layers allow, mm", lo=0.001, hi=1.0)
    layer_height_ratio: float = setting(1.5, "largest ratio between the heights of neighbouring "
                                        "adaptive layers", lo=1.05, hi=10)
    skirt_loops: int = setting(1, "skirt loops around the first layer", lo=0, hi=20)
    skirt_distance: float = setting(3.0, "distance of the skirt from the model, mm", lo=0, hi=100)
    external_perimeter_width: float = setting(0.0, "external perimeter width, mm "
                                         "(0: extrusion_width)", lo=0.05, hi=5.0, zero=True)
    first_layer_width: float = setting(0.0, "extrusion width on the first layer, mm "
                                  "(0: extrusion_width)", lo=0.05, hi=5.0, zero=True)
    wall_order: str = setting("internal-first", "which perimeter is printed first",
                         choices=("internal-first", "external-first"))
    seam: str = setting("aligned", "where closed loops start",
                   choices=("aligned", "nearest", "rear", "random"))
    thin_walls: bool = setting(True, "print parts narrower than two perimeters as single lines")
    fill_gaps: bool = setting(True, "fill gaps between perimeters with lines of the gap's width")
    overhangs: bool = setting(True, "print walls over air (bead centre outside the layer below) "
                         "as overhang perimeters, at bridge speed with the bridge fan")
    min_line_width: float = setting(0.2, "narrowest thin-wall or gap-fill line, mm", lo=0.01,
                                    hi=5.0)
    infill_pattern: str = setting("rectilinear", "sparse infill pattern",
                             choices=("rectilinear", "grid", "triangles", "honeycomb",
                                      "concentric", "gyroid"))
    solid_pattern: str = setting("monotonic", "solid infill pattern",
                            choices=("rectilinear", "monotonic"))
    narrow_skins: str = setting("concentric", "solid areas under 4 line widths across (the rings "
                           "a sloped surface leaves): concentric loops, or the solid pattern",
                           choices=("concentric", "pattern"))
    infill_overlap: float = setting(0.25, "infill overlap with the innermost perimeter, fraction "
                               "of the extrusion width", lo=0, hi=1)
    solid_infill_overlap: float = setting(0.15, "solid, top and bridge infill overlap with the "
                                     "innermost perimeter, fraction of the extrusion width "
                                     "(solid lines abut the wall: more lays plastic twice)",
                                     lo=0, hi=1)
    bridge_flow: float = setting(1.0, "bridge flow ratio (a round bead of the nozzle's diameter)",
                            lo=0.1, hi=2.0)
    bridge_angle: float = setting(-1.0, "bridge direction in degrees (-1: the one that spans "
                             "the gap)", lo=-1, hi=360)
    brim_width: float = setting(0.0, "brim width around the first layer, mm", lo=0, hi=100)
    support_material: str = setting("none", "support material",
                      choices=("none", "build-plate", "everywhere"))
    support_angle: float = setting(45.0, "overhangs steeper than this from vertical get support, "
                              "degrees", lo=0, hi=89)
    support_pattern: str = setting("rectilinear", "support pattern",
                              choices=("rectilinear", "grid"))
    support_spacing: float = setting(2.0, "distance between support lines, mm", lo=0.1, hi=50)
    support_xy_gap: float = setting(0.4, "horizontal gap between support and model, mm",
                               lo=0, hi=20)
    support_z_gap: float = setting(0.2, "vertical gap between support and model, mm "
                              "(rounded to layers)", lo=0, hi=5)
    support_interface_layers: int = setting(2, "dense support layers under the model", lo=0, hi=50)
    support_interface_spacing: float = setting(0.65, "distance between interface lines, mm",
                                          lo=0.05, hi=20)

    @property
    def outer_width(self) -> float:
        """The external perimeter's width, mm."""
        return self.external_perimeter_width or self.extrusion_width

    def width_on(self, layer: int) -> float:
        """The extrusion width on layer ``layer`` (the first layer may differ), mm."""
        if layer == 0 and self.first_layer_width > 0:
            return self.first_layer_width
        return self.extrusion_width


@dataclass(frozen=True)
class Speeds:
    """Feed rates per feature, mm/s."""

    external_perimeter: float = setting(25.0, "external perimeter speed", lo=1, hi=1000)
    perimeter: float = setting(45.0, "perimeter speed", lo=1, hi=1000)
    infill: float = setting(80.0, "sparse infill speed", lo=1, hi=1000)
    solid_infill: float = setting(60.0, "solid infill speed", lo=1, hi=1000)
    top_solid_infill: float = setting(40.0, "top solid infill speed", lo=1, hi=1000)
    skirt: float = setting(30.0, "skirt and brim speed", lo=1, hi=1000)
    bridge: float = setting(25.0, "bridge infill speed", lo=1, hi=1000)
    gap_fill: float = setting(30.0, "gap fill and thin wall speed", lo=1, hi=1000)
    support: float = setting(50.0, "support speed", lo=1, hi=1000)
    support_interface: float = setting(40.0, "support interface speed", lo=1, hi=1000)
    first_layer: float = setting(20.0, "speed cap on the first layer", lo=1, hi=1000)
    travel: float = setting(150.0, "travel speed", lo=1, hi=2000)


@dataclass(frozen=True)
class Retraction:
    """Retraction on travel moves that leave an island."""

    length: float = setting(0.8, "retraction length, mm", lo=0, hi=20)
    speed: float = setting(35.0, "retraction speed, mm/s", lo=1, hi=500)
    z_hop: float = setting(0.0, "lift during retracted travel, mm", lo=0, hi=10)
    min_travel: float = setting(1.0, "travels shorter than this never retract, mm", lo=0, hi=100)
    firmware: bool = setting(False, "firmware retraction (G10/G11); the firmware sets length "
                        "and speed")
    combing: bool = setting(True, "keep travels inside the part, to avoid retracting")


@dataclass(frozen=True)
class Cooling:
    """Part fan and slowing down for short layers."""

    fan_speed: float = setting(1.0, "part fan, 0 to 1", lo=0, hi=1)
    bridge_fan_speed: float = setting(1.0, "part fan on bridges, 0 to 1", lo=0, hi=1)
    disable_fan_first_layers: int = setting(1, "layers printed with the fan off", lo=0, hi=1000)
    min_layer_time: float = setting(10.0, "layers faster than this are slowed down, s",
                               lo=0, hi=1000)
    min_print_speed: float = setting(10.0, "slowing down stops at this speed, mm/s",
                                lo=1, hi=1000)


@dataclass(frozen=True)
class GcodeSettings:
    """Start and end G-code and the extrusion mode.

    ``start`` and ``end`` may use placeholders ``{section.key}`` for any profile
    value, e.g. ``{temperature.nozzle_first_layer}``.
    """

    start: str = setting("G28 ; home\n", "G-code before the print", lines=True)
    end: str = setting("M104 S0\nM140 S0\nM84\n", "G-code after the print",
                       lines=True)
    absolute_extrusion: bool = setting(True, "absolute (M82) or relative (M83) E values")
    arc_fitting: bool = setting(False, "write curved paths as G2/G3 arcs (the firmware must "
                           "support them)")
    arc_tolerance: float = setting(0.02, "largest distance of an arc from the path it replaces, mm",
                              lo=0.001, hi=1.0)
    thumbnails: str = setting("", "PNG thumbnails embedded at the top, as WxH,WxH "
                         "(e.g. 16x16,220x124); empty: none")
    autoemit_temperatures: bool = setting(
        True, "heat the bed and nozzle to their first-layer temperatures and wait, before the "
        "start G-code, unless it sets those temperatures itself")


@dataclass(frozen=True)
class Serial:
    """How a printer connected by USB is streamed to."""

    baud: int = setting(115200, "baud rate", lo=1200, hi=4000000)
    rx_buffer: int = setting(127, "firmware receive buffer in bytes (window size)", lo=16, hi=65536)


_SECTIONS: dict[str, type] = {
    "machine": Machine,
    "filament": Filament,
    "temperature": Temperatures,
    "print": Process,
    "speed": Speeds,
    "retraction": Retraction,
    "cooling": Cooling,
    "gcode": GcodeSettings,
    "serial": Serial,
}


@dataclass(frozen=True)
class Profile:
    """A whole printer profile: one settings object per concern."""

    name: str = "generic"
    machine: Machine = field(default_factory=Machine)
    filament: Filament = field(default_factory=Filament)
    temperature: Temperatures = field(default_factory=Temperatures)
    print: Process = field(default_factory=Process)
    speed: Speeds = field(default_factory=Speeds)
    retraction: Retraction = field(default_factory=Retraction)
    cooling: Cooling = field(default_factory=Cooling)
    gcode: GcodeSettings = field(default_factory=GcodeSettings)
    serial: Serial = field(default_factory=Serial)

    def values(self) -> dict[str, Any]:
        """Every setting as ``{"section.key": value}``."""
        return section_values(self, _SECTIONS)


def _validate_whole(source: str, p: Profile) -> Profile:
    if p.print.extrusion_width < p.machine.nozzle_diameter * 0.6:
        raise ProfileError(f"{source} [print] extrusion_width: must be at least 0.6 x the "
                           f"nozzle diameter ({p.machine.nozzle_diameter:g} mm)")
    for key in ("external_perimeter_width", "first_layer_width"):
        width = getattr(p.print, key)
        if 0 < width < p.machine.nozzle_diameter * 0.6:
            raise ProfileError(f"{source} [print] {key}: must be 0 (extrusion_width) or at "
                               f"least 0.6 x the nozzle diameter "
                               f"({p.machine.nozzle_diameter:g} mm; got {width:g})")
    if p.print.layer_height > p.machine.nozzle_diameter:
        raise ProfileError(f"{source} [print] layer_height: must not exceed the nozzle "
                           f"diameter ({p.machine.nozzle_diameter:g} mm)")
    if p.print.first_layer_height > p.machine.nozzle_diameter:
        raise ProfileError(f"{source} [print] first_layer_height: must not exceed the nozzle "
                           f"diameter ({p.machine.nozzle_diameter:g} mm)")
    if p.print.layer_height >= p.print.extrusion_width:
        raise ProfileError(f"{source} [print] layer_height: must be below extrusion_width")
    _validate_adaptive(source, p)
    try:
        parse_sizes(p.gcode.thumbnails)
    except ValueError as exc:
        raise ProfileError(f"{source} [gcode] thumbnails: {exc}") from None
    known = p.values()
    for key in ("start", "end"):
        template = getattr(p.gcode, key)
        for name in re.findall(r"\{([^{}]*)\}", template):
            if name not in known:
                raise ProfileError(f"{source} [gcode] {key}: unknown placeholder {{{name}}}")
        text = re.sub(r"\{([^{}]*)\}", lambda m: str(known[m.group(1)]), template)
        for number, line in enumerate(text.splitlines(), start=1):
            command = " ".join(line.split(";", 1)[0].split())
            if len(command) > MAX_GCODE_COMMAND:
                raise ProfileError(f"{source} [gcode] {key}: line {number} is a command of "
                                   f"{len(command)} characters; printers read at most "
                                   f"{MAX_GCODE_COMMAND}")
    return p


#: Adaptive layers lie within these fractions of the nozzle diameter (PrusaSlicer's
#: customary limits: thinner layers starve the flow, thicker ones do not bond).
ADAPTIVE_NOZZLE_LIMITS = (0.1, 0.75)


def _validate_adaptive(source: str, p: Profile) -> None:
    pr, d = p.print, p.machine.nozzle_diameter
    if pr.layer_height_min > pr.layer_height_max:
        raise ProfileError(f"{source} [print] layer_height_min: must not exceed "
                           f"layer_height_max ({pr.layer_height_max:g} mm; got "
                           f"{pr.layer_height_min:g})")
    if not pr.adaptive_layers:
        return
    lo, hi = (k * d for k in ADAPTIVE_NOZZLE_LIMITS)
    if pr.layer_height_min < lo - 1e-12:
        raise ProfileError(f"{source} [print] layer_height_min: must be at least "
                           f"{ADAPTIVE_NOZZLE_LIMITS[0]:g} x the nozzle diameter ({lo:g} mm; "
                           f"got {pr.layer_height_min:g})")
    if pr.layer_height_max > hi + 1e-12 or pr.layer_height_max >= pr.extrusion_width:
        raise ProfileError(f"{source} [print] layer_height_max: must be at most "
                           f"{ADAPTIVE_NOZZLE_LIMITS[1]:g} x the nozzle diameter ({hi:g} mm) "
                           f"and below extrusion_width (got {pr.layer_height_max:g})")


#: Longest command of the start and end G-code, characters, comment removed (Marlin's
#: ``MAX_CMD_SIZE``; the print host refuses longer ones too).
MAX_GCODE_COMMAND = 96


#: The printer a profile file builds on unless it says ``inherits = "..."``.
DEFAULT_PROFILE = "prusa-mk3s"

#: How deep ``inherits`` may chain before it is taken for a loop.
MAX_INHERITS = 8


def profile_from_dict(data: dict[str, Any], source: str, *, _depth: int = 0) -> Profile:
    """Build a validated profile from parsed TOML ``data``; ``source`` names it in errors.

    A profile file holds only what differs from the profile it inherits:
    ``inherits = "NAME"`` (a built-in profile or another file), by default
    :data:`DEFAULT_PROFILE`, so a file with a few keys still describes a whole
    printer that heats before it prints. ``inherits = ""`` starts from the bare
    defaults, as the built-in profiles do.
    """
    body = data.get("process", "fdm")
    if body != "fdm":
        raise ProfileError(f"{source} process: {shown(body)} is not an FDM process")
    parent = data.get("inherits", "" if is_builtin(source) else DEFAULT_PROFILE)
    if not isinstance(parent, str):
        raise ProfileError(f"{source} inherits: expected a profile name or file "
                           f"(got {shown(parent)})")
    if _depth >= MAX_INHERITS:
        raise ProfileError(f"{source} inherits: more than {MAX_INHERITS} levels (a loop?)")
    base = Profile()
    if parent:
        parent_data, parent_source = read_profile_data(parent)
        base = profile_from_dict(parent_data, parent_source, _depth=_depth + 1)
    own = {k: v for k, v in data.items() if k != "inherits"}
    return _validate_whole(source, build_profile(own, source, base, _SECTIONS))


def load_profile(name_or_path: str) -> Profile:
    """Load an FDM profile: a built-in one by name, or a TOML file by path."""
    data, source = read_profile_data(name_or_path)
    return profile_from_dict(data, source)


def apply_overrides(profile: Profile, overrides: list[str]) -> Profile:
    """Apply ``--set key=value`` overrides; ``key`` is ``section.key`` or an unambiguous key."""
    return _validate_whole("--set", override(profile, overrides, _SECTIONS))


def override_lines(profile: Profile, overrides: list[str]) -> list[str]:
    """``[section] key = value (unit)`` for each override as applied to ``profile``."""
    return describe_overrides(profile, overrides, _SECTIONS)


#: The largest side (px) of a G-code thumbnail.
MAX_THUMBNAIL = 1024


def parse_sizes(text: str) -> list[tuple[int, int]]:
    """Sizes from ``"16x16,220x124"`` (empty text: none); ValueError naming the bad item."""
    sizes: list[tuple[int, int]] = []
    for item in text.split(","):
        item = item.strip().lower()
        if not item:
            continue
        m = re.fullmatch(r"(\d+)\s*x\s*(\d+)", item)
        if m is None:
            raise ValueError(f"thumbnail size {item!r}: expected WIDTHxHEIGHT, e.g. 220x124")
        w, h = int(m.group(1)), int(m.group(2))
        if not (1 <= w <= MAX_THUMBNAIL and 1 <= h <= MAX_THUMBNAIL):
            raise ValueError(f"thumbnail size {item!r}: each side must be 1..{MAX_THUMBNAIL} px")
        sizes.append((w, h))
    return sizes
