"""A sliced model streamed to the simulated printer over a real pty arrives whole."""

from __future__ import annotations

import pytest

from printers import JobStatus, PrinterDisconnected, SimulatedPrinter, stream
from printers.protocol import strip_comment
from slicer.cli.print_job import open_model
from slicer.errors import SlicingError
from tests.helpers.printing import FAST, job_log, sim_settings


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


#: A small gallery model: few lines, so every fault kind can be tried on a real slice.
SMALL = ["layer_height=0.4", "first_layer_height=0.4", "perimeters=1", "infill_density=0.1",
         "thumbnails=''", "skirt_loops=0", "top_layers=1", "bottom_layers=1"]


def _lazy(spec: str, taken: list[str]):
    for line in open_model(spec, "prusa-mk3s", SMALL).lines:
        taken.append(line)
        yield line


@pytest.mark.parametrize("faults", ["corrupt=0.02,seed=3", "drop-ok=0.004,seed=4",
                                    "resend=0.02,seed=5"])
def test_sliced_model_arrives_whole_under_faults(faults):
    printer = SimulatedPrinter(sim_settings(faults)).start()
    taken: list[str] = []
    try:
        result = stream(_lazy("gallery:csg", taken), printer.port, settings=FAST)
        assert result.status is JobStatus.COMPLETED
        assert taken[-1].startswith("; estimated printing time")
        assert job_log(printer.executed) == job_log(_commands(taken))
        if not faults.startswith("drop-ok"):
            assert result.resends > 0
    finally:
        printer.stop()


def test_sliced_model_resumes_after_a_disconnect(tmp_path):
    """The cable drops mid-print; slicing again and resuming at the named line finishes it."""
    printer = SimulatedPrinter(sim_settings("disconnect-at=2500"), link=str(tmp_path / "tty"))
    printer.start()
    first: list[str] = []
    try:
        with pytest.raises(PrinterDisconnected) as info:
            stream(_lazy("gallery:csg", first), printer.port, settings=FAST)
        line = info.value.resume_line
        assert line is not None and line > 1000  # a line of the file, comments counted
        done = len(printer.executed)
        again: list[str] = []
        result = stream(_lazy("gallery:csg", again), printer.port, settings=FAST,
                        resume_from=line)
        assert result.status is JobStatus.COMPLETED
        rest = _commands(again[line - 1:])
        resumed = job_log(printer.executed[done:])
        assert resumed[-len(rest):] == job_log(rest)
        preamble = resumed[:-len(rest)]
        assert "G28 X Y" in preamble and any(c.startswith("M109") for c in preamble), preamble
    finally:
        printer.stop()


def test_sliced_model_with_support_streams_whole():
    """Support is made by forked processes while the host thread pulls the lines."""
    import multiprocessing as mp

    taken: list[str] = []

    def lazy():
        for line in open_model("gallery:csg", "prusa-mk3s",
                               [*SMALL, "support_material=everywhere"]).lines:
            taken.append(line)
            yield line

    printer = SimulatedPrinter(sim_settings()).start()
    try:
        result = stream(lazy(), printer.port, settings=FAST)
        assert result.status is JobStatus.COMPLETED
        assert any(line.startswith(";TYPE:Support") for line in taken)
        assert job_log(printer.executed) == job_log(_commands(taken))
    finally:
        printer.stop()
    assert not [p for p in mp.active_children() if p.is_alive()]
