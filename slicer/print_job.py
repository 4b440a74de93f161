"""Turn a model into a print job for the serial host (``frepslice print MODEL``)."""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

from printers.job import PrintJob
from slicer.gcode import start_block
from slicer.models import load_model
from slicer.pipeline import slice_model
from slicer.settings import apply_overrides, load_profile

__all__ = ["open_model"]


def open_model(spec: str, profile_name: str | None, sets: list[str]) -> PrintJob:
    """Load ``spec`` and its profile now (so mistakes show before connecting), slice lazily.

    Slicing starts when the host starts pulling lines, after it has connected, and
    runs in the background while the start G-code (homing, heating: minutes on a
    real machine) is sent; the layers follow once they are sliced.
    """
    profile = apply_overrides(load_profile(profile_name or "prusa-mk3s"), sets)
    shape, name = load_model(spec)

    def lines() -> Iterator[str]:
        early = start_block(profile)
        with ThreadPoolExecutor(max_workers=1) as pool:
            sliced = pool.submit(slice_model, shape, profile, name=name)
            yield from early.splitlines()
            program = sliced.result().gcode
        # The full start block may add what needed the slice (Klipper's layer count).
        rest = program.start[len(early):] if program.start.startswith(early) else ""
        for block in (rest, *program.layers, program.end):
            yield from block.splitlines()

    return PrintJob(lines=lines(), baud=profile.serial.baud, rx_buffer=profile.serial.rx_buffer,
                    estimated_time=None, name=name)
