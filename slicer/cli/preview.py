"""The ``frepslice preview`` subcommand: layer images of a model or a G-code file."""

from __future__ import annotations

import argparse
import io
import json
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from slicer.cli.models import ModelError, load_model
from slicer.cli.options import add_profile_options, echo_overrides
from slicer.files import atomic_file

if TYPE_CHECKING:  # drawing and slicing are imported by the functions that do them
    from PIL import Image

    from slicer.gcode.read import Extrusions

__all__ = ["add_commands", "write_previews"]

GCODE_SUFFIXES = (".gcode", ".gco", ".g")


def _bounds(layers: list[Extrusions]) -> tuple[float, float, float, float]:
    x0 = min(float(min(l.segments[:, 0].min(), l.segments[:, 2].min())) for l in layers)
    y0 = min(float(min(l.segments[:, 1].min(), l.segments[:, 3].min())) for l in layers)
    x1 = max(float(max(l.segments[:, 0].max(), l.segments[:, 2].max())) for l in layers)
    y1 = max(float(max(l.segments[:, 1].max(), l.segments[:, 3].max())) for l in layers)
    return x0 - 1, y0 - 1, x1 + 1, y1 + 1


def save_png(img: Image.Image, path: Path) -> None:
    """Write ``img`` to ``path`` as PNG, whole or not at all."""
    with atomic_file(path) as f:
        img.save(f, format="PNG")


def write_previews(layers: list[Extrusions], out: Path, spec: str, size: int,
                   travel: bool) -> list[Path]:
    """Draw the layers chosen by ``spec`` to ``out`` (a PNG file, or a folder of PNGs)."""
    from slicer.preview.layers import draw_layer, parse_layer_spec

    if not layers:
        raise ModelError("no extrusions found to preview")
    try:
        chosen = parse_layer_spec(spec, len(layers))
    except ValueError as exc:
        raise ModelError(f"--layers {spec}: {exc}") from None
    bounds = _bounds(layers)
    sheet = out.suffix.lower() == ".png" and len(chosen) > 1
    # A contact sheet's legend covers every layer on it; a layer's own image lists its own.
    cats = sorted({c for i in chosen for c in layers[i].categories}) if sheet else None
    if sheet:
        size = _sheet_size(spec, len(chosen), size)

    def draw(i: int) -> Image.Image:
        return draw_layer(layers[i], bounds, size, travel, categories=cats)

    return _write_set(out, chosen, draw)


def write_bitmap_previews(stack: Path, out: Path, spec: str, size: int) -> list[Path]:
    """Draw layers of a bitmap stack (a .zip with ``manifest.json``) to ``out``."""
    from PIL import Image

    from slicer.preview.layers import draw_bitmap, parse_layer_spec, stack_layers

    try:
        with zipfile.ZipFile(stack) as zf:
            pitch, layers = stack_layers(json.loads(zf.read("manifest.json")))
            try:
                chosen = parse_layer_spec(spec, len(layers))
            except ValueError as exc:
                raise ModelError(f"--layers {spec}: {exc}") from None

            if out.suffix.lower() == ".png" and len(chosen) > 1:
                size = _sheet_size(spec, len(chosen), size, legend=False)

            def draw(i: int) -> Image.Image:
                name, index, z = layers[i]
                try:
                    with Image.open(io.BytesIO(zf.read(name))) as bmp:
                        return draw_bitmap(bmp, pitch, index, z, size)
                except (OSError, Image.DecompressionBombError):  # not an image, or a bomb
                    raise ValueError(f"{name[:60]}: not a readable image") from None

            return _write_set(out, chosen, draw)
    except (KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise ModelError(f"{stack}: not a readable bitmap stack ({exc})") from None


def _sheet_size(spec: str, count: int, size: int, legend: bool = True) -> int:
    """The cell height of a contact sheet of ``count`` layers, saying so when it is smaller
    than ``size`` to stay within the sheet's pixels."""
    from slicer.preview.layers import sheet_cell_size

    try:
        cell = sheet_cell_size(count, size, legend)
    except ValueError as exc:
        raise ModelError(f"--layers {spec}: {exc}") from None
    if cell < size:
        print(f"note: {count} layers drawn {cell} px high (not {size}) to keep the contact "
              "sheet within its size; a folder holds one full-size image per layer")
    return cell


def _write_set(out: Path, chosen: list[int], draw) -> list[Path]:  # type: ignore[no-untyped-def]
    from slicer.preview.layers import contact_sheet

    if out.suffix and out.suffix.lower() != ".png" and not out.is_dir():
        raise ModelError(f"{out}: previews are PNG images; name a .png file, or a folder "
                         "(without a suffix) for one image per layer")
    if out.suffix.lower() == ".png":
        if not out.parent.exists():
            raise ModelError(f"{out}: the output folder does not exist")
        img = draw(chosen[0]) if len(chosen) == 1 else contact_sheet([draw(i) for i in chosen])
        save_png(img, out)
        return [out]
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for i in chosen:
        path = out / f"layer_{i:04d}.png"
        save_png(draw(i), path)
        written.append(path)
    return written


def cmd_preview(args: argparse.Namespace) -> int:
    """Preview a model (sliced first), a G-code file or a bitmap stack."""
    from slicer.pipeline import slice_model
    from slicer.preview.layers import check_preview_size, extrusions_of
    from slicer.settings.fdm import apply_overrides, load_profile, override_lines

    src = Path(args.input)
    try:
        check_preview_size(args.size)
    except ValueError as exc:
        raise ModelError(f"--size {args.size}: {exc}") from None
    if src.suffix.lower() == ".zip":
        if not src.is_file():
            raise ModelError(f"{src}: no such bitmap stack")
        written = write_bitmap_previews(src, Path(args.output), args.layers, args.size)
        print(f"wrote {len(written)} image(s): {written[0]}"
              + (" ..." if len(written) > 1 else ""))
        return 0
    if src.suffix.lower() in GCODE_SUFFIXES:
        if not src.is_file():
            raise ModelError(f"{src}: no such G-code file")
        with src.open(encoding="utf-8", errors="replace") as handle:  # read line by line
            layers = _read_gcode(src, handle, 1.75)
    else:
        profile = apply_overrides(load_profile(args.profile), args.set)
        echo_overrides(override_lines(profile, args.set))
        shape, name = load_model(args.input)
        result = slice_model(shape, profile, name=name)
        if not args.travel:  # the toolpaths in hand; travel moves only the G-code has
            drawn = [e for e in map(extrusions_of, result.toolpaths.layers) if len(e.segments)]
            written = write_previews(drawn, Path(args.output), args.layers, args.size, False)
            print(f"wrote {len(written)} image(s): {written[0]}"
                  + (" ..." if len(written) > 1 else ""))
            return 0
        layers = _read_gcode(src, result.gcode.text(), profile.filament.diameter)
    written = write_previews(layers, Path(args.output), args.layers, args.size, args.travel)
    print(f"wrote {len(written)} image(s): {written[0]}" + (" ..." if len(written) > 1 else ""))
    return 0


def _read_gcode(src: Path, text: str | Iterable[str], diameter: float) -> list[Extrusions]:
    """The layers of G-code ``text`` (or its lines) from ``src``, up to the preview's cap."""
    from slicer.gcode.read import GcodeReadError, read_extrusions
    from slicer.preview.layers import max_preview_layers

    cap = max_preview_layers()
    try:
        return read_extrusions(text, diameter, max_layers=cap)
    except GcodeReadError as exc:
        raise ModelError(f"{src}:{exc.line}: {exc.reason}") from None
    except ValueError:
        raise ModelError(f"{src}: more than {cap} layers; a preview reads at most {cap} "
                         "(FREPSLICE_PREVIEW_LAYERS=N raises it)") from None


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add ``preview`` to the main parser."""
    p = sub.add_parser("preview", help="draw layers of a model or G-code file to PNG",
                       description="Draw toolpaths layer by layer, coloured by feature type.")
    p.add_argument("input", help="a .gcode file (any slicer's), a bitmap stack .zip, or a "
                                 "model (sliced first)")
    p.add_argument("-o", "--output", required=True,
                   help="a .png file (one layer or a contact sheet) or a folder")
    p.add_argument("--layers", default="every:10",
                   help="N, A,B,C, A-B, every:N or all (default every:10)")
    p.add_argument("--size", type=int, default=800, help="image height in pixels")
    p.add_argument("--travel", action="store_true", help="draw travel moves too")
    add_profile_options(p, purpose="for models")
    p.set_defaults(func=cmd_preview)
