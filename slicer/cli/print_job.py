"""Turn a model into a print job for the serial host (``frepslice print MODEL``)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from slicer.cli.models import explain, load_model
from slicer.cli.options import DEFAULT_PROFILE, echo_overrides
from slicer.errors import SlicingError

if TYPE_CHECKING:  # the host and the pipeline are imported when a job is opened
    from printers.host.job import PrintJob
    from slicer.pipeline import ProgramStream, StageProgress

__all__ = ["open_model"]


def open_model(spec: str, profile_name: str | None, sets: list[str], *,
               progress: StageProgress | None = None) -> PrintJob:
    """Load ``spec`` and its profile and place it on the bed now (so mistakes show
    before connecting); slice lazily.

    The job's lines are made as the host reads them (its producer thread reads a
    few hundred lines ahead): first the start G-code (homing, heating), then each
    layer as soon as it is sliced, so the printer starts on the first layer while
    the layers above are still being sampled. No G-code file is written.
    ``progress`` gets ``("sampling", done, total)`` as layers are sampled.
    """
    from printers.host.job import PrintJob
    from slicer.gcode import start_block
    from slicer.pipeline import stream_program
    from slicer.settings.fdm import apply_overrides, load_profile, override_lines

    profile = apply_overrides(load_profile(profile_name or DEFAULT_PROFILE), sets)
    echo_overrides(override_lines(profile, sets))
    shape, name = load_model(spec)

    # The z range, footprint and bed checks run now; the layers when read.
    try:
        blocks = stream_program(shape, profile, name=name, start_sent=True, progress=progress)
    except SlicingError as exc:
        raise explain(shape, exc) from None

    def lines() -> Iterator[str]:
        yield from start_block(profile).splitlines()
        for block in blocks:
            yield from block.splitlines()

    return PrintJob(lines=lines(), baud=profile.serial.baud, rx_buffer=profile.serial.rx_buffer,
                    estimated_time=None, name=name, notes=lambda: messages(blocks))


def messages(stream: ProgramStream) -> list[str]:
    """The stream's notes and warnings, as the command line prints them."""
    return ([f"note: {n}" for n in stream.notes()]
            + [f"warning: {w}" for w in stream.warnings()])
