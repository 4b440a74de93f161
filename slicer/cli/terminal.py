"""The one-line progress display of every command: slicing stages and the print's state."""

from __future__ import annotations

import shutil
import sys
import time
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:  # only a print's progress is drawn from the host's type
    from frep.tape import Tape
    from printers.host.settings import Progress

__all__ = ["ProgressBar", "clock", "compile_notice", "render"]


def compile_notice(tape: Tape) -> None:
    """Say on stderr when evaluating ``tape`` will first compile the kernels (once per
    machine and version: they are then cached)."""
    from frep import jit

    if jit.needs_compiling(tape):
        print("frepslice: compiling the evaluator once for this machine (about 30 s; later "
              "runs load it)", file=sys.stderr, flush=True)


def clock(seconds: float | None) -> str:
    """Return ``h:mm:ss`` (or ``--:--`` when unknown), the compact form for a running job.

    Durations in G-code and in summaries use :func:`slicer.gcode.format_duration`.

    Examples
    --------
    >>> clock(3723.4)
    '1:02:03'
    """
    if seconds is None:
        return "--:--"
    whole = int(round(seconds))
    return f"{whole // 3600}:{whole % 3600 // 60:02d}:{whole % 60:02d}"


def render(progress: Progress, width: int = 100) -> str:
    """Return the progress line, at most ``width`` characters."""
    percent = progress.percent
    bar_width = 20
    filled = int(bar_width * (percent or 0.0) / 100.0)
    bar = "#" * filled + "." * (bar_width - filled)
    lines = f"{progress.lines_done}" + (f"/{progress.total_lines}" if progress.total_lines else "")
    parts = [
        f"[{bar}] {percent:5.1f}%" if percent is not None else f"[{bar}]",
        f"lines {lines}",
        f"layer {progress.layer}" if progress.layer is not None else "",
        f"{clock(progress.elapsed)} ETA {clock(progress.eta)}",
        " ".join(
            f"{t.sensor}:{t.current:.0f}/{t.target:.0f}" if t.target is not None
            else f"{t.sensor}:{t.current:.0f}"
            for t in progress.temperatures
        ),  # fmt: skip
        f"resends {progress.resends}" if progress.resends else "",
        progress.state.value if progress.state.value != "printing" else "",
    ]
    return "  ".join(p for p in parts if p)[:width]


class ProgressBar:
    """One progress line redrawn on a terminal stream; silent when the stream is not one.

    Call it with a print's :class:`~printers.host.settings.Progress`, or use
    :meth:`stage` as the slicer's ``progress(stage, done, total)`` callback.
    """

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream or sys.stderr
        self.enabled = self._stream.isatty()
        self._drawn = False
        self._last = 0.0

    def __call__(self, progress: Progress) -> None:
        """Redraw with ``progress``; messages go on a line of their own."""
        if not self.enabled:
            return
        width = shutil.get_terminal_size((100, 20)).columns - 1
        if progress.message:
            self._stream.write("\r\x1b[K" + progress.message + "\n")
        self._stream.write("\r\x1b[K" + render(progress, width))
        self._stream.flush()
        self._drawn = True

    def stage(self, stage: str, done: int, total: int) -> None:
        """Redraw a slicing stage's bar, at most 20 times a second; a finished stage ends
        its line."""
        if not self.enabled:
            return
        now = time.monotonic()
        if done < total and now - self._last < 0.05:
            return
        self._last = now
        width = 30
        filled = int(width * done / max(total, 1))
        self._stream.write(f"\r{stage:>10} [{'#' * filled}{'.' * (width - filled)}] "
                           f"{done}/{total}")
        if done >= total:
            self._stream.write("\n")
        self._stream.flush()

    def close(self) -> None:
        """End the progress line."""
        if self._drawn:
            self._stream.write("\n")
            self._stream.flush()
