"""Job progress bookkeeping: lines done, layer, M73 percentages and time left."""

from __future__ import annotations

from printers.gcode import SourceLine, parse_m73
from printers.host.settings import Progress, SenderState
from printers.protocol import Temperature

__all__ = ["ProgressTracker"]


class ProgressTracker:
    """Accumulates what the progress callback reports, as job lines are acknowledged."""

    def __init__(self, total_lines: int | None, estimated_time: float | None) -> None:
        self.total_lines = total_lines
        self.estimated_time = estimated_time
        self.lines_done = 0
        self.first_line: int | None = None
        self.last: SourceLine | None = None
        self.temperatures: tuple[Temperature, ...] = ()
        self._m73_percent: float | None = None
        self._m73_left: tuple[float, float] | None = None
        self.started = 0.0

    def queued(self, source: SourceLine) -> None:
        """Note a job line about to be sent (to know where the job starts)."""
        if self.first_line is None and source.number is not None:
            self.first_line = source.number

    def acked(self, source: SourceLine, now: float) -> None:
        """Note an acknowledged job line."""
        self.lines_done += 1
        self.last = source
        percent, minutes = parse_m73(source.command)
        if percent is not None:
            self._m73_percent = percent
        if minutes is not None:
            self._m73_left = (minutes * 60.0, now)

    @property
    def resume_line(self) -> int | None:
        """The input line a resumed job should start at."""
        if self.last is not None and self.last.number is not None:
            return self.last.number + 1
        return self.first_line

    def snapshot(
        self, state: SenderState, now: float, resends: int, message: str | None = None
    ) -> Progress:
        """Return the current :class:`Progress`."""
        elapsed = max(now - self.started, 0.0)
        fraction = None
        if self.total_lines:
            fraction = min(self.lines_done / self.total_lines, 1.0)
        percent = self._m73_percent
        if percent is None and fraction is not None:
            percent = 100.0 * fraction
        return Progress(
            state=state,
            lines_done=self.lines_done,
            total_lines=self.total_lines,
            source_line=self.last.number if self.last else None,
            layer=self.last.layer if self.last else None,
            percent=percent,
            elapsed=elapsed,
            eta=self._eta(now, elapsed, percent),
            temperatures=self.temperatures,
            resends=resends,
            message=message,
        )

    def _eta(self, now: float, elapsed: float, percent: float | None) -> float | None:
        if self._m73_left is not None:
            left, at = self._m73_left
            return max(left - (now - at), 0.0)
        if percent is None:
            return None
        done = percent / 100.0
        if self.estimated_time is not None:
            return max(self.estimated_time * (1.0 - done), 0.0)
        if done > 0.01:
            return elapsed * (1.0 - done) / done
        return None
