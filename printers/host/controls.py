"""Pause, park, resume, cancel and emergency stop, as run by the sender's owner thread."""

from __future__ import annotations

import logging
from collections import deque

from printers.gcode import MachineState, SourceLine
from printers.host.errors import JobAborted, PrinterDisconnected
from printers.host.flow import Sent, Tag
from printers.host.recovery import Recovery
from printers.host.scripts import cancel_script, park_script, unpark_script
from printers.host.settings import JobStatus, SenderState, StreamSettings
from printers.host.transport import Transport
from printers.host.workers import Control, Producer
from printers.protocol import Position, format_line

__all__ = ["Controls"]

log = logging.getLogger(__name__)


class Controls:
    """The part of :class:`~printers.host.sender.Sender` that answers user requests.

    Pausing is not just holding the stream: the firmware still has planned moves, so the
    pause sends M400 then M114, records the firmware's position, and parks the head;
    resume undoes the park and restores modes, F and E. Every method runs on the owner
    thread; the attributes below belong to the sender.
    """

    settings: StreamSettings
    state: SenderState
    _transport: Transport
    _script: deque[tuple[str, Tag]]
    _job: deque[SourceLine]
    _producer: Producer | None
    _staged: Sent | None
    _cursor: int | None
    _recovery: Recovery
    _next_n: int
    _machine: MachineState
    _position: Position | None
    _paused_at: tuple[Position, MachineState] | None
    _resume_requested: bool
    _status: JobStatus

    def _report(self, *, force: bool = False, message: str | None = None) -> None:
        raise NotImplementedError

    def _write(self, data: bytes) -> None:
        raise NotImplementedError

    def _on_control(self, control: Control) -> None:
        match control:
            case Control.PAUSE if self.state is SenderState.PRINTING:
                self.state = SenderState.PAUSING
                self._script.extend([("M400", Tag.PAUSE_SYNC), ("M114", Tag.PAUSE_POSITION)])
                self._report(force=True, message="pausing: finishing planned moves")
            case Control.RESUME if self.state is SenderState.PAUSED:
                self._unpark()
            case Control.RESUME if self.state is SenderState.PAUSING:
                self._resume_requested = True
            case Control.CANCEL if self.state not in (SenderState.CANCELLING, SenderState.DONE):
                self._cancel()
            case Control.EMERGENCY_STOP:
                self._emergency_stop()
            case _:
                log.debug("ignored %s while %s", control, self.state)

    def _park(self) -> None:
        m = self._machine
        self._paused_at = (self._position or Position(m.x, m.y, m.z, m.e), m)
        self._script.extend((c, Tag.PARK) for c in park_script(self.settings))

    def _paused(self) -> None:
        self.state = SenderState.PAUSED
        where = self._paused_at[0] if self._paused_at else None
        self._report(force=True, message=f"paused at {where}")
        if self._resume_requested:
            self._resume_requested = False
            self._unpark()

    def _unpark(self) -> None:
        assert self._paused_at is not None
        position, machine = self._paused_at
        unpark = unpark_script(self.settings, position, machine)
        self._script.extend((c, Tag.UNPARK) for c in unpark)
        self.state = SenderState.PRINTING
        self._report(force=True, message="resuming")

    def _cancel(self) -> None:
        self.state = SenderState.CANCELLING
        self._status = JobStatus.CANCELLED
        self._job.clear()
        if self._producer is not None:
            self._producer.stop()
        if self._staged is not None and self._staged.tag is Tag.JOB:
            self._staged = None
        self._script = deque((c, s) for c, s in self._script if s is not Tag.JOB)
        if self._cursor is not None or self._recovery.target is not None:
            # Lines the firmware still wants are dropped: renumber so it accepts what follows.
            self._cursor = None
            self._recovery.renumber(self._next_n)
            self._script.appendleft((f"M110 N{self._next_n}", Tag.CANCEL))
        self._script.extend((c, Tag.CANCEL) for c in cancel_script())
        self._report(force=True, message="cancelling: heaters and motors off")

    def _emergency_stop(self) -> None:
        self._write(b"M112\n" + format_line(self._next_n, "M112").encode() + b"\n")
        self._write(b"M104 S0\nM140 S0\n")
        self._status = JobStatus.EMERGENCY_STOPPED
        self.state = SenderState.DONE

    def _make_safe(self, exc: JobAborted) -> None:
        if isinstance(exc, PrinterDisconnected):
            return
        try:
            self._transport.write(b"M104 S0\nM140 S0\nM107\nM84\n")
        except Exception as error:  # noqa: BLE001 - best effort on a failing link
            log.debug("could not send the safe-state commands: %s", error)
