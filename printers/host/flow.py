"""Bookkeeping of sent lines: the resend history and the window of unacknowledged lines."""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass

from printers.gcode import SourceLine, command_word

__all__ = ["LONG_COMMANDS", "History", "Sent", "Tag", "Window"]

#: Commands that legitimately keep the ``ok`` back for a long time.
LONG_COMMANDS = frozenset({"M109", "M190", "M191", "G28", "G29", "G4", "M400", "M303", "M600"})


class Tag(enum.Enum):
    """Why the host sent a line of its own."""

    JOB = "job"
    HELLO = "hello"
    PROBE = "probe"
    POLL = "poll"
    SETUP = "setup"
    PAUSE_SYNC = "pause-sync"
    PAUSE_POSITION = "pause-position"
    PARK = "park"
    UNPARK = "unpark"
    CANCEL = "cancel"


@dataclass(frozen=True)
class Sent:
    """A numbered line as it went on the wire."""

    number: int
    wire: bytes
    source: SourceLine
    tag: Tag
    #: Seconds the firmware may legitimately keep this line's ``ok`` back, by the host's
    #: own model (see :mod:`printers.host.deadlines`).
    hold: float = 0.0

    @property
    def code(self) -> str:
        """The command code, e.g. ``G1``."""
        return command_word(self.source.command)

    @property
    def is_long(self) -> bool:
        """Whether the firmware may take long to acknowledge it."""
        return self.code in LONG_COMMANDS

    @property
    def barrier(self) -> bool:
        """Whether nothing may follow it until it is acknowledged."""
        return self.tag in (Tag.HELLO, Tag.PAUSE_SYNC, Tag.PAUSE_POSITION)


class History:
    """The last ``size`` numbered lines, to answer resend requests."""

    def __init__(self, size: int) -> None:
        self._lines: deque[Sent] = deque(maxlen=size)

    def add(self, sent: Sent) -> None:
        """Remember a line sent for the first time."""
        self._lines.append(sent)

    @property
    def oldest(self) -> int | None:
        """The oldest line number still held."""
        return self._lines[0].number if self._lines else None

    def get(self, number: int) -> Sent | None:
        """Return line ``number`` if it is still held."""
        if not self._lines:
            return None
        index = number - self._lines[0].number
        if 0 <= index < len(self._lines):
            return self._lines[index]
        return None

    def clear(self) -> None:
        """Forget everything (after renumbering with M110)."""
        self._lines.clear()


class Window:
    """Lines sent and not yet acknowledged, oldest first, with their byte count."""

    def __init__(self) -> None:
        self._lines: deque[Sent] = deque()
        self.bytes = 0

    def __len__(self) -> int:
        return len(self._lines)

    def __iter__(self) -> Iterator[Sent]:
        return iter(self._lines)

    def push(self, sent: Sent) -> None:
        """Record a line just written."""
        self._lines.append(sent)
        self.bytes += len(sent.wire)

    def ack(self) -> Sent | None:
        """Retire the oldest line on a plain ``ok``."""
        if not self._lines:
            return None
        sent = self._lines.popleft()
        self.bytes -= len(sent.wire)
        return sent

    @property
    def head(self) -> Sent | None:
        """The oldest unacknowledged line."""
        return self._lines[0] if self._lines else None

    def ack_through(self, number: int) -> list[Sent]:
        """Retire every line numbered ``number`` or lower, on an ADVANCED_OK ``ok N..``.

        Marlin runs lines in order and names the line it acknowledges, so every earlier
        line has run too, whether or not its own ``ok`` made it back. The window is kept
        in sending order, which is line order (re-sent copies keep their numbers).
        """
        done = []
        while self._lines and self._lines[0].number <= number:
            sent = self.ack()
            assert sent is not None
            done.append(sent)
        return done

    def ack_through_m105(self) -> list[Sent]:
        """Retire lines up to the oldest M105 on an ``ok T:..`` reply.

        The firmware runs lines in order, so once it answers an M105 every earlier line
        has run, whether or not its own ``ok`` made it back. A reply with no M105 in
        flight is a late answer to one already retired, and retires nothing: taking it
        for another line's ``ok`` would count bytes as gone that may still be in the
        printer's receive buffer.
        """
        done: list[Sent] = []
        if not any(s.code == "M105" for s in self._lines):
            return done
        while self._lines:
            sent = self.ack()
            assert sent is not None
            done.append(sent)
            if sent.code == "M105":
                break
        return done

    def drop_from(self, number: int) -> int:
        """Forget the lines numbered ``number`` or later; return how many there were."""
        kept = deque(s for s in self._lines if s.number < number)
        dropped = len(self._lines) - len(kept)
        self._lines = kept
        self.bytes = sum(len(s.wire) for s in kept)
        return dropped

    def has_long(self) -> bool:
        """Return True if a long-running command is in flight."""
        return any(s.is_long for s in self._lines)

    def has_barrier(self) -> bool:
        """Return True if a line that nothing may overtake is in flight."""
        return any(s.barrier for s in self._lines)

    def fits_past_head(self, size: int, budget: int) -> bool:
        """Whether ``size`` more bytes fit in ``budget`` without counting the oldest line.

        Once the printer has been silent for longer than the window takes on the wire,
        the oldest line in flight is no longer in its receive buffer: either the firmware
        has run it (its ``ok`` was lost) or it is running it from a command slot, which
        Marlin keeps until the ``ok``. So a probe may borrow that line's bytes.
        """
        head = self.head
        return self.bytes - (len(head.wire) if head is not None else 0) + size <= budget

    def forget(self, sent: Sent) -> None:
        """Drop one line from the bookkeeping (a probe whose reply was lost)."""
        self._lines = deque(s for s in self._lines if s is not sent)
        self.bytes = sum(len(s.wire) for s in self._lines)

    def has_tag(self, tag: Tag) -> bool:
        """Return True if a line with ``tag`` is in flight."""
        return any(s.tag is tag for s in self._lines)

    def has_from(self, number: int) -> bool:
        """Return True if a line numbered ``number`` or later is in flight."""
        return any(s.number >= number for s in self._lines)
