"""Settings of the serial host, and the progress and result values it reports."""

from __future__ import annotations

import enum
from dataclasses import dataclass

from printers.protocol import Temperature

__all__ = ["FlowMode", "JobStatus", "Progress", "SenderState", "StreamResult", "StreamSettings"]


class FlowMode(enum.Enum):
    """How many unacknowledged bytes may be on their way to the printer."""

    #: Keep up to ``window`` bytes unacknowledged (fills the link).
    WINDOW = "window"
    #: One line at a time, each waiting for its ``ok`` (what most hosts do).
    PING_PONG = "ping-pong"


class SenderState(enum.Enum):
    """Life cycle of a streaming session."""

    CONNECTING = "connecting"
    PRINTING = "printing"
    PAUSING = "pausing"
    PAUSED = "paused"
    CANCELLING = "cancelling"
    DONE = "done"
    FAILED = "failed"


class JobStatus(enum.Enum):
    """How a job that did not fail ended."""

    COMPLETED = "completed"
    CANCELLED = "cancelled"
    EMERGENCY_STOPPED = "emergency-stopped"


@dataclass(frozen=True)
class StreamSettings:
    """How the host talks to the printer.

    Attributes
    ----------
    flow : FlowMode
        Byte window or ping-pong.
    rx_buffer : int
        The firmware's receive buffer (Marlin ``RX_BUFFER_SIZE``, 128 on AVR boards).
    window : int | None
        Unacknowledged bytes allowed in window mode; ``None`` means ``rx_buffer - 1``.
        Values above ``rx_buffer - 1`` are refused, since the overflow would be lost.
    history : int
        Sent lines kept for resends (at least 64).
    ok_timeout : float
        Seconds without an ``ok`` while lines are unacknowledged before it counts as a
        timeout and M105 is sent (suspended while a long command such as M109, G28 or
        M400 is in flight; extended by the time the host expects the planned moves to
        hold the ``ok`` back).
    ok_probe : float | None
        Seconds of silence beyond that expectation after which a lost ``ok`` is
        suspected and M105 sent once, without counting a timeout; ``None`` waits for
        ``ok_timeout``. It must exceed the time the window takes on the wire; at or above
        ``ok_timeout`` the timeout comes first.
    advanced_ok : bool
        Use the line number of ADVANCED_OK replies (``ok N<n> P.. B..``): every line up
        to N is done, so a lost ``ok`` is made good by the next one.
    rx_timeout : float
        Seconds without any byte from the printer before probing.
    max_timeouts : int
        Consecutive timeouts before giving up on the printer.
    max_resends : int
        Requests in a row for one line before giving up.
    ok_after_resend : bool
        The firmware sends ``ok`` right after each ``Resend:`` (Marlin 1.1.x and recent
        2.x); that ``ok`` then acknowledges nothing.
    connect_timeout : float
        Seconds to wait for the handshake reply, per attempt.
    connect_attempts : int
        Handshake attempts.
    temp_interval : float
        Seconds between temperature reports (``M155 S..``, or M105 polling when the
        firmware has no auto-report).
    progress_interval : float
        Minimum seconds between two progress callbacks.
    park_lift, park_retract : float
        Millimetres of Z lift and filament retraction when pausing.
    park_x, park_y : float | None
        Where to park the head when pausing (``None``: stay).
    """

    flow: FlowMode = FlowMode.WINDOW
    rx_buffer: int = 128
    window: int | None = None
    history: int = 256
    ok_timeout: float = 10.0
    ok_probe: float | None = 1.0
    advanced_ok: bool = True
    rx_timeout: float = 30.0
    max_timeouts: int = 5
    max_resends: int = 10
    ok_after_resend: bool = True
    connect_timeout: float = 5.0
    connect_attempts: int = 3
    temp_interval: float = 2.0
    progress_interval: float = 0.25
    park_lift: float = 10.0
    park_retract: float = 2.0
    park_x: float | None = 0.0
    park_y: float | None = 0.0

    def __post_init__(self) -> None:
        if self.history < 64:
            raise ValueError(f"history: must be at least 64 lines (got {self.history})")
        if self.rx_buffer < 16:
            raise ValueError(f"rx_buffer: must be at least 16 bytes (got {self.rx_buffer})")
        if self.ok_probe is not None and not self.ok_probe > 0.0:
            raise ValueError(f"ok_probe: must be above 0 s (got {self.ok_probe:g})")
        if self.window is not None and not 1 <= self.window <= self.rx_buffer - 1:
            raise ValueError(
                f"window: must be between 1 and rx_buffer - 1 = {self.rx_buffer - 1} bytes "
                f"(got {self.window})"
            )

    @property
    def window_bytes(self) -> int:
        """The byte budget in window mode."""
        return self.window if self.window is not None else self.rx_buffer - 1


@dataclass(frozen=True)
class Progress:
    """A snapshot of a running job, passed to the progress callback.

    Attributes
    ----------
    state : SenderState
    lines_done : int
        Job lines acknowledged.
    total_lines : int | None
        Job lines in all, when known in advance.
    source_line : int | None
        Input line of the last acknowledged job line.
    layer : int | None
        Layer (from ``;LAYER:n``) of the last acknowledged job line.
    percent : float | None
        Completion: from ``M73 P``, else from lines when the total is known.
    elapsed : float
        Seconds since printing started.
    eta : float | None
        Seconds left: from ``M73 R``, else from the file's estimate scaled by progress.
    temperatures : tuple[Temperature, ...]
        Latest heater readings.
    resends : int
        Resend requests honoured so far.
    message : str | None
        A notice for the user (paused, resumed, ...).
    """

    state: SenderState
    lines_done: int
    total_lines: int | None
    source_line: int | None
    layer: int | None
    percent: float | None
    elapsed: float
    eta: float | None
    temperatures: tuple[Temperature, ...]
    resends: int
    message: str | None = None


@dataclass(frozen=True)
class StreamResult:
    """What a finished stream reports.

    ``timeouts`` counts the full ``ok_timeout``/``rx_timeout`` expiries; ``resends`` the
    resend requests honoured.
    """

    status: JobStatus
    lines: int
    bytes_sent: int
    resends: int
    timeouts: int
    elapsed: float
    firmware: str
    #: M105 probes sent after an unexplained silence shorter than ``ok_timeout``.
    probes: int = 0
    #: Lines whose own ``ok`` never came, acknowledged by a later ADVANCED_OK ``ok N..``.
    recovered_oks: int = 0
