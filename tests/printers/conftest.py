"""Fixtures of the printer tests: a realistic G-code file and simulator factories."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from printers import SimulatedPrinter
from tests.helpers.printing import make_gcode, sim_settings


@pytest.fixture(scope="session")
def gcode() -> list[str]:
    """A 3,000-move job (about 3,030 lines)."""
    return make_gcode()


@pytest.fixture
def gcode_file(tmp_path: Path, gcode: list[str]) -> Path:
    """The job written to a file."""
    path = tmp_path / "part.gcode"
    path.write_text("\n".join(gcode) + "\n", encoding="ascii")
    return path


@pytest.fixture
def simulator() -> Iterator[Callable[..., SimulatedPrinter]]:
    """Start simulators with :func:`sim_settings` arguments; all are stopped afterwards."""
    started: list[SimulatedPrinter] = []

    def start(faults: str = "", link: str | None = None, **kwargs: object) -> SimulatedPrinter:
        printer = SimulatedPrinter(sim_settings(faults, **kwargs), link=link)  # type: ignore[arg-type]
        started.append(printer.start())
        return printer

    yield start
    for printer in started:
        printer.stop()
