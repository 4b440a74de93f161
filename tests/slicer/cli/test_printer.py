"""The ``print`` and ``simulate`` subcommands, run as ``python -m slicer`` subprocesses."""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from printers.host.job import PrintJob
from slicer.cli.printer import add_commands
from tests.helpers.paths import REPOSITORY
from tests.helpers.printing import commands, job_log, make_gcode

ENV = {**os.environ, "PYTHONPATH": str(REPOSITORY)}


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "slicer", *args], capture_output=True,
                          text=True, env=ENV, timeout=60)  # fmt: skip


@pytest.fixture
def simulate(tmp_path: Path) -> Iterator[tuple[str, Path]]:
    """A ``simulate`` subprocess with a stable symlink; yields (port, command log)."""
    link, log = tmp_path / "ttySIM", tmp_path / "sim.log"
    process = subprocess.Popen(
        [sys.executable, "-m", "slicer", "simulate", "--baud", "1000000", "--time-scale",
         "500", "--faults", "disconnect-at=400", "--link", str(link), "--log", str(log)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
    )  # fmt: skip
    assert process.stdout is not None
    port = process.stdout.readline().strip()
    try:
        yield port, log
    finally:
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=10)
        assert process.returncode == 0, err
        assert "simulator stopped" in err


def test_simulate_print_disconnect_and_resume(simulate: tuple[str, Path], tmp_path: Path) -> None:
    port, log = simulate
    gcode = make_gcode(layers=8, moves_per_layer=100)
    path = tmp_path / "part.gcode"
    path.write_text("\n".join(gcode) + "\n", encoding="ascii")

    first = run("print", str(path), "--port", port)
    assert first.returncode == 1
    message = first.stderr.strip().splitlines()[-1]
    assert "Traceback" not in first.stderr
    assert "lost connection" in message and "last acknowledged: input line" in message
    hint = message.split("resume with: ", 1)[1]
    assert hint.startswith(f"frepslice print {path} --port {port} --resume-from ")
    line = int(hint.rsplit(" ", 1)[1])
    before = len(log.read_text().splitlines())

    second = run(*hint.split()[1:])
    assert second.returncode == 0, second.stderr
    resumed = job_log(log.read_text().splitlines()[before:])
    rest = commands(gcode[line - 1 :])
    assert resumed[-len(rest) :] == rest


@pytest.mark.parametrize(
    ("args", "words", "status"),
    [
        (["print", "missing.gcode", "--port", "/dev/null"], "cannot read missing.gcode", 1),
        (["print", "model.hf", "--port", "/dev/null"], "model.hf: no such model file", 1),
        (["simulate", "--faults", "explode=1"], "fault spec item 'explode=1'", 2),
    ],
)
def test_user_errors_are_one_line(args: list[str], words: str, status: int) -> None:
    result = run(*args)
    assert result.returncode == status
    assert words in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_missing_port(tmp_path: Path) -> None:
    path = tmp_path / "a.gcode"
    path.write_text("G28\n", encoding="ascii")
    result = run("print", str(path), "--port", "/dev/ttyNOPE9")
    assert result.returncode == 1
    assert result.stderr.strip() == (
        "frepslice print: error: port /dev/ttyNOPE9 not found "
        "(is the printer plugged in and powered?)"
    )


def test_add_commands_passes_profile_and_sets() -> None:
    """Models go to open_model with the profile and --set items."""
    calls: list[tuple[str, str | None, list[str]]] = []

    def open_model(path: str, profile: str | None, sets: list[str]) -> PrintJob:
        calls.append((path, profile, sets))
        return PrintJob(lines=iter(["G28"]), name=path)

    parser = argparse.ArgumentParser(prog="frepslice")
    add_commands(parser.add_subparsers(dest="command"), open_model=open_model)
    args = parser.parse_args(["print", "cube.hf", "-p", "pla", "--set", "a=1", "--set",
                              "b=2", "--port", "/dev/ttyNOPE8"])  # fmt: skip
    assert args.func(args) == 1  # the port does not exist
    assert calls == [("cube.hf", "pla", ["a=1", "b=2"])]
