"""An FDM slice as ``slice`` and ``send`` make it: overrides, the model, workers, notes."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from slicer.cli.options import echo_overrides

if TYPE_CHECKING:  # the modeller and the pipeline are imported when a command runs
    from frep.shape import Shape
    from slicer.cli.models import HyperFunOptions
    from slicer.pipeline import SliceResult
    from slicer.settings.fdm import Profile

__all__ = ["load_fdm", "print_notes", "run_fdm"]


def load_fdm(args: argparse.Namespace, spec: str, data: dict, source: str,
             ) -> tuple[Profile, Shape, str, HyperFunOptions]:
    """The profile with ``--set`` applied (and echoed), then the model ``spec``.

    Bad ``--jobs`` or ``--cluster`` values fail before the model loads.
    Returns the profile, the shape, its display name and the HyperFun options.
    """
    from slicer.cli.models import hyperfun_options, load_model
    from slicer.cli.workers import worker_settings
    from slicer.settings.fdm import apply_overrides, override_lines, profile_from_dict

    profile = apply_overrides(profile_from_dict(data, source), args.set)
    echo_overrides(override_lines(profile, args.set))
    worker_settings(args)
    hf = hyperfun_options(args)
    shape, name = load_model(spec, hf)
    return profile, shape, name, hf


def run_fdm(args: argparse.Namespace, spec: str, profile: Profile, shape: Shape, name: str,
            hf: HyperFunOptions) -> SliceResult:
    """Slice on the workers the options ask for, with the progress bar; a slicing error
    comes back explained for this model."""
    from slicer.cli.models import explain
    from slicer.cli.terminal import ProgressBar, compile_notice
    from slicer.cli.workers import open_workers
    from slicer.errors import SlicingError
    from slicer.pipeline import slice_model

    compile_notice(shape.tape)
    try:
        with open_workers(args, spec, shape, hf) as workers:
            return slice_model(shape, profile, keep_position=args.keep_position, name=name,
                               progress=ProgressBar().stage, workers=workers)
    except SlicingError as exc:
        raise explain(shape, exc) from None


def print_notes(result: SliceResult) -> None:
    """The slice's notes and warnings, one a line on stderr."""
    for line in result.notes:
        print(f"note: {line}", file=sys.stderr)
    for line in result.warnings:
        print(f"warning: {line}", file=sys.stderr)
