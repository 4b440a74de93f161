"""Exceptions raised by the printer host and the simulated printer."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "AckedLine",
    "ConnectionFailed",
    "FirmwareError",
    "JobAborted",
    "PortBusy",
    "PortError",
    "PortNotFound",
    "PortPermissionDenied",
    "PrinterDisconnected",
    "PrinterError",
    "PrinterNotResponding",
    "PrinterReset",
    "ResendLimitExceeded",
    "ResendWindowExceeded",
]


@dataclass(frozen=True)
class AckedLine:
    """A job line the firmware acknowledged.

    Attributes
    ----------
    number : int
        Protocol line number (the ``N`` on the wire).
    source_line : int | None
        1-based line of the input file, ``None`` for host-inserted commands.
    command : str
        The command text without line number or checksum.
    """

    number: int
    source_line: int | None
    command: str


class PrinterError(Exception):
    """Base class of every error raised by :mod:`printers`."""


class PortError(PrinterError):
    """The serial port could not be opened."""


class PortNotFound(PortError):
    """The serial port does not exist."""


class PortBusy(PortError):
    """Another program holds the serial port."""


class PortPermissionDenied(PortError):
    """The user may not open the serial port."""


class ConnectionFailed(PrinterError):
    """The port opened but no Marlin-style firmware answered the handshake."""


class JobAborted(PrinterError):
    """A print stopped before its end.

    Attributes
    ----------
    last_acked : AckedLine | None
        The last job line the firmware acknowledged, if any.
    resume_line : int | None
        The input line to pass to ``--resume-from``, if resuming makes sense.
    """

    def __init__(
        self, message: str, last_acked: AckedLine | None = None, resume_line: int | None = None
    ) -> None:
        super().__init__(message)
        self.last_acked = last_acked
        self.resume_line = resume_line

    def describe_last_acked(self) -> str:
        """Return a phrase naming the last acknowledged line, for messages."""
        ack = self.last_acked
        if ack is None:
            return "no line was acknowledged"
        where = f"input line {ack.source_line}" if ack.source_line is not None else "host command"
        return f"last acknowledged: {where} (N{ack.number} {ack.command!r})"


class PrinterDisconnected(JobAborted):
    """The serial link broke (cable pulled, board powered off)."""


class PrinterReset(JobAborted):
    """The firmware rebooted mid-job (it sent ``start``); the job state is lost."""


class FirmwareError(JobAborted):
    """The firmware reported a fatal error (``Error:``, ``!!``, kill, thermal runaway)."""


class PrinterNotResponding(JobAborted):
    """Too many consecutive communication timeouts."""


class ResendWindowExceeded(JobAborted):
    """The firmware asked for a line that has already left the resend history."""


class ResendLimitExceeded(JobAborted):
    """The firmware asked for the same line too many times in a row."""
