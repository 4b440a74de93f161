"""The ``frepslice`` command line: a thin layer over the pipeline."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from datetime import UTC, datetime
from pathlib import Path

from slicer import __version__
from slicer.cli.options import (
    add_hyperfun_options,
    add_keep_position,
    add_profile_options,
    echo_overrides,
)
from slicer.cli.workers import add_worker_options

# The modeller, the pipeline and the printer host are imported by the commands that use
# them, so that ``frepslice --help`` and the listing commands start at once.

__all__ = ["main"]

def user_errors() -> tuple[type[Exception], ...]:
    """Errors caused by the user's input: shown in one line, exit status 1."""
    from frep.errors import FrepError
    from slicer.cli.models import ModelError
    from slicer.errors import SlicingError
    from slicer.parallel import ParallelError
    from slicer.settings.base import ProfileError

    return (ProfileError, SlicingError, ModelError, FrepError, OSError, ParallelError)


def cmd_slice(args: argparse.Namespace) -> int:
    """Slice a model for the profile's process: G-code (fdm), CLI, bitmaps or SL1 (sls, msla)."""
    from slicer.cli.fdm import load_fdm, print_notes, run_fdm
    from slicer.cli.models import ModelError
    from slicer.errors import SlicingError
    from slicer.files import write_atomic
    from slicer.gcode import format_duration
    from slicer.settings.base import ProfileError, profile_process, read_profile_data

    data, source = read_profile_data(args.profile)
    process = profile_process(data, source)
    if process != "fdm":
        return _slice_raster(args, data, source)
    for flag in ("antialias", "binary"):
        if getattr(args, flag):
            raise ProfileError(f"--{flag}: {source} is an FDM profile, which writes G-code")
    started = time.monotonic()
    out = Path(args.output) if args.output else Path(_default_output(args.model))
    if out.suffix.lower() in _LAYER_FORMATS:
        raise SlicingError(f"{out}: {source} is an FDM profile, which writes G-code; "
                           f"{out.suffix} files need a powder-bed or resin profile")
    profile, shape, name, hf = load_fdm(args, args.model, data, source)
    if out.parent and not out.parent.exists():
        raise ModelError(f"{out}: the output folder does not exist")
    preview = Path(args.preview) if args.preview else None
    if preview is not None:
        _check_preview(preview, args.preview_layers, args.preview_size)
    result = run_fdm(args, args.model, profile, shape, name, hf)
    if preview is not None:  # the layers asked for exist, before anything is written
        from slicer.cli.preview import write_previews
        from slicer.preview.layers import extrusions_of, parse_layer_spec

        drawn = [e for e in map(extrusions_of, result.toolpaths.layers) if len(e.segments)]
        try:
            parse_layer_spec(args.preview_layers, len(drawn))
        except ValueError as exc:
            raise ModelError(f"--preview-layers {args.preview_layers}: {exc}") from None
    text = result.gcode.text()
    write_atomic(out, text)
    if preview is not None:
        written = write_previews(drawn, preview, args.preview_layers, args.preview_size,
                                 travel=False)
        print(f"{preview}: {len(written)} layer preview(s)")
    print_notes(result)
    st = result.gcode.stats
    uniform = result.layers.uniform_count
    counted = f"{st.layers} layers" + (f" (adaptive; {uniform} at a uniform "
                                       f"{profile.print.layer_height:g} mm)"
                                       if uniform is not None else "")
    print(f"{out}: {counted}, filament {st.filament_mm / 1000:.2f} m "
          f"({st.filament_g:.1f} g), estimated print time {format_duration(st.time_s)}, "
          f"sliced in {time.monotonic() - started:.1f} s")
    return 0


#: Extensions of the layer formats that only powder-bed and resin profiles write.
_LAYER_FORMATS = (".cli", ".zip", ".sl1", ".sl1s")


def _check_preview(folder: Path, spec: str, size: int) -> None:
    """Refuse a bad --preview folder, layer spec or size before any slicing is done."""
    from slicer.cli.models import ModelError
    from slicer.preview.layers import check_layer_spec, check_preview_size

    if folder.exists() and not folder.is_dir():
        raise ModelError(f"--preview {folder}: exists and is not a folder")
    try:
        check_layer_spec(spec)  # the syntax now; the range once layers are known
    except ValueError as exc:
        raise ModelError(f"--preview-layers {spec}: {exc}") from None
    try:
        check_preview_size(size)
    except ValueError as exc:
        raise ModelError(f"--preview-size {size}: {exc}") from None


def _slice_raster(args: argparse.Namespace, data: dict, source: str) -> int:
    """Slice for a powder-bed (sls) or resin (msla) profile; the extension picks the format."""
    from slicer.cli.models import ModelError, explain, hyperfun_options, load_model
    from slicer.cli.terminal import ProgressBar, compile_notice
    from slicer.cli.workers import open_workers, worker_settings
    from slicer.errors import SlicingError
    from slicer.raster.run import default_extension, output_format, slice_raster
    from slicer.settings.raster import (
        apply_raster_overrides,
        profile_from_data,
        raster_override_lines,
    )

    started = time.monotonic()
    if args.preview:
        raise SlicingError("--preview draws FDM toolpaths; for layer images use "
                           "'frepslice preview OUT.zip -o sheet.png'")
    profile = apply_raster_overrides(profile_from_data(data, source), args.set)
    echo_overrides(raster_override_lines(profile, args.set))
    worker_settings(args)  # bad --jobs or --cluster values fail before the model loads
    hf = hyperfun_options(args)
    shape, name = load_model(args.model, hf)
    out = Path(args.output) if args.output else \
        Path(_default_output(args.model)).with_suffix(default_extension(profile.process))
    output_format(profile.process, out, binary=args.binary, antialias=args.antialias)
    if out.parent and not out.parent.exists():
        raise ModelError(f"{out}: the output folder does not exist")
    compile_notice(shape.tape)
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    stamp = datetime.fromtimestamp(int(epoch), UTC) if epoch.isdigit() else None
    try:
        with open_workers(args, args.model, shape, hf) as workers:
            result = slice_raster(shape, profile, out, name=name,
                                  keep_position=args.keep_position, antialias=args.antialias,
                                  binary=args.binary, timestamp=stamp,
                                  progress=ProgressBar().stage, workers=workers)
    except SlicingError as exc:
        raise explain(shape, exc) from None
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"{result.summary}, sliced in {time.monotonic() - started:.1f} s")
    return 0


def _default_output(model: str) -> str:
    stem = model.split(":", 1)[1] if model.startswith("gallery:") else Path(model).stem
    return f"{stem}.gcode"


def cmd_profiles(args: argparse.Namespace) -> int:
    """List the built-in profiles."""
    from slicer.settings.base import builtin_profiles

    for name, machine in builtin_profiles().items():
        print(f"{name:16} {machine}")
    return 0


def cmd_gallery(args: argparse.Namespace) -> int:
    """List the built-in models."""
    from frep import gallery

    for name in gallery.names():
        print(f"gallery:{name:22} {gallery.get(name).description}")
    return 0


def _add_slice(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("slice", help="slice a model to G-code or layer files",
                       description="Slice MODEL (gallery:NAME, a .py file defining 'model', "
                                   "a HyperFun .hf file or a mesh) for a printer profile. FDM "
                                   "profiles write G-code; powder-bed (sls) profiles .cli "
                                   "or .zip (PNG stack); resin (msla) profiles .sl1 or .zip.")
    p.add_argument("model", help="gallery:NAME, model.py, model.hf or a mesh "
                                 "(.stl, .obj, .ply, .off, .3mf)")
    add_profile_options(p)
    p.add_argument("-o", "--output", help="output file (default: MODEL.gcode, MODEL.cli for "
                                          "sls, MODEL.sl1 for msla profiles)")
    add_keep_position(p)
    p.add_argument("--preview", metavar="DIR",
                   help="also draw layer previews (one PNG per layer) into DIR")
    p.add_argument("--preview-layers", default="all", metavar="SPEC",
                   help="layers to preview: N, A,B,C, A-B, every:N or all (default all)")
    p.add_argument("--preview-size", type=int, default=600, metavar="PX",
                   help="preview image height in pixels (default 600)")
    p.add_argument("--antialias", action="store_true",
                   help="layer images (.zip, .sl1): 8-bit grey edges from each pixel's "
                        "coverage instead of 1-bit pixels")
    p.add_argument("--binary", action="store_true",
                   help="CLI output (.cli): binary geometry instead of ASCII")
    add_hyperfun_options(p)
    add_worker_options(p)
    p.set_defaults(func=cmd_slice)


def build_parser(extra: Sequence[Callable[[argparse._SubParsersAction], None]] = ()
                 ) -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="frepslice", description="Slice solids defined by functions, straight to printers.")
    parser.add_argument("--version", action="version", version=f"frepslice {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_slice(sub)
    sub.add_parser("profiles", help="list the built-in printer profiles").set_defaults(
        func=cmd_profiles)
    sub.add_parser("gallery", help="list the built-in models").set_defaults(func=cmd_gallery)
    for add in extra:
        add(sub)
    return parser


def _extra_commands() -> list[Callable[[argparse._SubParsersAction], None]]:
    from slicer.cli import commands

    return commands.registered()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser(_extra_commands())
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except Exception as exc:
        if not isinstance(exc, user_errors()):  # imported only now: the modeller is heavy
            raise
        print(f"frepslice: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("frepslice: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
