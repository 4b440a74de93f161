"""Reading G-code for streaming: source lines, layer and progress markers, machine state."""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace

from printers.protocol import strip_comment

__all__ = [
    "MAX_COMMAND",
    "CommandTooLong",
    "MachineState",
    "SourceLine",
    "command_word",
    "parse_estimate",
    "parse_m73",
    "source_lines",
    "words",
]

#: ``;LAYER:n`` with at most 9 digits: a longer number is no layer a printer prints.
_LAYER = re.compile(r";\s*LAYER\s*:\s*(-?[0-9]{1,9})(?![0-9])", re.IGNORECASE)
_ESTIMATE = re.compile(r"estimated printing time[^=]*=\s*(.+)$", re.IGNORECASE)
_DURATION_PART = re.compile(r"(\d+(?:\.\d+)?)\s*([dhms])")
_UNITS = {"d": 86400.0, "h": 3600.0, "m": 60.0, "s": 1.0}
#: Longest printing time, s, an estimate comment is believed for (a year).
MAX_ESTIMATE = 365 * 86400.0


#: Longest command sent, characters, comment removed: Marlin's ``MAX_CMD_SIZE`` is 96 bytes,
#: and a longer line, cut short by the firmware, fails its checksum and is resent forever.
MAX_COMMAND = 96


class CommandTooLong(ValueError):
    """A command longer than :data:`MAX_COMMAND`; ``number`` is its 1-based input line."""

    def __init__(self, number: int, length: int) -> None:
        super().__init__(f"line {number}: a command of {length} characters; printers read "
                         f"at most {MAX_COMMAND}")
        self.number, self.length = number, length


@dataclass(frozen=True)
class SourceLine:
    """One command to send, with where it came from.

    Attributes
    ----------
    command : str
        The command without comment.
    number : int | None
        1-based input line, ``None`` for commands the host adds (probes, scripts).
    layer : int | None
        The layer from the last ``;LAYER:n`` comment before this line.
    """

    command: str
    number: int | None = None
    layer: int | None = None


def source_lines(lines: Iterable[str], first: int = 1) -> Iterator[SourceLine]:
    """Yield the commands of a G-code text, numbered by input line, comments removed.

    Parameters
    ----------
    lines : Iterable[str]
        Raw G-code lines; consumed lazily.
    first : int
        Number of the first line.

    Raises
    ------
    CommandTooLong
        For a command of more than :data:`MAX_COMMAND` characters.

    Examples
    --------
    >>> [(s.command, s.number, s.layer) for s in source_lines(["M104 S200", ";LAYER:0", "G1 X1"])]
    [('M104 S200', 1, None), ('G1 X1', 3, 0)]
    """
    layer = None
    for number, raw in enumerate(lines, start=first):
        if ";" in raw:
            match = _LAYER.search(raw)
            if match:
                layer = int(match.group(1))
        command = strip_comment(raw)
        if len(command) > MAX_COMMAND:
            raise CommandTooLong(number, len(command))
        if command:
            yield SourceLine(command, number, layer)


def words(command: str) -> dict[str, float]:
    """Return the numeric parameters of a command, e.g. ``{'X': 1.0, 'F': 600.0}``.

    Examples
    --------
    >>> words("G1 X1.5 Y-2 F600")
    {'X': 1.5, 'Y': -2.0, 'F': 600.0}
    """
    params: dict[str, float] = {}
    for token in command.split()[1:]:
        letter, value = token[:1].upper(), token[1:]
        try:
            params[letter] = float(value) if value else 0.0
        except ValueError:
            continue
    return params


def command_word(command: str) -> str:
    """Return the command code, upper-case and without leading zeros (``G01`` -> ``G1``).

    Examples
    --------
    >>> command_word("g01 X1")
    'G1'
    """
    head = command.split(maxsplit=1)[0].upper() if command.strip() else ""
    if len(head) > 1 and head[0] in "GMT" and head[1:].isascii() and head[1:].isdigit():
        return head[0] + (head[1:].lstrip("0") or "0")  # no int(): any number of digits
    return head


def parse_m73(command: str) -> tuple[float | None, float | None]:
    """Return ``(percent, minutes_left)`` of an ``M73 P.. R..`` command, else ``(None, None)``."""
    if command_word(command) != "M73":
        return None, None
    params = words(command)
    return params.get("P"), params.get("R")


def parse_estimate(text: str) -> float | None:
    """Return the seconds of an ``estimated printing time ... = 1h 2m 3s`` comment.

    Examples
    --------
    >>> parse_estimate("; estimated printing time (normal mode) = 1h 2m 3s")
    3723.0
    >>> parse_estimate("G1 X1") is None
    True
    """
    match = _ESTIMATE.search(text)
    if not match:
        return None
    parts = _DURATION_PART.findall(match.group(1))
    if not parts:
        return None
    seconds = sum(float(value) * _UNITS[unit] for value, unit in parts)
    return seconds if seconds <= MAX_ESTIMATE else None  # garbage, not a print's time


@dataclass(frozen=True)
class MachineState:
    """What a resumed or paused job must restore, as implied by the commands sent so far.

    Positions are logical (after ``G92``), in millimetres; feed rate in mm/min.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    e: float = 0.0
    feedrate: float = 1500.0
    absolute_xyz: bool = True
    #: ``M83`` in effect; as in Marlin, ``G90`` does not clear it.
    relative_e: bool = False
    hotend: float = 0.0
    bed: float = 0.0
    fan: float = 0.0

    @property
    def e_is_relative(self) -> bool:
        """Whether E words are offsets (``G91`` or ``M83``)."""
        return self.relative_e or not self.absolute_xyz

    def advance(self, command: str) -> MachineState:
        """Return the state after ``command`` (a comment-free G-code line)."""
        code = command_word(command)
        if code in ("G0", "G1", "G2", "G3"):
            return self._move(words(command))
        if code == "G92":
            params = words(command)
            if not params:
                return replace(self, x=0.0, y=0.0, z=0.0, e=0.0)
            return replace(self, **{k.lower(): v for k, v in params.items() if k in "XYZE"})
        return self._modal(code, words(command))

    def _move(self, params: dict[str, float]) -> MachineState:
        changes: dict[str, float] = {}
        for axis in "XYZ":
            if axis in params:
                old = getattr(self, axis.lower())
                changes[axis.lower()] = params[axis] if self.absolute_xyz else old + params[axis]
        if "E" in params:
            changes["e"] = self.e + params["E"] if self.e_is_relative else params["E"]
        if "F" in params:
            changes["feedrate"] = params["F"]
        return replace(self, **changes)

    def _modal(self, code: str, params: dict[str, float]) -> MachineState:
        match code:
            case "G90":
                return replace(self, absolute_xyz=True)
            case "G91":
                return replace(self, absolute_xyz=False)
            case "M82":
                return replace(self, relative_e=False)
            case "M83":
                return replace(self, relative_e=True)
            case "M104" | "M109" if "S" in params:
                return replace(self, hotend=params["S"])
            case "M140" | "M190" if "S" in params:
                return replace(self, bed=params["S"])
            case "M106":
                return replace(self, fan=params.get("S", 255.0))
            case "M107":
                return replace(self, fan=0.0)
            case "G28":
                homed = [a for a in "XYZ" if a in params] or list("XYZ")
                return replace(self, **{a.lower(): 0.0 for a in homed})
            case _:
                return self
