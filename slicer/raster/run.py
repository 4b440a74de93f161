"""Slicing for powder-bed and resin profiles: the output's extension picks the format."""

from __future__ import annotations

import datetime as dt
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.parallel import Workers
from slicer.raster.common_layer import CliResult, write_cli
from slicer.raster.placement import plan_layers
from slicer.raster.sl1 import Sl1Result, write_sl1
from slicer.raster.stack import StackResult, write_png_stack
from slicer.sample.layers import format_ranges
from slicer.settings.raster import RasterProfile

__all__ = ["FORMATS", "RasterResult", "default_extension", "output_format", "slice_raster"]

#: Output formats per process, by file extension; the first is the default.
FORMATS: dict[str, dict[str, str]] = {
    "sls": {".cli": "cli", ".zip": "stack"},
    "msla": {".sl1": "sl1", ".sl1s": "sl1", ".zip": "stack"},
}

_WHAT = {"sls": "a powder-bed (sls)", "msla": "a resin (msla)"}

StageProgress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class RasterResult:
    """What was written: the writer's own result, a one-line summary, warnings for the user."""

    detail: StackResult | CliResult | Sl1Result
    summary: str
    warnings: tuple[str, ...]

    @property
    def layers(self) -> int:
        """Number of layers written."""
        return self.detail.layers

    @property
    def islands(self) -> dict[int, int]:
        """Regions starting in mid-air per layer index (SL1 output only, else empty)."""
        return self.detail.islands if isinstance(self.detail, Sl1Result) else {}


def default_extension(process: str) -> str:
    """The extension written when no output is named."""
    return next(iter(FORMATS[process]))


def output_format(process: str, out: Path, *, binary: bool, antialias: bool) -> str:
    """The format ``out``'s extension asks of ``process``; SlicingError if it has none."""
    ext = out.suffix.lower()
    formats = FORMATS[process]
    if ext not in formats:
        asked = "G-code" if ext in (".gcode", ".gco", ".g") else f"{ext or 'no extension'!s}"
        raise SlicingError(f"{out}: the profile is for {_WHAT[process]} printer, which "
                           f"cannot take {asked}; write one of "
                           f"{', '.join(formats)}")
    kind = formats[ext]
    if binary and kind != "cli":
        raise SlicingError("--binary applies to CLI (.cli) output only")
    if antialias and kind == "cli":
        raise SlicingError("--antialias applies to layer images (.zip, .sl1), not to .cli")
    return kind


def slice_raster(shape: Shape, profile: RasterProfile, out: Path, *, name: str = "model",
                 keep_position: bool = False, antialias: bool = False, binary: bool = False,
                 timestamp: dt.datetime | None = None,
                 progress: StageProgress | None = None,
                 workers: Workers = None) -> RasterResult:
    """Slice ``shape`` for ``profile`` into ``out`` (.cli, .zip or .sl1 as the process allows).

    ``timestamp`` dates CLI and SL1 files (default: now); bitmap stacks carry none.
    ``workers`` (an executor of :func:`slicer.parallel.open_executor`, or a number of
    local processes) make the layers; the bytes do not depend on them.
    """
    kind = output_format(profile.process, out, binary=binary, antialias=antialias)
    lay = profile.layers
    plan = plan_layers(shape, layer_height=lay.layer_height, pitch=lay.pixel_pitch,
                       build=profile.build_area, keep_position=keep_position)

    def stage(done: int, total: int) -> None:
        if progress is not None:
            progress("layers", done, total)

    meta = {"profile": profile.name, "process": profile.process, "model": name}
    warnings: list[str] = []
    detail: StackResult | CliResult | Sl1Result
    if kind == "stack":
        detail = r = write_png_stack(shape, plan, out, pitch=lay.pixel_pitch, antialias=antialias,
                            tile=lay.tile, max_px=profile.machine.max_image_px, meta=meta,
                            progress=stage, workers=workers)
        summary = (f"{out}: {r.layers} layers of {r.width} x {r.height} px at "
                   f"{lay.pixel_pitch:g} mm, solid {r.solid_mm3 / 1000:.2f} cm^3")
    elif kind == "cli":
        day = (timestamp or dt.datetime.now(dt.UTC)).date()
        detail = c = write_cli(shape, plan, out, scan=profile.scan, cli=profile.cli,
                      pitch=lay.pixel_pitch, binary=binary, date=day, progress=stage,
                      workers=workers)
        summary = (f"{out}: {c.layers} layers, {c.polylines} contours "
                   f"({c.contour_mm / 1000:.2f} m), {c.hatches} hatches "
                   f"({c.hatch_mm / 1000:.2f} m)")
    else:
        detail = s = write_sl1(shape, plan, out, profile, name=name, antialias=antialias,
                      timestamp=timestamp, progress=stage, workers=workers)
        hours, rest = divmod(round(s.print_time_s), 3600)
        summary = (f"{out}: {s.layers} layers, resin {s.used_ml:.2f} ml, estimated print "
                   f"time {hours}h{rest // 60:02d}m")
        if s.islands:
            warnings.append(f"{sum(s.islands.values())} islands start in mid-air and need "
                            f"supports (frepslice adds none): layers "
                            f"{format_ranges(sorted(s.islands))}")
    return RasterResult(detail, summary, tuple(warnings))
