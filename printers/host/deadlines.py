"""The sender's clocks: how long the printer may stay silent, and what is due when it does."""

from __future__ import annotations

import enum
import math
from collections import deque

from printers.gcode import MachineState, command_word, words
from printers.host.flow import LONG_COMMANDS, Tag, Window
from printers.host.settings import StreamSettings

__all__ = ["HOLD_MARGIN", "LOOKBACK", "Due", "MoveModel", "Timers", "move_time"]

#: Moves that may be ahead of a new line in the firmware: planner blocks (Marlin
#: ``BLOCK_BUFFER_SIZE`` 16), command slots (``BUFSIZE`` 4) and a window of short lines.
LOOKBACK = 24
#: A low acceleration (mm/s^2), so that estimated move times err long.
ASSUMED_ACCEL = 500.0
#: Factor on the estimated hold, for feed-rate overrides and axis speed limits.
HOLD_MARGIN = 1.5
#: Commands that wait for the planner to empty before their ``ok`` (G4 then dwells).
_SYNCING = frozenset({"M400", "G4", "G92", "M18", "M84"})
_MOVES = frozenset({"G0", "G1", "G2", "G3"})


def _rest_to_rest(length: float, speed: float) -> float:
    """Seconds for ``length`` mm from standstill to standstill, capped at ``speed`` mm/s."""
    if length <= 0.0 or speed <= 0.0:
        return 0.0
    if length >= speed * speed / ASSUMED_ACCEL:
        return length / speed + speed / ASSUMED_ACCEL
    return 2.0 * math.sqrt(length / ASSUMED_ACCEL)


def _arc_length(
    before: MachineState, after: MachineState, params: dict[str, float], cw: bool
) -> float:
    sx, sy, ex, ey = before.x, before.y, after.x, after.y
    if "R" in params:
        radius, chord = abs(params["R"]), math.hypot(ex - sx, ey - sy)
        if radius == 0.0 or chord == 0.0:
            return math.hypot(chord, after.z - before.z)
        sweep = 2.0 * math.asin(min(chord / (2.0 * radius), 1.0))
        if params["R"] < 0:
            sweep = 2.0 * math.pi - sweep
    else:
        cx, cy = sx + params.get("I", 0.0), sy + params.get("J", 0.0)
        radius = math.hypot(sx - cx, sy - cy)
        a0, a1 = math.atan2(sy - cy, sx - cx), math.atan2(ey - cy, ex - cx)
        sweep = ((a0 - a1) if cw else (a1 - a0)) % (2.0 * math.pi)
        if sweep < 1e-9:
            sweep = 2.0 * math.pi  # same start and end: a full circle
    return math.hypot(radius * sweep, after.z - before.z)


def move_time(before: MachineState, after: MachineState, command: str) -> float:
    """Return an upper estimate of the seconds a move takes, 0 for anything else.

    Parameters
    ----------
    before, after : MachineState
        The host's state before and after ``command``.
    command : str
        A comment-free G-code line.

    Examples
    --------
    >>> a = MachineState()
    >>> round(move_time(a, a.advance("G1 X100 F6000"), "G1 X100 F6000"), 3)
    1.2
    >>> move_time(a, a.advance("M104 S200"), "M104 S200")
    0.0
    """
    code = command_word(command)
    if code not in _MOVES:
        return 0.0
    if code in ("G2", "G3"):
        length = _arc_length(before, after, words(command), code == "G2")
    else:
        length = math.dist((before.x, before.y, before.z), (after.x, after.y, after.z))
    if length == 0.0:
        length = abs(after.e - before.e)
    return _rest_to_rest(length, after.feedrate / 60.0)


class MoveModel:
    """Follows every line the host sends and estimates how long each may hold its ``ok``.

    Marlin acknowledges a move once it is planned, so a move's ``ok`` waits at most for
    the oldest planned block to finish; a synchronising command (M400, G4, ...) waits for
    the planner to drain. The model keeps the times of the last :data:`LOOKBACK` moves,
    an upper bound on what can be planned ahead of a new line.

    Parameters
    ----------
    unknown : float
        Hold given to commands of unknown length (homing, heating, filament change).
    """

    def __init__(self, unknown: float) -> None:
        self._state = MachineState()
        self._moves: deque[float] = deque(maxlen=LOOKBACK)
        self._unknown = unknown

    def admit(self, command: str) -> float:
        """Note ``command`` as sent for the first time; return its hold in seconds."""
        code = command_word(command)
        after = self._state.advance(command)
        ahead = max(self._moves, default=0.0)
        if code in _MOVES:
            own = move_time(self._state, after, command)
            # An arc is planned in segments, so its ok comes near its own end.
            hold = ahead + (own if code in ("G2", "G3") else 0.0)
            self._moves.append(own)
        elif code in _SYNCING:
            params = words(command)
            dwell = params.get("P", 0.0) / 1000.0 + params.get("S", 0.0) if code == "G4" else 0.0
            hold = sum(self._moves) + dwell
            self._moves.clear()
        elif code in LONG_COMMANDS:
            hold = self._unknown
        else:
            hold = 0.0
        self._state = after
        return hold


class Due(enum.Enum):
    """What a timer asks of the sender."""

    REPORT = "report"
    POLL = "poll"
    PROBE = "probe"
    TIMEOUT = "timeout"


class Timers:
    """When the sender must wake up: reports, temperature polls, probes and timeouts.

    The ``ok`` clock runs from the last ``ok`` (or busy line, or the first line sent into
    an empty window). A silence longer than the holds of the lines in flight plus
    ``ok_probe`` is abnormal: one M105 is sent (:attr:`Due.PROBE`). The full
    ``ok_timeout``, extended by the same holds, still follows if that goes unanswered
    (:attr:`Due.TIMEOUT`; while a long command is in flight the sender takes it for
    another probe, not a timeout).
    """

    def __init__(self, settings: StreamSettings, reporting: bool) -> None:
        self.settings = settings
        self.reporting = reporting
        self.last_rx = self.ok_base = self.next_poll = self.last_report = 0.0
        self._probed: float | None = None  # the ok_base of the silence already probed

    def start(self, now: float) -> None:
        """Start every clock at ``now``."""
        self.last_rx = self.ok_base = self.last_report = now
        self.next_poll = now + self.settings.temp_interval

    def probed(self) -> None:
        """Note that the current silence has had its probe."""
        self._probed = self.ok_base

    def restart(self, now: float) -> None:
        """Restart the silence clocks after a timeout."""
        self.last_rx = self.ok_base = now

    def _hold(self, window: Window) -> float:
        return HOLD_MARGIN * max((s.hold for s in window), default=0.0)

    def probe_at(self, window: Window) -> float | None:
        """Return when to probe a silent printer, or None."""
        if not window or self.settings.ok_probe is None or self._probed == self.ok_base:
            return None
        if window.has_tag(Tag.PROBE):
            return None  # one is on its way already
        return self.ok_base + self.settings.ok_probe + self._hold(window)

    def timeout_at(self, window: Window) -> float | None:
        """Return when the ``ok`` timeout expires, or None with nothing in flight."""
        if not window:
            return None
        return self.ok_base + self.settings.ok_timeout + self._hold(window)

    def rx_silent(self, now: float) -> bool:
        """Whether nothing at all has come from the printer for ``rx_timeout``."""
        return now >= self.last_rx + self.settings.rx_timeout

    def _report_at(self) -> float | None:
        # A slow periodic report keeps elapsed time and ETA moving while idle.
        if not self.reporting:
            return None
        return self.last_report + max(self.settings.progress_interval, 1.0)

    def deadline(self, window: Window, polling: bool) -> float:
        """Return the next time something may be due."""
        times = [self.last_rx + self.settings.rx_timeout]
        for at in (self._report_at(), self.probe_at(window), self.timeout_at(window)):
            if at is not None:
                times.append(at)
        if polling:
            times.append(self.next_poll)
        return min(times)

    def due(self, now: float, window: Window, polling: bool) -> set[Due]:
        """Return what is due at ``now``."""
        due = set()
        report = self._report_at()
        if report is not None and now >= report:
            due.add(Due.REPORT)
        if polling and now >= self.next_poll:
            self.next_poll = now + self.settings.temp_interval
            due.add(Due.POLL)
        timeout = self.timeout_at(window)
        if self.rx_silent(now) or (timeout is not None and now >= timeout):
            due.add(Due.TIMEOUT)
        probe = self.probe_at(window)
        if probe is not None and now >= probe:
            due.add(Due.PROBE)
        return due
