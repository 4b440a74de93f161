"""Profiles: one frozen dataclass per concern, loaded from TOML with validation."""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = [
    "MAX_THUMBNAIL",
    "Filament",
    "GcodeSettings",
    "Machine",
    "Process",
    "Profile",
    "ProfileError",
    "Retraction",
    "Serial",
    "Speeds",
    "Cooling",
    "Temperatures",
    "apply_overrides",
    "build_section",
    "builtin_profiles",
    "load_profile",
    "parse_sizes",
    "parse_overrides",
    "read_profile_data",
]


class ProfileError(Exception):
    """A profile or override is invalid; the message names the file and key."""


def _f(default: Any, doc: str, lo: float | None = None, hi: float | None = None,
       above: float | None = None, choices: tuple[str, ...] | None = None) -> Any:
    meta = {"doc": doc, "min": lo, "max": hi, "above": above, "choices": choices}
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class Machine:
    """The printer's geometry and firmware."""

    name: str = _f("generic", "printer name shown in the G-code header")
    bed_x: float = _f(200.0, "bed size in x, mm", above=0, hi=2000)
    bed_y: float = _f(200.0, "bed size in y, mm", above=0, hi=2000)
    max_z: float = _f(200.0, "build height, mm", above=0, hi=2000)
    nozzle_diameter: float = _f(0.4, "nozzle diameter, mm", lo=0.05, hi=3.0)
    flavor: str = _f("marlin2", "G-code flavour",
                     choices=("marlin", "marlin2", "klipper", "reprapfirmware"))
    max_acceleration: float = _f(1000.0, "printing acceleration (time estimates), mm/s^2",
                                 above=0, hi=100000)
    travel_acceleration: float = _f(0.0, "travel acceleration, mm/s^2 (0: max_acceleration)",
                                    lo=0, hi=100000)
    max_jerk: float = _f(8.0, "largest instantaneous speed change at a corner, mm/s",
                         lo=0, hi=1000)
    max_z_speed: float = _f(12.0, "z feed rate for layer changes and z-hop, mm/s",
                            above=0, hi=1000)


@dataclass(frozen=True)
class Filament:
    """The filament's size, density and price."""

    diameter: float = _f(1.75, "filament diameter, mm", lo=0.5, hi=5.0)
    density: float = _f(1.24, "density, g/cm^3", above=0, hi=25)
    cost: float = _f(25.0, "price per kg, in your currency", lo=0, hi=100000)


@dataclass(frozen=True)
class Temperatures:
    """Nozzle and bed temperatures in degrees Celsius."""

    nozzle: float = _f(210.0, "nozzle temperature", lo=0, hi=450)
    nozzle_first_layer: float = _f(215.0, "nozzle temperature on the first layer", lo=0, hi=450)
    bed: float = _f(60.0, "bed temperature", lo=0, hi=150)
    bed_first_layer: float = _f(60.0, "bed temperature on the first layer", lo=0, hi=150)


@dataclass(frozen=True)
class Process:
    """Layers, walls, skins and infill."""

    layer_height: float = _f(0.2, "layer height, mm", lo=0.01, hi=2.0)
    first_layer_height: float = _f(0.2, "height of the first layer, mm", lo=0.01, hi=2.0)
    resolution: float = _f(0.05, "sampling pitch of the model per layer, mm", lo=0.001, hi=1.0)
    extrusion_width: float = _f(0.45, "extrusion width, mm", lo=0.05, hi=5.0)
    perimeters: int = _f(2, "number of perimeters", lo=0, hi=50)
    top_layers: int = _f(5, "solid layers at the top", lo=0, hi=100)
    bottom_layers: int = _f(4, "solid layers at the bottom", lo=0, hi=100)
    infill_density: float = _f(0.2, "sparse infill density, 0 to 1", lo=0, hi=1)
    infill_angle: float = _f(45.0, "infill direction in degrees; alternates by 90 per layer",
                             lo=-360, hi=360)
    skirt_loops: int = _f(1, "skirt loops around the first layer", lo=0, hi=20)
    skirt_distance: float = _f(3.0, "distance of the skirt from the model, mm", lo=0, hi=100)
    external_perimeter_width: float = _f(0.0, "external perimeter width, mm "
                                         "(0: extrusion_width)", lo=0, hi=5.0)
    first_layer_width: float = _f(0.0, "extrusion width on the first layer, mm "
                                  "(0: extrusion_width)", lo=0, hi=5.0)
    wall_order: str = _f("internal-first", "which perimeter is printed first",
                         choices=("internal-first", "external-first"))
    seam: str = _f("aligned", "where closed loops start",
                   choices=("aligned", "nearest", "rear", "random"))
    thin_walls: bool = _f(True, "print parts narrower than two perimeters as single lines")
    fill_gaps: bool = _f(True, "fill gaps between perimeters with lines of the gap's width")
    overhangs: bool = _f(True, "print walls over air (bead centre outside the layer below) "
                         "as overhang perimeters, at bridge speed with the bridge fan")
    min_line_width: float = _f(0.2, "narrowest thin-wall or gap-fill line, mm", lo=0.01, hi=5.0)
    infill_pattern: str = _f("rectilinear", "sparse infill pattern",
                             choices=("rectilinear", "grid", "triangles", "honeycomb",
                                      "concentric", "gyroid"))
    solid_pattern: str = _f("monotonic", "solid infill pattern",
                            choices=("rectilinear", "monotonic"))
    narrow_skins: str = _f("concentric", "solid areas under 4 line widths across (the rings "
                           "a sloped surface leaves): concentric loops, or the solid pattern",
                           choices=("concentric", "pattern"))
    infill_overlap: float = _f(0.25, "infill overlap with the innermost perimeter, fraction "
                               "of the extrusion width", lo=0, hi=1)
    bridge_flow: float = _f(1.0, "bridge flow ratio (a round bead of the nozzle's diameter)",
                            lo=0.1, hi=2.0)
    bridge_angle: float = _f(-1.0, "bridge direction in degrees (-1: the one that spans "
                             "the gap)", lo=-1, hi=360)
    brim_width: float = _f(0.0, "brim width around the first layer, mm", lo=0, hi=100)
    support_material: str = _f("none", "support material",
                      choices=("none", "build-plate", "everywhere"))
    support_angle: float = _f(45.0, "overhangs steeper than this from vertical get support, "
                              "degrees", lo=0, hi=89)
    support_pattern: str = _f("rectilinear", "support pattern",
                              choices=("rectilinear", "grid"))
    support_spacing: float = _f(2.0, "distance between support lines, mm", lo=0.1, hi=50)
    support_xy_gap: float = _f(0.4, "horizontal gap between support and model, mm",
                               lo=0, hi=20)
    support_z_gap: float = _f(0.2, "vertical gap between support and model, mm "
                              "(rounded to layers)", lo=0, hi=5)
    support_interface_layers: int = _f(2, "dense support layers under the model", lo=0, hi=50)
    support_interface_spacing: float = _f(0.65, "distance between interface lines, mm",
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

    external_perimeter: float = _f(25.0, "external perimeter speed", above=0, hi=1000)
    perimeter: float = _f(45.0, "perimeter speed", above=0, hi=1000)
    infill: float = _f(80.0, "sparse infill speed", above=0, hi=1000)
    solid_infill: float = _f(60.0, "solid infill speed", above=0, hi=1000)
    top_solid_infill: float = _f(40.0, "top solid infill speed", above=0, hi=1000)
    skirt: float = _f(30.0, "skirt and brim speed", above=0, hi=1000)
    bridge: float = _f(25.0, "bridge infill speed", above=0, hi=1000)
    gap_fill: float = _f(30.0, "gap fill and thin wall speed", above=0, hi=1000)
    support: float = _f(50.0, "support speed", above=0, hi=1000)
    support_interface: float = _f(40.0, "support interface speed", above=0, hi=1000)
    first_layer: float = _f(20.0, "speed cap on the first layer", above=0, hi=1000)
    travel: float = _f(150.0, "travel speed", above=0, hi=2000)


@dataclass(frozen=True)
class Retraction:
    """Retraction on travel moves that leave an island."""

    length: float = _f(0.8, "retraction length, mm", lo=0, hi=20)
    speed: float = _f(35.0, "retraction speed, mm/s", above=0, hi=500)
    z_hop: float = _f(0.0, "lift during retracted travel, mm", lo=0, hi=10)
    min_travel: float = _f(1.0, "travels shorter than this never retract, mm", lo=0, hi=100)
    firmware: bool = _f(False, "firmware retraction (G10/G11); the firmware sets length "
                        "and speed")
    combing: bool = _f(True, "keep travels inside the part, to avoid retracting")


@dataclass(frozen=True)
class Cooling:
    """Part fan and slowing down for short layers."""

    fan_speed: float = _f(1.0, "part fan, 0 to 1", lo=0, hi=1)
    bridge_fan_speed: float = _f(1.0, "part fan on bridges, 0 to 1", lo=0, hi=1)
    disable_fan_first_layers: int = _f(1, "layers printed with the fan off", lo=0, hi=1000)
    min_layer_time: float = _f(10.0, "layers faster than this are slowed down, s",
                               lo=0, hi=1000)
    min_print_speed: float = _f(10.0, "slowing down stops at this speed, mm/s",
                                above=0, hi=1000)


@dataclass(frozen=True)
class GcodeSettings:
    """Start and end G-code and the extrusion mode.

    ``start`` and ``end`` may use placeholders ``{section.key}`` for any profile
    value, e.g. ``{temperature.nozzle_first_layer}``.
    """

    start: str = _f("G28 ; home\n", "G-code before the print")
    end: str = _f("M104 S0\nM140 S0\nM84\n", "G-code after the print")
    absolute_extrusion: bool = _f(True, "absolute (M82) or relative (M83) E values")
    arc_fitting: bool = _f(False, "write curved paths as G2/G3 arcs (the firmware must "
                           "support them)")
    arc_tolerance: float = _f(0.02, "largest distance of an arc from the path it replaces, mm",
                              lo=0.001, hi=1.0)
    thumbnails: str = _f("", "PNG thumbnails embedded at the top, as WxH,WxH "
                         "(e.g. 16x16,220x124); empty: none")


@dataclass(frozen=True)
class Serial:
    """How a printer connected by USB is streamed to."""

    baud: int = _f(115200, "baud rate", lo=1200, hi=4000000)
    rx_buffer: int = _f(127, "firmware receive buffer in bytes (window size)", lo=16, hi=65536)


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
        out: dict[str, Any] = {}
        for sec in _SECTIONS:
            for f in dataclasses.fields(getattr(self, sec)):
                out[f"{sec}.{f.name}"] = getattr(getattr(self, sec), f.name)
        return out


def _check(where: str, f: dataclasses.Field, value: Any) -> Any:
    """Validate one value against its field's type and range; return it converted."""
    # Annotations are strings here (postponed evaluation); every setting is one of four.
    kind = {"float": float, "int": int, "bool": bool, "str": str}[str(f.type)]
    if kind is bool:
        if not isinstance(value, bool):
            raise ProfileError(f"{where}: expected true or false (got {value!r})")
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ProfileError(f"{where}: expected an integer (got {value!r})")
    elif kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ProfileError(f"{where}: expected a number (got {value!r})")
        value = float(value)
    elif kind is str and not isinstance(value, str):
        raise ProfileError(f"{where}: expected a string (got {value!r})")
    m = f.metadata
    if m.get("min") is not None and value < m["min"]:
        raise ProfileError(f"{where}: must be at least {m['min']:g} (got {value!r})")
    if m.get("max") is not None and value > m["max"]:
        raise ProfileError(f"{where}: must be at most {m['max']:g} (got {value!r})")
    if m.get("above") is not None and value <= m["above"]:
        raise ProfileError(f"{where}: must be above {m['above']:g} (got {value!r})")
    if m.get("choices") and value not in m["choices"]:
        raise ProfileError(f"{where}: must be one of {', '.join(m['choices'])} (got {value!r})")
    return value


def build_section(source: str, sec: str, data: Any, base: Any) -> Any:
    """``base`` (a settings dataclass) with the TOML table ``data`` of section ``sec`` applied.

    Every key is checked against the field's type and range from its metadata; the
    errors name ``source``, the section and the key.
    """
    cls = type(base)
    if not isinstance(data, dict):
        raise ProfileError(f"{source} [{sec}]: expected a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    changes = {}
    for key, value in data.items():
        if key not in fields:
            raise ProfileError(f"{source} [{sec}] {key}: unknown key "
                               f"(expected one of: {', '.join(fields)})")
        changes[key] = _check(f"{source} [{sec}] {key}", fields[key], value)
    return dataclasses.replace(base, **changes)


def _validate_whole(source: str, p: Profile) -> Profile:
    if p.print.extrusion_width < p.machine.nozzle_diameter * 0.6:
        raise ProfileError(f"{source} [print] extrusion_width: must be at least 0.6 x the "
                           f"nozzle diameter ({p.machine.nozzle_diameter:g} mm)")
    if p.print.layer_height > p.machine.nozzle_diameter:
        raise ProfileError(f"{source} [print] layer_height: must not exceed the nozzle "
                           f"diameter ({p.machine.nozzle_diameter:g} mm)")
    if p.print.first_layer_height > p.machine.nozzle_diameter:
        raise ProfileError(f"{source} [print] first_layer_height: must not exceed the nozzle "
                           f"diameter ({p.machine.nozzle_diameter:g} mm)")
    if p.print.layer_height >= p.print.extrusion_width:
        raise ProfileError(f"{source} [print] layer_height: must be below extrusion_width")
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
    return p


def profile_from_dict(data: dict[str, Any], source: str) -> Profile:
    """Build a validated profile from parsed TOML ``data``; ``source`` names it in errors."""
    prof = Profile()
    changes: dict[str, Any] = {}
    for sec, body in data.items():
        if sec == "process":
            if body != "fdm":
                raise ProfileError(f"{source} process: {body!r} is not an FDM process")
            continue
        if sec == "name":
            if not isinstance(body, str):
                raise ProfileError(f"{source} name: expected a string")
            changes["name"] = body
            continue
        if sec not in _SECTIONS:
            raise ProfileError(f"{source} [{sec}]: unknown section "
                               f"(expected one of: {', '.join(_SECTIONS)})")
        changes[sec] = build_section(source, sec, body, getattr(prof, sec))
    return _validate_whole(source, dataclasses.replace(prof, **changes))


def builtin_profiles() -> dict[str, str]:
    """Names of the built-in profiles mapped to their machine's name and process.

    For example ``{"prusa-mk3s": "Original Prusa i3 MK3S (fdm)"}``.
    """
    out = {}
    for entry in sorted(resources.files("profiles").iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            machine = str(data.get("machine", {}).get("name", ""))
            out[entry.name[:-5]] = f"{machine} ({data.get('process', 'fdm')})"
    return out


def read_profile_data(name_or_path: str) -> tuple[dict[str, Any], str]:
    """The parsed TOML of a built-in profile (by name) or a file (by path), and its source.

    The top-level ``process`` key (``fdm`` when absent) says which pipeline reads it.
    """
    path = Path(name_or_path)
    if name_or_path.endswith(".toml") or path.exists():
        if not path.is_file():
            raise ProfileError(f"{name_or_path}: no such profile file")
        text, source = path.read_text(encoding="utf-8"), str(path)
    else:
        res = resources.files("profiles") / f"{name_or_path}.toml"
        if not res.is_file():
            known = ", ".join(builtin_profiles())
            raise ProfileError(f"unknown profile {name_or_path!r} (built-in: {known})")
        text, source = res.read_text(encoding="utf-8"), f"profiles/{name_or_path}.toml"
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"{source}: {exc}") from None


def load_profile(name_or_path: str) -> Profile:
    """Load an FDM profile: a built-in one by name, or a TOML file by path."""
    data, source = read_profile_data(name_or_path)
    return profile_from_dict(data, source)


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word is a string


def parse_overrides(overrides: list[str], keys: Iterable[str]) -> dict[str, dict[str, Any]]:
    """``--set key=value`` items as ``{section: {name: value}}``.

    ``keys`` are the profile's ``section.name`` keys; an item's key is one of
    them, or a name only one section has. Values are read as TOML, a bare word
    as a string.
    """
    by_key: dict[str, list[str]] = {}
    for full in keys:
        by_key.setdefault(full.split(".", 1)[1], []).append(full)
    data: dict[str, dict[str, Any]] = {}
    for item in overrides:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ProfileError(f"--set {item}: expected KEY=VALUE")
        if "." not in key:
            matches = by_key.get(key, [])
            if len(matches) != 1:
                hint = "ambiguous, use one of " + ", ".join(matches) if matches else "unknown key"
                raise ProfileError(f"--set {key}: {hint}")
            key = matches[0]
        sec, _, name = key.partition(".")
        data.setdefault(sec, {})[name] = _parse_value(text.strip())
    return data


def apply_overrides(profile: Profile, overrides: list[str]) -> Profile:
    """Apply ``--set key=value`` overrides; ``key`` is ``section.key`` or an unambiguous key."""
    data = parse_overrides(overrides, profile.values())
    for sec in data:
        if sec not in _SECTIONS:
            raise ProfileError(f"--set {sec}: unknown section")
    changes = {sec: build_section("--set", sec, body, getattr(profile, sec))
               for sec, body in data.items()}
    return _validate_whole("--set", dataclasses.replace(profile, **changes))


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
