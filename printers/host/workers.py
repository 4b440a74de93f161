"""Helper threads of the host: the serial reader and the job producer, feeding one queue."""

from __future__ import annotations

import enum
import logging
import queue
import threading
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from printers.gcode import SourceLine
from printers.host.transport import Transport

__all__ = ["Control", "Event", "JobChunk", "JobFailed", "LinkLost", "Producer", "Reader", "Received"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Received:
    """A line from the printer."""

    text: str


@dataclass(frozen=True)
class LinkLost:
    """Reading from the port failed."""

    error: Exception


@dataclass(frozen=True)
class JobChunk:
    """The next job lines; ``last`` marks the end of the job."""

    lines: tuple[SourceLine, ...]
    last: bool


@dataclass(frozen=True)
class JobFailed:
    """Producing the job raised (bad file, slicing error)."""

    error: Exception


class Control(enum.Enum):
    """Requests from other threads to the owner thread."""

    PAUSE = "pause"
    RESUME = "resume"
    CANCEL = "cancel"
    EMERGENCY_STOP = "emergency-stop"


Event = Received | LinkLost | JobChunk | JobFailed | Control


class Reader(threading.Thread):
    """Reads the port, splits lines, posts them to the owner's queue."""

    def __init__(self, transport: Transport, events: queue.Queue[Event]) -> None:
        super().__init__(name="printer-reader", daemon=True)
        self._transport = transport
        self._events = events
        self._halt = threading.Event()

    def run(self) -> None:
        buffer = b""
        while not self._halt.is_set():
            try:
                data = self._transport.read(0.5)
            except Exception as exc:  # noqa: BLE001 - any read failure means the link is gone
                if not self._halt.is_set():
                    self._events.put(LinkLost(exc))
                return
            if not data:
                continue
            buffer += data
            *lines, buffer = buffer.split(b"\n")
            for raw in lines:
                text = raw.decode("ascii", "replace").strip("\r\x00")
                if text.strip():
                    log.debug("<- %s", text)
                    self._events.put(Received(text))

    def stop(self) -> None:
        """Ask the thread to end (it notices within one read timeout)."""
        self._halt.set()


class Producer(threading.Thread):
    """Pulls job lines (possibly sliced on the fly) ahead of the owner, in bounded chunks."""

    def __init__(
        self, job: Iterable[SourceLine], events: queue.Queue[Event], chunk: int = 64, ahead: int = 8
    ) -> None:
        super().__init__(name="job-producer", daemon=True)
        self._job = job
        self._events = events
        self._chunk = chunk
        self._permits = threading.Semaphore(ahead)
        self._halt = threading.Event()

    def run(self) -> None:
        try:
            iterator: Iterator[SourceLine] = iter(self._job)
            while not self._halt.is_set():
                lines = []
                for source in iterator:
                    lines.append(source)
                    if len(lines) >= self._chunk:
                        break
                self._permits.acquire()
                if self._halt.is_set():
                    return
                last = len(lines) < self._chunk
                self._events.put(JobChunk(tuple(lines), last))
                if last:
                    return
        except Exception as exc:  # noqa: BLE001 - reported to the owner, which stops safely
            self._events.put(JobFailed(exc))

    def consumed(self) -> None:
        """The owner has used up one chunk; allow one more."""
        self._permits.release()

    def stop(self) -> None:
        """Stop producing."""
        self._halt.set()
        self._permits.release()
