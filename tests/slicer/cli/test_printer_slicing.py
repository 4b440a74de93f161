"""``frepslice print MODEL``: sliced while it prints, from the command line, to a real pty."""

from __future__ import annotations

import os
import subprocess
import sys

from printers import SimulatedPrinter
from printers.protocol import strip_comment
from slicer.cli.print_job import open_model
from tests.helpers.paths import REPOSITORY
from tests.helpers.printing import job_log, sim_settings

ENV = {**os.environ, "PYTHONPATH": str(REPOSITORY)}
SETS = ["layer_height=0.4", "first_layer_height=0.4", "perimeters=1", "infill_density=0.1",
        "thumbnails=''", "skirt_loops=0", "top_layers=1", "bottom_layers=1"]


def _frepslice(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "slicer", *args], capture_output=True,
                          text=True, env=ENV, timeout=120)


def _set_args() -> list[str]:
    return [word for item in SETS for word in ("--set", item)]


def test_print_a_model_from_the_command_line():
    printer = SimulatedPrinter(sim_settings()).start()
    try:
        done = _frepslice("print", "gallery:csg", "-p", "prusa-mk3s", "--port", printer.port,
                          "--baud", "1000000", *_set_args())
        assert done.returncode == 0, done.stderr
        assert "Traceback" not in done.stderr and "printed" in done.stderr
        # The same slice, made here, is what the printer ran: every command once, in order.
        expected = [c for c in (strip_comment(line) for line in
                                open_model("gallery:csg", "prusa-mk3s", SETS).lines) if c]
        assert job_log(printer.executed) == job_log(expected)
    finally:
        printer.stop()


def test_a_model_that_does_not_fit_fails_before_the_port_is_opened():
    done = _frepslice("print", "gallery:day-and-night", "-p", "ender3-v2", "--port",
                      "/dev/ttyNOPE9", "--set", "thumbnails=''")
    assert done.returncode == 1
    assert "Traceback" not in done.stderr
    assert "does not fit the bed" in done.stderr and "ttyNOPE9" not in done.stderr
