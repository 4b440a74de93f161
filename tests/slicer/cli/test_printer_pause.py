"""Ctrl-C on ``print`` as a user presses it: a real terminal (pty), SIGINT, typed commands."""

from __future__ import annotations

import os
import pty
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from printers import SimulatedPrinter
from tests.helpers.printing import commands, make_gcode, sim_settings


class Terminal:
    """The child's controlling terminal: everything it prints is collected."""

    def __init__(self, args: list[str]) -> None:
        self.master, slave = pty.openpty()
        self.proc = subprocess.Popen(args, stdin=slave, stdout=slave, stderr=slave,
                                     start_new_session=True)
        os.close(slave)
        self.text = ""
        self.changed = threading.Condition()
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        while True:
            try:
                data = os.read(self.master, 4096)
            except OSError:
                return
            if not data:
                return
            with self.changed:
                self.text += data.decode(errors="replace")
                self.changed.notify_all()

    def expect(self, needle: str, timeout: float = 30.0) -> None:
        with self.changed:
            assert self.changed.wait_for(lambda: needle in self.text, timeout), self.text[-2000:]

    def type(self, line: str) -> None:
        os.write(self.master, (line + "\n").encode())


def _wait(predicate, timeout: float = 30.0) -> None:  # type: ignore[no-untyped-def]
    # The simulator has no event for "n commands run"; poll it briefly.
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end
        time.sleep(0.01)


def _is_subsequence(needles: list[str], hay: list[str]) -> bool:
    it = iter(hay)
    return all(any(h == n for h in it) for n in needles)


def _start(tmp_path: Path) -> tuple[SimulatedPrinter, Path, list[str]]:
    lines = make_gcode(layers=20, moves_per_layer=100)
    path = tmp_path / "job.gcode"
    path.write_text("\n".join(lines) + "\n")
    printer = SimulatedPrinter(sim_settings(baud=115200)).start()
    return printer, path, commands(lines)


def test_ctrl_c_pauses_and_resume_finishes_the_job(tmp_path):
    printer, path, cmds = _start(tmp_path)
    try:
        term = Terminal([sys.executable, "-m", "slicer", "print", str(path),
                         "--port", printer.port])
        _wait(lambda: len(printer.executed) > 400)
        term.proc.send_signal(signal.SIGINT)
        term.expect("pausing")
        _wait(lambda: "M114" in printer.executed)  # the firmware's position is read
        term.type("resume")
        assert term.proc.wait(timeout=120) == 0
        # Every command of the file ran, in order, around the park and restore moves.
        assert _is_subsequence(cmds, printer.executed)
    finally:
        printer.stop()


def test_second_ctrl_c_cancels_safely(tmp_path):
    printer, path, cmds = _start(tmp_path)
    try:
        term = Terminal([sys.executable, "-m", "slicer", "print", str(path),
                         "--port", printer.port])
        _wait(lambda: len(printer.executed) > 400)
        term.proc.send_signal(signal.SIGINT)
        term.expect("pausing")
        term.proc.send_signal(signal.SIGINT)
        assert term.proc.wait(timeout=60) != 0
        term.expect("cancelled")
        # After the pause read the position (unless the second Ctrl-C came first), heaters
        # and motors were turned off.
        ran = printer.executed
        # The job's end code holds the same shutdown lines: the last job line before them
        # is the one that is not one of them.
        shutdown = ("M104 S0", "M140 S0", "M84")
        start = ran.index("M114") if "M114" in ran else max(
            i for i, c in enumerate(ran) if c in cmds and c not in shutdown) + 1
        tail = ran[start:]
        assert all(c in tail for c in shutdown), tail
        assert len([c for c in printer.executed if c in cmds]) < len(cmds)
    finally:
        printer.stop()
