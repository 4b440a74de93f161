"""A sliced model streamed to the simulated printer over a real pty arrives whole."""

from __future__ import annotations

import pytest

from printers import JobStatus, SimulatedPrinter, stream
from printers.protocol import strip_comment
from slicer.print_job import open_model
from tests.printers.conftest import FAST, job_log, sim_settings


def _commands(lines: list[str]) -> list[str]:
    return [c for c in (strip_comment(line) for line in lines) if c]


@pytest.mark.parametrize("sets", [
    [],
    ["arc_fitting=true", "retraction.firmware=true"],  # G2/G3 and G10/G11 on the wire
])
def test_sliced_gallery_model_arrives_whole(sets):
    job = open_model("gallery:torus", "prusa-mk3s",
                     ["layer_height=0.4", "first_layer_height=0.4", "thumbnails=''", *sets])
    lines = list(job.lines)
    assert any(line.startswith(";LAYER:") for line in lines)
    if sets:
        assert any(c.startswith(("G2 ", "G3 ")) for c in _commands(lines))
        assert any(c.startswith("G10") for c in _commands(lines))
    body = lines[:_end_of_layers(lines)]  # the end script parks the head elsewhere
    printer = SimulatedPrinter(sim_settings()).start()
    try:
        result = stream(body, printer.port, settings=FAST)
        assert result.status is JobStatus.COMPLETED
        assert job_log(printer.executed) == job_log(_commands(body))
        # The firmware followed every move, arcs included, to the last point.
        last = next(c for c in reversed(_commands(body)) if c.startswith(("G1 X", "G2", "G3")))
        x = float(last.split("X")[1].split()[0])
        y = float(last.split("Y")[1].split()[0])
        assert printer._firmware.position[:2] == pytest.approx([x, y], abs=1e-3)
    finally:
        printer.stop()


def _end_of_layers(lines: list[str]) -> int:
    return next(i for i, line in enumerate(lines) if line.startswith("M73 P100"))


def test_start_gcode_flows_while_the_model_is_sliced(monkeypatch):
    import threading

    from slicer import print_job

    release = threading.Event()
    real = print_job.slice_model

    def slow(*args, **kwargs):
        assert release.wait(timeout=30)  # cannot finish until the start block was taken
        return real(*args, **kwargs)

    monkeypatch.setattr(print_job, "slice_model", slow)
    job = open_model("gallery:sphere", "prusa-mk3s", ["thumbnails=''"])
    it = iter(job.lines)
    first = [next(it) for _ in range(5)]
    assert first[0].startswith("M862.3")  # the MK3S start script, sent before the slice
    release.set()
    rest = list(it)
    assert any(line.startswith(";LAYER:99") for line in rest)
    assert rest[-1].startswith("; estimated printing time")
