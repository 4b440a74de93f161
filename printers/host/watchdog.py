"""What the sender does when the printer falls silent: probe, re-send, or give up."""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable

from printers.gcode import SourceLine
from printers.host.deadlines import Due, Timers
from printers.host.errors import PrinterNotResponding
from printers.host.flow import History, Sent, Tag, Window
from printers.host.handshake import FirmwareDescription
from printers.host.recovery import Recovery
from printers.host.settings import SenderState, StreamSettings
from printers.protocol import format_line

__all__ = ["Watchdog"]

log = logging.getLogger(__name__)


class Watchdog:
    """The part of :class:`~printers.host.sender.Sender` that acts on its timers.

    A lost ``ok`` leaves the host counting a line as in flight that the firmware has run.
    In window mode the stream goes on with a smaller window until every line counted in
    flight is such a ghost; in ping-pong mode it stops at once. Either way the printer
    then falls silent, and an M105 draws an ``ok T:..`` that retires every line before it
    (OctoPrint probes the same way after its 30 s timeout). The first probe comes
    ``ok_probe`` seconds after the silence outlasts what the planned moves explain; the
    full ``ok_timeout`` only counts against ``max_timeouts``. Every method runs on the
    owner thread; the attributes below belong to the sender.
    """

    settings: StreamSettings
    state: SenderState
    firmware: FirmwareDescription
    _clock: Callable[[], float]
    _timers: Timers
    _window: Window
    _history: History
    _recovery: Recovery
    _script: deque[tuple[str, Tag]]
    _staged: Sent | None
    _cursor: int | None
    _next_n: int
    _timeouts: int
    _strikes: int
    _probes: int

    def _report(self, *, force: bool = False, message: str | None = None) -> None:
        raise NotImplementedError

    def _stage(self, source: SourceLine, tag: Tag) -> None:
        raise NotImplementedError

    def _unstage(self) -> None:
        raise NotImplementedError

    def _send(self, sent: Sent) -> None:
        raise NotImplementedError

    def _polling(self) -> bool:
        return not self.firmware.has("AUTOREPORT_TEMP") and self.state is not SenderState.DONE

    def _on_deadline(self) -> None:
        now = self._clock()
        due = self._timers.due(now, self._window, self._polling())
        if Due.REPORT in due:
            self._report(force=True)
        if Due.POLL in due and not self._window.has_long() and not self._window.has_tag(Tag.POLL):
            self._script.append(("M105", Tag.POLL))
        if Due.TIMEOUT in due:
            self._on_timeout(now)
        elif Due.PROBE in due:
            self._timers.probed()
            self._probes += 1
            self._kick(early=True)

    def _on_timeout(self, now: float) -> None:
        if self._window.has_long() and not self._timers.rx_silent(now):
            # Heating or homing may legitimately take minutes, so this is no timeout; but
            # the command's ok, or a probe's reply, may be lost: add a probe if it fits.
            self._timers.ok_base = now
            size = len(format_line(self._next_n, "M105")) + 1
            rewinding = self._recovery.target is not None or self._cursor is not None
            if not rewinding and self._window.fits_past_head(size, self.settings.window_bytes):
                self._probes += 1
                self._send_probe("a long command is taking long; probing with M105")
            return
        self._timeouts += 1
        self._strikes += 1
        self._timers.restart(now)
        if self._strikes > self.settings.max_timeouts:
            raise PrinterNotResponding(
                f"no response from the printer after {self._strikes - 1} timeouts in a row"
            )
        self._kick(early=False)

    def _kick(self, *, early: bool) -> None:
        """Get an answer from a silent printer: re-send the line being recovered, or M105."""
        target = self._recovery.target
        if target is not None:
            log.warning("no answer to the re-sent line %d; sending it again", target)
            self._window.drop_from(target)
            self._cursor, self._recovery.stale = target, 0
            copy = self._history.get(target)
            if copy is not None:
                self._send(copy)
            return
        if self._cursor is not None:
            return  # rewinding: the next copy will draw an answer when the window allows
        silent = next((s for s in self._window if s.tag is Tag.PROBE), None)
        size = len(format_line(self._next_n, "M105")) + 1
        fits = self._window.fits_past_head(size, self.settings.window_bytes)
        if silent is None and early and not fits:
            log.debug("no room for an early M105 probe; waiting for the ok timeout")
            return
        if silent is not None:
            # The probe's own reply was lost. Replace it only when nothing followed it and
            # the new one fits, so no byte the printer may still hold goes uncounted.
            if early or list(self._window)[-1] is not silent or not fits:
                return
            self._window.forget(silent)
        if early:
            self._send_probe("the printer is silent for longer than expected; probing with M105")
        else:
            self._send_probe("no ok from the printer; probing with M105", logging.WARNING)

    def _send_probe(self, why: str, level: int = logging.INFO) -> None:
        log.log(level, why)
        if self._staged is not None and self._staged.tag is not Tag.PROBE:
            self._unstage()
        self._stage(SourceLine("M105"), Tag.PROBE)
        assert self._staged is not None
        self._send(self._staged)  # past the byte budget when it must: the point is an answer
