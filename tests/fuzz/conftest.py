"""The fuzz figures at the end of the test report."""

from __future__ import annotations

import pytest

from tests.fuzz.figures import FIGURES, table


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Print runs per kind: clean errors, successes, tracebacks, hangs, memory overruns."""
    if FIGURES:
        terminalreporter.section("fuzz figures")
        for line in table():
            terminalreporter.write_line(line)
