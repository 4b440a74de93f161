"""The streaming state machine: one owner thread sends numbered lines and handles replies."""

from __future__ import annotations

import dataclasses
import logging
import queue
import time
from collections import deque
from collections.abc import Callable, Iterable

from printers.gcode import MachineState, SourceLine
from printers.host.controls import Controls
from printers.host.deadlines import MoveModel, Timers
from printers.host.errors import (
    AckedLine,
    FirmwareError,
    JobAborted,
    PrinterDisconnected,
    PrinterReset,
)
from printers.host.flow import History, Sent, Tag, Window
from printers.host.handshake import FirmwareDescription, handshake
from printers.host.recovery import Recovery
from printers.host.settings import (
    FlowMode,
    JobStatus,
    Progress,
    SenderState,
    StreamResult,
    StreamSettings,
)  # fmt: skip
from printers.host.tracking import ProgressTracker
from printers.host.transport import Transport
from printers.host.watchdog import Watchdog
from printers.host.workers import (
    Control,
    Event,
    JobChunk,
    JobFailed,
    LinkLost,
    Producer,
    Reader,
    Received,
)
from printers.protocol import (
    Busy,
    Error,
    ErrorKind,
    Ok,
    Position,
    Resend,
    Start,
    TemperatureReport,
    format_line,
    parse_reply,
)  # fmt: skip

__all__ = ["Sender"]

log = logging.getLogger(__name__)


class Sender(Controls, Watchdog):
    """Streams G-code to one printer over a :class:`~printers.host.transport.Transport`.

    :meth:`run` is the owner thread: it alone writes to the port and changes state. Other
    threads call :meth:`pause`, :meth:`resume`, :meth:`cancel` and :meth:`emergency_stop`,
    which only post a message to the owner's queue.

    A lost ``ok`` leaves a line counted as in flight that the firmware has run. With
    ADVANCED_OK the next ``ok N<n>`` retires every line up to n; otherwise a silence
    longer than the host's own estimate of the planned moves (plus ``ok_probe``) sends
    one M105, whose ``ok T:..`` retires every line before it.

    Parameters
    ----------
    transport : Transport
        An open port.
    settings : StreamSettings
        Flow control, timeouts, pause parking.
    on_progress : Callable[[Progress], None] | None
        Called from the owner thread, at most every ``settings.progress_interval`` s and on
        every state change; keep it quick.
    clock : Callable[[], float]
        Monotonic seconds.
    """

    def __init__(
        self,
        transport: Transport,
        settings: StreamSettings | None = None,
        *,
        on_progress: Callable[[Progress], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.settings = settings or StreamSettings()
        self._transport = transport
        self._on_progress = on_progress
        self._clock = clock
        self._events: queue.Queue[Event] = queue.Queue()
        self.state = SenderState.CONNECTING
        self.firmware = FirmwareDescription("", {})
        self._history = History(self.settings.history)
        self._window = Window()
        self._script: deque[tuple[str, Tag]] = deque()
        self._job: deque[SourceLine] = deque()
        self._chunks: deque[int] = deque()
        self._job_ended = False
        self._staged: Sent | None = None
        self._next_n = 0
        self._cursor: int | None = None  # next line to re-send
        self._recovery = Recovery(self.settings.max_resends)
        self._swallow_ok = False
        self._machine = MachineState()
        self._position: Position | None = None
        self._paused_at: tuple[Position, MachineState] | None = None
        self._resume_requested = False
        self._status = JobStatus.COMPLETED
        self._last_acked: Sent | None = None
        self._bytes = self._timeouts = self._strikes = self._probes = self._recovered = 0
        self._tracker = ProgressTracker(None, None)
        self._timers = Timers(self.settings, on_progress is not None)
        self._model = MoveModel(self.settings.ok_timeout)
        self._next_report = 0.0
        self._producer: Producer | None = None

    # -- other threads -----------------------------------------------------------------
    def pause(self) -> None:
        """Ask for a pause: finish planned moves, record the position, park the head."""
        self._events.put(Control.PAUSE)

    def resume(self) -> None:
        """Ask to resume after :meth:`pause`."""
        self._events.put(Control.RESUME)

    def cancel(self) -> None:
        """Ask to end the job safely: heaters, fan and motors off."""
        self._events.put(Control.CANCEL)

    def emergency_stop(self) -> None:
        """Send M112 ahead of everything, heaters off, and stop at once."""
        self._events.put(Control.EMERGENCY_STOP)

    # -- owner thread ------------------------------------------------------------------
    def run(
        self,
        job: Iterable[SourceLine],
        *,
        total_lines: int | None = None,
        estimated_time: float | None = None,
    ) -> StreamResult:
        """Connect, stream ``job`` and wait until the printer has acknowledged all of it.

        Raises
        ------
        ConnectionFailed
            The handshake failed.
        JobAborted
            The job stopped early; the exception names the last acknowledged line and the
            line to resume from.
        """
        self._tracker = ProgressTracker(total_lines, estimated_time)
        reader = Reader(self._transport, self._events)
        reader.start()
        try:
            self.firmware = handshake(
                self._events, self._write, self.settings, self._transport.name, self._clock
            )
            self._producer = Producer(job, self._events)
            self._producer.start()
            self._setup()
            self._loop()
        except JobAborted as exc:
            self.state = SenderState.FAILED
            exc.last_acked = self._acked_line()
            exc.resume_line = self._tracker.resume_line
            exc.args = (f"{exc.args[0]}; {exc.describe_last_acked()}",)
            self._make_safe(exc)
            raise
        finally:
            reader.stop()
            if self._producer is not None:
                self._producer.stop()
        now = self._clock()
        self._report(force=True)
        return StreamResult(self._status, self._tracker.lines_done, self._bytes, self._recovery.honoured,
                            self._timeouts, now - self._tracker.started, self.firmware.name,
                            self._probes, self._recovered)  # fmt: skip

    def _setup(self) -> None:
        now = self._clock()
        self._tracker.started = self._next_report = now
        self._timers.start(now)
        self.state = SenderState.PRINTING
        self._script.append(("M110 N0", Tag.HELLO))
        if self.firmware.has("AUTOREPORT_TEMP"):
            self._script.append((f"M155 S{self.settings.temp_interval:g}", Tag.SETUP))

    def _loop(self) -> None:
        while True:
            self._fill()
            if self._finished():
                self.state = SenderState.DONE
                return
            deadline = self._timers.deadline(self._window, self._polling())
            timeout = max(deadline - self._clock(), 0.0)
            try:
                event = self._events.get(timeout=timeout)
            except queue.Empty:
                self._on_deadline()
                continue
            self._handle(event)

    def _finished(self) -> bool:
        if self.state is SenderState.DONE:
            return True
        if self._window or self._script or self._staged or self._cursor is not None:
            return False
        if self.state is SenderState.CANCELLING:
            return True
        return self.state is SenderState.PRINTING and self._job_ended and not self._job

    # -- sending -----------------------------------------------------------------------
    def _fill(self) -> None:
        while not self._window.has_barrier():
            sent = self._peek()
            if sent is None or not self._may_send(len(sent.wire)):
                return
            self._send(sent)

    def _peek(self) -> Sent | None:
        if self._cursor is not None:
            if self._cursor < self._next_n:
                return self._history.get(self._cursor)
            self._cursor = None
        if self._staged is None:
            if self._script:
                command, tag = self._script.popleft()
                self._stage(SourceLine(command), tag)
            elif self._job and self.state is SenderState.PRINTING:
                self._stage(self._take_job_line(), Tag.JOB)
        return self._staged

    def _stage(self, source: SourceLine, tag: Tag) -> None:
        if tag is Tag.HELLO:
            self._next_n = 0
        wire = (format_line(self._next_n, source.command) + "\n").encode("ascii", "replace")
        self._staged = Sent(self._next_n, wire, source, tag)

    def _take_job_line(self) -> SourceLine:
        source = self._job.popleft()
        self._chunks[0] -= 1
        if self._chunks[0] == 0:
            self._chunks.popleft()
            if self._producer is not None:
                self._producer.consumed()
        self._tracker.queued(source)
        return source

    def _may_send(self, size: int) -> bool:
        if not self._window:
            return True
        if self.settings.flow is FlowMode.PING_PONG:
            return False
        if self._recovery.target is not None:
            # Recovering: one copy of the requested line at a time. It may exceed the byte
            # budget: the lines still unacknowledged before it have been parsed already, so
            # they are not in the printer's receive buffer.
            return not self._window.has_from(self._recovery.target)
        return self._window.bytes + size <= self.settings.window_bytes

    def _send(self, sent: Sent) -> None:
        if not self._window:
            self._timers.ok_base = self._clock()
        first = sent is self._staged
        if first:
            # Re-sent copies keep the hold estimated when the line first went out.
            sent = dataclasses.replace(sent, hold=self._model.admit(sent.source.command))
        self._write(sent.wire)
        self._window.push(sent)
        self._bytes += len(sent.wire)
        if first:
            self._staged = None
            self._history.add(sent)
            self._next_n = sent.number + 1
            if sent.tag is Tag.JOB:
                self._machine = self._machine.advance(sent.source.command)
        else:
            self._cursor = sent.number + 1

    def _write(self, data: bytes) -> None:
        log.debug("-> %s", data.decode("ascii", "replace").rstrip())
        try:
            self._transport.write(data)
        except Exception as exc:  # noqa: BLE001 - pyserial raises several types on a lost link
            raise PrinterDisconnected(f"lost connection to {self._transport.name}: {exc}") from exc

    # -- events ------------------------------------------------------------------------
    def _handle(self, event: Event) -> None:
        match event:
            case Received(text):
                self._on_line(text)
            case JobChunk(lines, last):
                self._job.extend(lines)
                if lines:
                    self._chunks.append(len(lines))
                elif self._producer is not None:
                    self._producer.consumed()
                self._job_ended = last
            case JobFailed(error):
                self._cancel()
                raise JobAborted(f"the job failed: {error}") from error
            case LinkLost(error):
                raise PrinterDisconnected(f"lost connection to {self._transport.name}: {error}")
            case Control():
                self._on_control(event)

    def _on_line(self, text: str) -> None:
        now = self._timers.last_rx = self._clock()
        reply = parse_reply(text)
        swallow, self._swallow_ok = self._swallow_ok, False
        match reply:
            case Ok() if swallow and not reply.temperatures and reply.line is None:
                # The ok that Marlin sends after each Resend acknowledges nothing; it is a
                # plain ok even with ADVANCED_OK, so an ok N.. is a real one.
                return
            case Ok():
                self._on_ok(reply, now)
            case Resend(line):
                self._on_resend(line)
                self._swallow_ok = self.settings.ok_after_resend
            case Busy():
                self._timers.ok_base = now
            case TemperatureReport(temperatures):
                self._tracker.temperatures = temperatures
            case Position():
                self._position = reply
            case Error(message, ErrorKind.FATAL):
                raise FirmwareError(f"printer error: {message}")
            case Error(message, _):
                log.info("printer: %s", message)
            case Start():
                raise PrinterReset("the printer restarted (it sent 'start'); the job is lost")
            case _:
                log.debug("ignored: %s", text)

    def _on_ok(self, reply: Ok, now: float) -> None:
        self._strikes = 0
        self._timers.ok_base = now
        if reply.temperatures:
            self._tracker.temperatures = reply.temperatures
            acked = self._window.ack_through_m105()
        elif reply.line is not None and self.settings.advanced_ok:
            acked = self._window.ack_through(reply.line)
            self._recovered += sum(1 for s in acked if s.number != reply.line)
        else:
            one = self._window.ack()
            acked = [one] if one else []
        for sent in acked:
            self._acked(sent, now)
        self._report()

    def _acked(self, sent: Sent, now: float) -> None:
        self._last_acked = sent
        self._recovery.acked(sent.number)
        match sent.tag:
            case Tag.JOB:
                self._tracker.acked(sent.source, now)
            case Tag.PAUSE_POSITION:
                self._park()
            case Tag.PARK if self.state is SenderState.PAUSING and not self._script:
                if not any(s.tag is Tag.PARK for s in self._window):
                    self._paused()
            case _:
                pass

    def _on_resend(self, line: int) -> None:
        rewind = self._recovery.request(line, self._next_n, self._history, self._window)
        if rewind is not None:
            self._cursor = rewind

    def _unstage(self) -> None:
        staged, self._staged = self._staged, None
        assert staged is not None
        if staged.tag is Tag.JOB:
            self._job.appendleft(staged.source)
            self._chunks.appendleft(1)
        else:
            self._script.appendleft((staged.source.command, staged.tag))

    # -- reporting ---------------------------------------------------------------------
    def _acked_line(self) -> AckedLine | None:
        sent = self._last_acked
        if sent is None:
            return None
        return AckedLine(sent.number, sent.source.number, sent.source.command)

    def _report(self, *, force: bool = False, message: str | None = None) -> None:
        now = self._clock()
        if self._on_progress is None or (not force and now < self._next_report):
            return
        self._next_report = now + self.settings.progress_interval
        self._timers.last_report = now
        self._on_progress(self._tracker.snapshot(self.state, now, self._recovery.honoured, message))
