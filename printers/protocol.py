"""Pure functions for the Marlin host protocol: line formatting and reply parsing."""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass, field

__all__ = [
    "Busy",
    "Capability",
    "Echo",
    "Error",
    "ErrorKind",
    "FirmwareInfo",
    "Ok",
    "Position",
    "Reply",
    "Resend",
    "Start",
    "Temperature",
    "TemperatureReport",
    "Unknown",
    "Wait",
    "checksum",
    "format_line",
    "parse_reply",
    "strip_comment",
]


def strip_comment(line: str) -> str:
    """Return ``line`` without its ``;`` or ``(...)`` comments and surrounding blanks.

    Examples
    --------
    >>> strip_comment("G1 X1 ; move")
    'G1 X1'
    >>> strip_comment("(setup) M104 S200")
    'M104 S200'
    >>> strip_comment(";LAYER:3")
    ''
    """
    text = line.split(";", 1)[0]
    if "(" in text:
        text = re.sub(r"\([^)]*\)", "", text)
    return " ".join(text.split())


def checksum(text: str) -> int:
    """Return the XOR of every byte of ``text`` (Marlin's line checksum).

    Examples
    --------
    >>> checksum("N0 M110 N0")
    125
    """
    value = 0
    for byte in text.encode("ascii", "replace"):
        value ^= byte
    return value


def format_line(n: int, cmd: str) -> str:
    """Return the numbered, checksummed wire form of a command, without the newline.

    Comments are stripped first, since Marlin checksums what it receives.

    Parameters
    ----------
    n : int
        Line number (``N``).
    cmd : str
        G-code command, possibly with a comment.

    Examples
    --------
    >>> format_line(0, "M110 N0")
    'N0 M110 N0*125'
    >>> format_line(7, "G1 X10 ; go")
    'N7 G1 X10*86'
    """
    body = f"N{n} {strip_comment(cmd)}"
    return f"{body}*{checksum(body)}"


class ErrorKind(enum.Enum):
    """What an ``Error:`` line asks the host to do."""

    #: A transmission error; a ``Resend`` follows, the job goes on.
    LINE = "line"
    #: Harmless (unknown command, SD card messages).
    IGNORED = "ignored"
    #: The firmware stopped or will stop (kill, thermal runaway, MAXTEMP, ...).
    FATAL = "fatal"


@dataclass(frozen=True)
class Temperature:
    """One heater reading: the sensor name (``T``, ``T0``, ``B``, ``C``), current and target."""

    sensor: str
    current: float
    target: float | None


@dataclass(frozen=True)
class Ok:
    """An acknowledgement, plain or with ADVANCED_OK fields or an M105 temperature report."""

    line: int | None = None
    planner_free: int | None = None
    buffer_free: int | None = None
    temperatures: tuple[Temperature, ...] = ()


@dataclass(frozen=True)
class Resend:
    """A request to re-send from ``line`` onwards."""

    line: int


@dataclass(frozen=True)
class Busy:
    """A keepalive: the firmware is working on a long command."""

    reason: str


@dataclass(frozen=True)
class Wait:
    """Marlin ``NO_TIMEOUTS`` idle message: the command queue is empty."""


@dataclass(frozen=True)
class TemperatureReport:
    """An unsolicited temperature report (M155 auto-report, heat-up progress)."""

    temperatures: tuple[Temperature, ...]


@dataclass(frozen=True)
class Error:
    """An ``Error:`` or ``!!`` line, classified."""

    message: str
    kind: ErrorKind


@dataclass(frozen=True)
class Start:
    """The boot banner ``start``: the board has just reset."""


@dataclass(frozen=True)
class Capability:
    """One ``Cap:NAME:VALUE`` line of the M115 report."""

    name: str
    enabled: bool


@dataclass(frozen=True)
class FirmwareInfo:
    """The ``FIRMWARE_NAME:...`` line of the M115 report, split into its fields."""

    fields: dict[str, str] = field(hash=False)

    @property
    def name(self) -> str:
        """The firmware name and version, e.g. ``Marlin 2.1.2``."""
        return self.fields.get("FIRMWARE_NAME", "")


@dataclass(frozen=True)
class Position:
    """An M114 position report (logical coordinates)."""

    x: float
    y: float
    z: float
    e: float


@dataclass(frozen=True)
class Echo:
    """An ``echo:`` message that asks nothing of the host."""

    text: str


@dataclass(frozen=True)
class Unknown:
    """Any line this parser does not recognise (noise, banners)."""

    text: str


Reply = (
    Ok
    | Resend
    | Busy
    | Wait
    | TemperatureReport
    | Error
    | Start
    | Capability
    | FirmwareInfo
    | Position
    | Echo
    | Unknown
)

_TEMP = re.compile(r"\b([TBC]\d?)\s*:\s*(-?\d+(?:\.\d+)?)(?:\s*/\s*(-?\d+(?:\.\d+)?))?")
_OK_FIELD = re.compile(r"\b([NPB])(\d+)\b")
_RESEND = re.compile(r"^(?:resend|rs)\b\s*:?\s*(?:n\s*:?\s*)?(\d+)", re.IGNORECASE)
_POSITION = re.compile(r"\b([XYZE])\s*:\s*(-?\d+(?:\.\d+)?)")
_FW_KEY = re.compile(r"\b([A-Z_]+):")
# Transmission errors (a Resend follows). "Last Line" also catches variants with bit flips
# elsewhere in the message, which should not cancel a print.
_LINE_ERRORS = (
    "checksum",
    "line number",
    "linenumber",
    "last line",
    "expected line",
    "format error",
    "no line number",
)
_IGNORED_ERRORS = ("unknown command", "sd ", "volume.init", "opendir", "open failed", "cannot")


def parse_temperatures(text: str) -> tuple[Temperature, ...]:
    """Return the heater readings in a Marlin temperature report.

    Examples
    --------
    >>> parse_temperatures("T:21.30 /0.00 B:20.1/ 60 @:0 B@:0")[1]
    Temperature(sensor='B', current=20.1, target=60.0)
    """
    return tuple(
        Temperature(m.group(1), float(m.group(2)), None if m.group(3) is None else float(m.group(3)))
        for m in _TEMP.finditer(text)
    )


def _parse_ok(rest: str) -> Ok:
    temps = parse_temperatures(rest)
    fields = {} if temps else {k: int(v) for k, v in _OK_FIELD.findall(rest)}
    return Ok(fields.get("N"), fields.get("P"), fields.get("B"), temps)


def _classify_error(message: str) -> ErrorKind:
    low = message.lower()
    if any(word in low for word in _LINE_ERRORS):
        return ErrorKind.LINE
    if any(word in low for word in _IGNORED_ERRORS):
        return ErrorKind.IGNORED
    return ErrorKind.FATAL


def _parse_firmware_info(text: str) -> FirmwareInfo:
    keys = list(_FW_KEY.finditer(text))
    fields = {}
    for i, match in enumerate(keys):
        end = keys[i + 1].start() if i + 1 < len(keys) else len(text)
        fields[match.group(1)] = text[match.end() : end].strip()
    return FirmwareInfo(fields)


def _parse_position(text: str) -> Position | None:
    # Marlin appends stepper counts after "Count"; only the logical part is wanted.
    head = re.split(r"\bcount\b", text, maxsplit=1, flags=re.IGNORECASE)[0]
    axes = {k: float(v) for k, v in _POSITION.findall(head)}
    if not {"X", "Y", "Z"} <= axes.keys():
        return None
    return Position(axes["X"], axes["Y"], axes["Z"], axes.get("E", 0.0))


def parse_reply(line: str) -> Reply:
    """Classify one line received from the printer.

    Parsing is lenient about case, spaces and noise, because the link has no checksum in
    the printer-to-host direction.

    Examples
    --------
    >>> parse_reply("ok N12 P15 B3")
    Ok(line=12, planner_free=15, buffer_free=3, temperatures=())
    >>> parse_reply("Resend: 42")
    Resend(line=42)
    >>> parse_reply("echo:busy: processing")
    Busy(reason='processing')
    """
    text = line.strip().lstrip("\x00")
    low = text.lower()
    if low == "ok" or low.startswith("ok "):
        return _parse_ok(text[2:])
    if low.startswith(("resend", "rs ", "rs:")) or low == "rs":
        match = _RESEND.match(text)
        return Resend(int(match.group(1))) if match else Unknown(text)
    if low.startswith("echo:busy:") or low.startswith("busy:"):
        return Busy(text.split("busy:", 1)[1].strip() if "busy:" in text else text[10:].strip())
    if low == "wait":
        return Wait()
    if low == "start":
        return Start()
    if low.startswith("error:") or low.startswith("!!"):
        message = text[6:].strip() if low.startswith("error:") else text[2:].strip() or "!!"
        kind = ErrorKind.FATAL if low.startswith("!!") else _classify_error(message)
        return Error(message, kind)
    if low.startswith("cap:"):
        parts = text[4:].split(":")
        return Capability(parts[0].strip().upper(), len(parts) > 1 and parts[1].strip() == "1")
    if low.startswith("firmware_name:"):
        return _parse_firmware_info(text)
    if "kill() called" in low or low.startswith("fatal:"):
        return Error(text, ErrorKind.FATAL)
    return _parse_other(text, low)


def _parse_other(text: str, low: str) -> Reply:
    if low.startswith("echo:"):
        return Echo(text[5:].strip())
    if low.startswith(("t:", "b:", "t0:")):
        temps = parse_temperatures(text)
        if temps:
            return TemperatureReport(temps)
    if low.startswith("x:"):
        position = _parse_position(text)
        if position is not None:
            return position
    return Unknown(text)
