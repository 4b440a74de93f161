"""A print job handed to the host: G-code lines produced lazily, and link parameters."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

__all__ = ["PrintJob"]


@dataclass(frozen=True)
class PrintJob:
    """G-code to print and what the printer profile says about the link.

    Attributes
    ----------
    lines : Iterable[str]
        G-code lines, produced lazily (layer by layer), so printing starts before slicing
        ends. Iterated once.
    baud : int | None
        Serial speed from the printer profile, if it has one.
    rx_buffer : int | None
        The firmware's receive buffer in bytes, if the profile knows it.
    estimated_time : float | None
        Seconds the print should take, for the ETA.
    name : str
        What to call the job in messages (usually the model file name).
    notes : callable, optional
        What making the lines found for the user (a model's narrow features,
        say), as lines to print after the job; complete once ``lines`` is
        exhausted.
    """

    lines: Iterable[str]
    baud: int | None = None
    rx_buffer: int | None = None
    estimated_time: float | None = None
    name: str = "job"
    notes: Callable[[], list[str]] | None = None
