"""Follow a job on the server until it completes, fails or is cancelled."""

from __future__ import annotations

import bisect
import enum
import itertools
import re
import time
from collections.abc import Callable
from dataclasses import dataclass

from printers.octoprint.api import JobState, OctoPrint, PrinterState

__all__ = ["JobEnd", "Outcome", "Status", "follow", "layer_index"]

#: Polls a just-started job may take to show as running before it counts as over.
START_POLLS = 20
#: The layer comments of slicers: ``;LAYER:3`` (frepslice, Cura), ``;LAYER_CHANGE`` alone
#: does not number layers.
_LAYER = re.compile(rb"^;LAYER:(-?\d+)", re.M)


class Outcome(enum.Enum):
    """How a followed job ended."""

    COMPLETED = "completed"
    CANCELLED = "cancelled"
    FAILED = "failed"


@dataclass(frozen=True)
class Status:
    """One poll: the job, the printer, and the layer the job is in (from the file)."""

    job: JobState
    printer: PrinterState
    layer: int | None
    layers: int | None


@dataclass(frozen=True)
class JobEnd:
    """The end of a followed job: how, the server's last state text, seconds printed."""

    outcome: Outcome
    state: str
    print_time: float | None


def layer_index(data: bytes) -> tuple[list[int], list[int]]:
    """Byte offsets of the ``;LAYER:n`` lines of ``data`` and their layer numbers, for
    finding the layer at the server's file position with :func:`bisect.bisect_right`."""
    offsets, layers = [], []
    for match in _LAYER.finditer(data):
        offsets.append(match.start())
        layers.append(int(match.group(1)))
    return offsets, layers


def follow(client: OctoPrint, path: str, *, data: bytes | None = None,
           interval: float = 1.0, on_status: Callable[[Status], None] = lambda s: None,
           sleep: Callable[[float], None] = time.sleep) -> JobEnd:
    """Poll ``/api/job`` and ``/api/printer`` every ``interval`` seconds while the job
    ``path`` runs; return how it ended.

    Parameters
    ----------
    data : bytes | None
        The job's G-code, to tell the layer from the file position.
    on_status : Callable[[Status], None]
        Called after each poll (the command line draws its progress line).
    """
    offsets, layers = layer_index(data) if data else ([], [])
    total = max(layers) + 1 if layers else None
    seen_active = cancelling = False
    job = None
    for polls in itertools.count():
        job = client.job()
        printer = client.printer()
        at = bisect.bisect_right(offsets, job.filepos) - 1 if job.filepos is not None else -1
        on_status(Status(job, printer, layers[at] if at >= 0 else None, total))
        ours = job.path == path
        cancelling |= job.state.lower().startswith("cancel")
        if job.active and ours:
            seen_active = True
        elif job.failed:
            return JobEnd(Outcome.FAILED, _failure(job, printer), job.print_time)
        elif seen_active or (ours and (job.completion or 0) >= 100) or polls >= START_POLLS:
            break  # over, done before the first poll, or never started
        sleep(interval)
    assert job is not None
    done = (job.completion or 0.0) >= 99.95 and not cancelling and job.path == path
    if not seen_active and not done:
        return JobEnd(Outcome.FAILED, f"the job did not start ({job.state})", job.print_time)
    return JobEnd(Outcome.COMPLETED if done else Outcome.CANCELLED, job.state, job.print_time)


def _failure(job: JobState, printer: PrinterState) -> str:
    return printer.error or job.state
