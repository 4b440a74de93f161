"""The ``frepslice render`` subcommand: a shaded image of a model on the build plate."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from slicer.cli.models import ModelError, explain, hyperfun_options, load_model
from slicer.cli.options import (
    add_hyperfun_options,
    add_keep_position,
    add_profile_options,
    echo_overrides,
)
from slicer.cli.preview import save_png
from slicer.errors import SlicingError
from slicer.preview.views import VIEWS

__all__ = ["add_commands", "cmd_render"]


def cmd_render(args: argparse.Namespace) -> int:
    """Render a model to a PNG file."""
    from slicer.preview.render import parse_size, render_shape
    from slicer.settings.fdm import apply_overrides, load_profile, override_lines

    started = time.monotonic()
    out = Path(args.output)
    if out.suffix.lower() != ".png":
        raise ModelError(f"{out}: the output must be a .png file")
    if not out.resolve().parent.is_dir():
        raise ModelError(f"{out}: the output folder does not exist")
    try:
        width, height = parse_size(args.size)
    except ValueError as exc:
        raise ModelError(f"--size {args.size}: {exc}") from None
    if not 1 <= args.supersample <= 4:
        raise ModelError(f"--supersample: must be 1..4 (got {args.supersample})")
    profile = apply_overrides(load_profile(args.profile), args.set)
    echo_overrides(override_lines(profile, args.set))
    shape, name = load_model(args.model, hyperfun_options(args))
    bed = (profile.machine.bed_x, profile.machine.bed_y)
    try:
        result = render_shape(shape, width, height, args.view, bed=bed,
                              keep_position=args.keep_position, plate=not args.no_plate,
                              shadows=not args.no_shadows, supersample=args.supersample,
                              colour=not args.no_colour)
    except SlicingError as exc:  # empty, or clipped by its box: what slicing it says
        raise explain(shape, exc) from None
    except ValueError as exc:  # an empty or unbounded model
        raise ModelError(f"{name}: {exc}") from None
    save_png(result.image, out)
    painted = ", the model's colours" if result.coloured else ""
    print(f"wrote {out} ({width} x {height}, {args.view} view{painted}) in "
          f"{time.monotonic() - started:.1f} s")
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add ``render`` to the main parser."""
    p = sub.add_parser("render", help="render a model's surface to PNG",
                       description="Shade the model's surface, placed on the build plate as "
                                   "the slicer places it, with the plate's grid for scale.")
    p.add_argument("model", help="gallery:NAME, a Python model file or a HyperFun .hf file")
    p.add_argument("-o", "--output", required=True, help="the .png file to write")
    p.add_argument("--view", choices=sorted(VIEWS), default="iso", help="default iso")
    p.add_argument("--size", default="400", metavar="PX|WxH",
                   help="image size in pixels, e.g. 400 or 640x480 (default 400)")
    p.add_argument("--supersample", type=int, default=2,
                   help="rays per pixel side, 1..4 (default 2: smooth edges)")
    p.add_argument("--no-plate", action="store_true",
                   help="no build plate; transparent background")
    p.add_argument("--no-shadows", action="store_true", help="faster, flatter")
    p.add_argument("--no-colour", action="store_true",
                   help="ignore the model's own colours (HyperFun s[1..3]) and paint it orange")
    add_keep_position(p)
    add_profile_options(p, purpose="for the bed size")
    add_hyperfun_options(p)
    p.set_defaults(func=cmd_render)
