"""Powder-bed (``sls``) and resin (``msla``) profiles: frozen sections validated from TOML."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from slicer.settings.base import (
    ProfileError,
    build_profile,
    describe_overrides,
    override,
    profile_process,
    read_profile_data,
    section_values,
    setting,
    shown,
)

__all__ = ["CliSettings", "Display", "Layers", "BuildMachine", "Material", "RasterProfile", "Scan",
           "apply_raster_overrides", "load_raster_profile", "profile_process",
           "raster_override_lines"]

#: Processes this package slices for.
RASTER_PROCESSES = ("sls", "msla")


@dataclass(frozen=True)
class BuildMachine:
    """The build area and the largest image the machine (or its software) takes."""

    name: str = setting("generic", "machine name shown in outputs")
    build_x: float = setting(200.0, "build area in x, mm (msla: from the display)", lo=10,
                             hi=2000)
    build_y: float = setting(200.0, "build area in y, mm (msla: from the display)", lo=10,
                             hi=2000)
    max_z: float = setting(200.0, "build height, mm", lo=10, hi=2000)
    max_image_px: int = setting(16384, "largest image side in pixels", lo=16, hi=65536)


@dataclass(frozen=True)
class Layers:
    """Layer thickness and the raster pitch."""

    layer_height: float = setting(0.1, "layer height, mm", lo=0.01, hi=1.0)
    pixel_pitch: float = setting(0.05, "pixel pitch of layer images (and contour sampling), mm",
                            lo=0.001, hi=1.0)
    tile: int = setting(16, "smallest tile, px, that the interval evaluator tries to prove "
                   "full or empty (0: evaluate every pixel)", lo=0, hi=1024)


@dataclass(frozen=True)
class Scan:
    """Laser contours and hatches for vector (CLI) output."""

    beam_diameter: float = setting(0.45, "laser spot diameter, mm", lo=0.01, hi=5)
    contour_offset: float = setting(0.0, "inward offset of the contour beyond the beam radius, mm",
                               lo=-2, hi=5)
    contour: bool = setting(True, "scan a contour around each region")
    hatch_spacing: float = setting(0.15, "distance between hatch lines, mm", lo=0.01, hi=10)
    hatch_angle: float = setting(0.0, "hatch direction on the first layer, degrees", lo=-360,
                            hi=360)
    hatch_angle_step: float = setting(67.0, "turn of the hatch direction per layer, degrees",
                                 lo=-360, hi=360)
    stripe_width: float = setting(0.0, "hatch in stripes this wide, mm (0: no stripes)",
                             lo=0.1, hi=1000, zero=True)
    hatch_first: bool = setting(False, "write hatches before contours in each layer")


@dataclass(frozen=True)
class CliSettings:
    """Common Layer Interface details."""

    label: str = setting("part", "part label written as $$LABEL/1,<label>")
    hatch_code: int = setting(132, "binary command code for long hatches (132 by most readers, "
                         "131 for AbFab3D)", lo=131, hi=132)


@dataclass(frozen=True)
class Display:
    """A resin printer's LCD: size in pixels, orientation and mirroring of the images."""

    printer_model: str = setting("SL1S", "printerModel the firmware checks")
    printer_variant: str = setting("", "printerVariant (a mismatch only warns)")
    printer_profile: str = setting("Original Prusa SL1S SPEED",
                                   "printerProfile written to config.ini")
    pixels_x: int = setting(2560, "display pixels along the printer's x axis", lo=16, hi=65536)
    pixels_y: int = setting(1620, "display pixels along the printer's y axis", lo=16, hi=65536)
    orientation: str = setting("portrait", "image orientation; portrait: printer x runs down the "
                          "image height", choices=("portrait", "landscape"))
    mirror_x: bool = setting(True, "mirror the image along x (display_mirror_x)")
    mirror_y: bool = setting(False, "mirror the image along y (display_mirror_y)")


@dataclass(frozen=True)
class Material:
    """Resin exposure."""

    name: str = setting("Generic resin", "materialName written to config.ini")
    exposure_time: float = setting(2.0, "exposure per layer, s", lo=0.1, hi=120)
    exposure_time_first: float = setting(25.0, "exposure of the first layers, s", lo=0.1, hi=300)
    fade_layers: int = setting(10, "layers fading from the first to the normal exposure (numFade)",
                          lo=0, hi=200)
    layer_overhead: float = setting(2.9, "time per layer besides exposure (tilt, moves), s",
                               lo=0, hi=120)


_SECTIONS: dict[str, dict[str, type]] = {
    "sls": {"machine": BuildMachine, "layers": Layers, "scan": Scan, "cli": CliSettings},
    "msla": {"machine": BuildMachine, "layers": Layers, "display": Display, "material": Material},
}


@dataclass(frozen=True)
class RasterProfile:
    """A powder-bed or resin profile; sections a process does not use keep their defaults."""

    name: str = "generic"
    process: str = "sls"
    source: str = "<defaults>"
    machine: BuildMachine = field(default_factory=BuildMachine)
    layers: Layers = field(default_factory=Layers)
    scan: Scan = field(default_factory=Scan)
    cli: CliSettings = field(default_factory=CliSettings)
    display: Display = field(default_factory=Display)
    material: Material = field(default_factory=Material)

    @property
    def build_area(self) -> tuple[float, float, float]:
        """Build volume ``(x, y, z)`` in mm; a resin printer's area is its display."""
        if self.process == "msla":
            p = self.layers.pixel_pitch
            return (self.display.pixels_x * p, self.display.pixels_y * p, self.machine.max_z)
        return (self.machine.build_x, self.machine.build_y, self.machine.max_z)

    def values(self) -> dict[str, Any]:
        """Every setting of this process as ``{"section.key": value}``."""
        return section_values(self, _SECTIONS[self.process])


def _validate(p: RasterProfile, source: str) -> RasterProfile:
    if p.process == "msla":
        m = p.machine
        for key in ("build_x", "build_y"):
            if getattr(m, key) != getattr(BuildMachine(), key):
                raise ProfileError(f"{source} [machine] {key}: a resin printer's build area "
                                   "is its display ([display] pixels_x, pixels_y)")
        for key in ("pixels_x", "pixels_y"):
            if getattr(p.display, key) > m.max_image_px:
                raise ProfileError(f"{source} [display] {key}: {getattr(p.display, key)} px "
                                   f"is larger than the machine allows ({m.max_image_px} px)")
    if p.process == "sls" and p.layers.pixel_pitch > p.scan.hatch_spacing / 2:
        # The bitmap stands in for the scan pattern: it must resolve the hatch spacing.
        raise ProfileError(f"{source} [layers] pixel_pitch: must be at most half the hatch "
                           f"spacing ({p.scan.hatch_spacing:g} mm)")
    return p


def profile_from_data(data: dict[str, Any], source: str) -> RasterProfile:
    """A validated profile from parsed TOML ``data`` of process ``sls`` or ``msla``."""
    process = profile_process(data, source)
    if process not in RASTER_PROCESSES:
        raise ProfileError(f"{source} process: {shown(process)} is not a powder-bed or resin "
                           "process")
    base = RasterProfile(process=process, source=source)
    prof = build_profile(data, source, base, _SECTIONS[process],
                         unknown=f"unknown section for process {process!r}")
    return _validate(prof, source)


def load_raster_profile(name_or_path: str) -> RasterProfile:
    """Load an ``sls`` or ``msla`` profile: a built-in one by name, or a TOML file by path."""
    data, source = read_profile_data(name_or_path)
    return profile_from_data(data, source)


def apply_raster_overrides(profile: RasterProfile, overrides: list[str]) -> RasterProfile:
    """Apply ``--set key=value``; ``key`` is ``section.key`` or a key only one section has."""
    changed = override(profile, overrides, _SECTIONS[profile.process],
                       unknown=f"unknown section for process {profile.process!r}")
    return _validate(changed, "--set")


def raster_override_lines(profile: RasterProfile, overrides: list[str]) -> list[str]:
    """``[section] key = value (unit)`` for each override as applied to ``profile``."""
    return describe_overrides(profile, overrides, _SECTIONS[profile.process])
