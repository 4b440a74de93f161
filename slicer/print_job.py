"""Turn a model into a print job for the serial host (``frepslice print MODEL``)."""

from __future__ import annotations

from collections.abc import Iterator

from printers.job import PrintJob
from slicer.models import load_model
from slicer.pipeline import slice_model
from slicer.settings import apply_overrides, load_profile

__all__ = ["open_model"]


def open_model(spec: str, profile_name: str | None, sets: list[str]) -> PrintJob:
    """Load ``spec`` and its profile now (so mistakes show before connecting), slice lazily.

    The G-code is produced when the host starts pulling lines, after it has connected.
    """
    profile = apply_overrides(load_profile(profile_name or "prusa-mk3s"), sets)
    shape, name = load_model(spec)

    def lines() -> Iterator[str]:
        yield from slice_model(shape, profile, name=name).gcode.lines()

    return PrintJob(lines=lines(), baud=profile.serial.baud, rx_buffer=profile.serial.rx_buffer,
                    estimated_time=None, name=name)
