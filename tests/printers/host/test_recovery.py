"""Resend requests: rewinds, ignored repeats, and the two ways to give up."""

from __future__ import annotations

import pytest

from printers.gcode import SourceLine
from printers.host.errors import ResendLimitExceeded, ResendWindowExceeded
from printers.host.flow import History, Sent, Tag, Window
from printers.host.recovery import Recovery
from printers.protocol import format_line


def sent(n: int) -> Sent:
    return Sent(n, (format_line(n, "G1 X1") + "\n").encode(), SourceLine("G1 X1", n), Tag.JOB)


def setup(numbers: range, in_flight: range) -> tuple[History, Window]:
    history, window = History(64), Window()
    for n in numbers:
        history.add(sent(n))
    for n in in_flight:
        window.push(sent(n))
    return history, window


def test_rewind_then_ignore_repeats_from_lines_in_flight() -> None:
    history, window = setup(range(1, 11), range(5, 11))
    recovery = Recovery(max_resends=10)
    assert recovery.request(7, 11, history, window) == 7
    assert [s.number for s in window] == [5, 6]
    # Lines 8, 9 and 10 were in flight behind 7: each asks for 7 again.
    assert [recovery.request(7, 11, history, window) for _ in range(3)] == [None, None, None]
    # A fourth request is new: the re-sent copy was damaged as well.
    assert recovery.request(7, 11, history, window) == 7


@pytest.mark.parametrize(("line", "why"), [(11, "not sent yet"), (12, "beyond"), (0, "old")])
def test_requests_that_need_nothing(line: int, why: str) -> None:
    history, window = setup(range(1, 11), range(8, 11))
    recovery = Recovery(max_resends=10)
    recovery.renumbered = 1
    assert recovery.request(line, 11, history, window) is None, why


def test_request_beyond_target_ends_recovery() -> None:
    history, window = setup(range(1, 11), range(9, 11))
    recovery = Recovery(max_resends=10)
    recovery.request(9, 11, history, window)
    assert recovery.target == 9
    assert recovery.request(11, 11, history, window) is None
    assert recovery.target is None


def test_line_gone_from_history() -> None:
    history, window = setup(range(100, 164), range(160, 164))
    with pytest.raises(ResendWindowExceeded, match="line 50, which has left the resend history"):
        Recovery(max_resends=10).request(50, 164, history, window)


def test_limit_of_requests_in_a_row() -> None:
    history, window = setup(range(1, 11), range(10, 11))
    recovery = Recovery(max_resends=3)
    for _ in range(3):
        assert recovery.request(10, 11, history, window) == 10
    with pytest.raises(ResendLimitExceeded, match="line 10 3 times in a row"):
        recovery.request(10, 11, history, window)
