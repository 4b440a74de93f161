"""A sliced model streamed to the simulated printer over a real pty arrives whole."""

from __future__ import annotations

import pytest

from printers import JobStatus, SimulatedPrinter, stream
from printers.protocol import strip_comment
from slicer.errors import SlicingError
from slicer.print_job import open_model
from tests.printers.conftest import FAST, job_log, sim_settings


def _commands(lines: list[str]) -> list[str]:
    return [c for c in (strip_comment(line) for line in lines) if c]


@pytest.mark.parametrize("sets", [
    [],
    ["arc_fitting=true", "retraction.firmware=true"],  # G2/G3 and G10/G11 on the wire
])
def test_sliced_gallery_model_arrives_whole(sets):
    """The job is not materialised: the host pulls lines while layers are still sampled."""
    job = open_model("gallery:torus", "prusa-mk3s",
                     ["layer_height=0.4", "first_layer_height=0.4", "thumbnails=''", *sets])
    taken: list[str] = []

    def tee():
        for line in job.lines:
            taken.append(line)
            yield line

    printer = SimulatedPrinter(sim_settings()).start()
    try:
        result = stream(tee(), printer.port, settings=FAST)
        assert result.status is JobStatus.COMPLETED
        assert taken[-1].startswith("; estimated printing time")
        assert sum(1 for line in taken if line.startswith(";LAYER:")) == 25
        commands = _commands(taken)
        if sets:
            assert any(c.startswith(("G2 ", "G3 ")) for c in commands)
            assert any(c.startswith("G10") for c in commands)
        assert job_log(printer.executed) == job_log(commands)
        # The firmware followed every move, arcs included, to the last point (the park).
        last = next(c for c in reversed(commands) if c.startswith(("G1 X", "G2", "G3")))
        x = float(last.split("X")[1].split()[0])
        y = float(last.split("Y")[1].split()[0])
        assert printer._firmware.position[:2] == pytest.approx([x, y], abs=1e-3)
    finally:
        printer.stop()


def test_start_gcode_comes_first_and_layers_follow():
    job = open_model("gallery:sphere", "prusa-mk3s", ["thumbnails=''"])
    lines = list(job.lines)
    assert lines[0].startswith("M862.3")  # the MK3S start script, before any layer
    assert any(line.startswith(";LAYER:99") for line in lines)
    assert lines[-1].startswith("; estimated printing time")


def test_printing_starts_before_slicing_ends():
    """Layer 0's moves are handed over when only the layers its top skins need are sampled."""
    sampled: list[int] = []
    job = open_model("gallery:sphere", "prusa-mk3s", ["thumbnails=''", "top_layers=4"],
                     progress=lambda stage, done, total: sampled.append(done))
    it = iter(job.lines)
    for line in it:
        if line == ";LAYER:1":
            break
    # Layer 1 is planned only once layers 2..5 are known: 6 of 100 sampled.
    assert max(sampled) == 6
    assert sum(1 for line in it if line.startswith(";LAYER:")) == 98
    assert max(sampled) == 100


def test_support_needs_every_layer_first():
    sampled: list[int] = []
    job = open_model("gallery:sphere", "prusa-mk3s",
                     ["thumbnails=''", "support_material=everywhere"],
                     progress=lambda stage, done, total: sampled.append(done))
    for line in job.lines:
        if line == ";LAYER:0":
            break
    assert max(sampled) == 100


def test_a_model_too_big_fails_before_any_layer_is_sampled():
    sampled: list[int] = []
    with pytest.raises(SlicingError, match="does not fit the bed"):
        open_model("gallery:day-and-night", "ender3-v2", ["thumbnails=''"],
                   progress=lambda stage, done, total: sampled.append(done))
    assert sampled == []
