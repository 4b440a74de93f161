"""The host's high-level entry point: stream G-code lines to a port."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable

from printers.gcode import SourceLine, source_lines
from printers.host.scripts import resume_job
from printers.host.sender import Sender
from printers.host.settings import Progress, StreamResult, StreamSettings
from printers.host.transport import Transport, open_serial

__all__ = ["stream"]

log = logging.getLogger(__name__)


def stream(
    lines: Iterable[str],
    port: str | Transport,
    *,
    baud: int = 115200,
    settings: StreamSettings | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    resume_from: int | None = None,
    total_lines: int | None = None,
    estimated_time: float | None = None,
    on_sender: Callable[[Sender], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> StreamResult:
    """Print G-code on a Marlin-style printer and return when it has all been acknowledged.

    Parameters
    ----------
    lines : Iterable[str]
        G-code text lines (comments allowed), read lazily.
    port : str | Transport
        Serial device path (opened exclusively at ``baud``), or an open transport.
    baud : int
        Serial speed when ``port`` is a path.
    settings : StreamSettings | None
        Flow control and timeouts; defaults suit Marlin on an AVR board.
    on_progress : Callable[[Progress], None] | None
        Progress callback, called from the streaming thread.
    resume_from : int | None
        1-based input line to resume at, on a freshly booted printer: the lines before it
        are read for temperatures, modes, position and E, which are restored first.
    total_lines : int | None
        Number of input lines with a command, for the percentage.
    estimated_time : float | None
        Seconds the print should take, for the ETA.
    on_sender : Callable[[Sender], None] | None
        Receives the :class:`Sender` before streaming starts, so another thread can call
        its ``pause``/``resume``/``cancel``.

    Returns
    -------
    StreamResult

    Raises
    ------
    PortError
        The port could not be opened.
    ConnectionFailed
        No Marlin-style firmware answered.
    JobAborted
        The job stopped early (disconnect, reset, firmware error, ...); the exception
        names the last acknowledged line and the line to resume from.
    """
    transport = open_serial(port, baud) if isinstance(port, str) else port
    try:
        job: Iterable[SourceLine]
        job = resume_job(lines, resume_from) if resume_from else source_lines(lines)
        sender = Sender(transport, settings, on_progress=on_progress, clock=clock)
        if on_sender is not None:
            on_sender(sender)
        return sender.run(job, total_lines=total_lines, estimated_time=estimated_time)
    finally:
        if isinstance(port, str):
            transport.close()
