"""Deciding what to do with a resend request: rewind, ignore a repeat, or give up."""

from __future__ import annotations

import logging

from printers.host.errors import ResendLimitExceeded, ResendWindowExceeded
from printers.host.flow import History, Window

__all__ = ["Recovery"]

log = logging.getLogger(__name__)


class Recovery:
    """The line being recovered and the repeated requests still to be expected for it.

    When Marlin refuses a line it drains its receive buffer, so every line that was in
    flight behind it is lost, and each of those that arrives later asks for the same line
    again. Those repeats are counted at the rewind and ignored; the first request beyond
    the count is a new error (the re-sent copy was damaged too).
    """

    def __init__(self, max_resends: int) -> None:
        self.max_resends = max_resends
        self.target: int | None = None
        self.stale = 0
        self.renumbered = 0
        self.honoured = 0
        self._streak = (0, 0)

    def request(self, line: int, next_n: int, history: History, window: Window) -> int | None:
        """Handle ``Resend: line``; return the line to rewind to, or None to ignore it.

        Raises
        ------
        ResendWindowExceeded
            The line has left the history.
        ResendLimitExceeded
            The line was asked for too many times in a row.
        """
        if line < self.renumbered or line > next_n:
            log.debug("ignoring resend request for line %d", line)
            return None
        if self.target is not None and line > self.target:
            # The firmware has the recovered line (its ok was lost, or an extra copy was
            # refused): recovery is over.
            self.done()
        if line == next_n:
            window.drop_from(line)
            return None  # nothing sent is missing
        if line == self.target and self.stale > 0:
            self.stale -= 1  # caused by a line that was in flight before the rewind
            return None
        if history.get(line) is None:
            raise ResendWindowExceeded(
                f"the printer asked for line {line}, which has left the resend history "
                f"(oldest kept: {history.oldest})"
            )
        count = self._streak[1] + 1 if self._streak[0] == line else 1
        if count > self.max_resends:
            raise ResendLimitExceeded(
                f"the printer asked for line {line} {count - 1} times in a row; "
                "the link is too noisy (check the cable, lower the baud rate)"
            )
        self._streak = (line, count)
        self.honoured += 1
        log.info("resending from line %d", line)
        self.stale = max(window.drop_from(line) - 1, 0)
        self.target = line
        return line

    def acked(self, number: int) -> None:
        """Note an acknowledged line; acknowledging the target ends the recovery."""
        if self.target is not None and number >= self.target:
            self.done()

    def done(self) -> None:
        """End the recovery."""
        self.target, self.stale, self._streak = None, 0, (0, 0)

    def renumber(self, at: int) -> None:
        """Forget the recovery: lines below ``at`` were renumbered away with M110."""
        self.done()
        self.renumbered = at
