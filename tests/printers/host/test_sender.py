"""End-to-end streaming through a real pseudo-terminal with pyserial into the simulator."""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from printers import (
    FirmwareError,
    FlowMode,
    JobStatus,
    PortBusy,
    PortNotFound,
    PrinterDisconnected,
    PrinterReset,
    Progress,
    Sender,
    SenderState,
    SimulatedPrinter,
    stream,
)  # fmt: skip
from printers.host.transport import open_serial
from tests.helpers.printing import FAST, commands, job_log

Start = Callable[..., SimulatedPrinter]

MODES = [FlowMode.WINDOW, FlowMode.PING_PONG]
#: Lost oks have their own tests (test_lost_ok.py).
FAULTS = {
    "none": "",
    "corrupt": "corrupt=0.02,seed=11",
    "resend": "resend=0.02,seed=13",
}


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
@pytest.mark.parametrize("fault", list(FAULTS), ids=str)
def test_job_arrives_whole(simulator: Start, gcode: list[str], mode: FlowMode, fault: str) -> None:
    """Every command runs once, in order, whatever the link does to the lines."""
    printer = simulator(FAULTS[fault])
    settings = dataclasses.replace(FAST, flow=mode)
    result = stream(gcode, printer.port, settings=settings)
    assert result.status is JobStatus.COMPLETED
    assert job_log(printer.executed) == commands(gcode)
    assert result.lines == len(commands(gcode))
    if fault in ("corrupt", "resend"):
        assert result.resends > 0


def test_window_never_exceeds_buffer(simulator: Start, gcode: list[str]) -> None:
    """A window of rx_buffer - 1 bytes never overruns the firmware's receive ring."""
    printer = simulator(baud=250_000)
    stream(gcode[:800], printer.port, settings=FAST)
    assert printer._firmware.overrun_bytes == 0
    assert job_log(printer.executed) == commands(gcode[:800])


def test_polls_m105_without_autoreport(simulator: Start, gcode: list[str]) -> None:
    printer = simulator(autoreport_temp=False)
    seen: list[Progress] = []
    settings = dataclasses.replace(FAST, temp_interval=0.05, progress_interval=0.0)
    stream(gcode[:400], printer.port, settings=settings, on_progress=seen.append)
    assert "M105" in printer.executed and "M155 S0.05" not in printer.executed
    assert any(p.temperatures for p in seen)


def test_progress_reports_layers_and_eta(simulator: Start, gcode: list[str]) -> None:
    printer = simulator()
    seen: list[Progress] = []
    settings = dataclasses.replace(FAST, progress_interval=0.0)
    total = len(commands(gcode))
    stream(gcode, printer.port, settings=settings, on_progress=seen.append,
           total_lines=total, estimated_time=1200.0)  # fmt: skip
    last = seen[-1]
    assert last.lines_done == total and last.layer == 29
    assert any(p.eta is not None for p in seen)
    assert [p.layer for p in seen if p.layer is not None] == sorted(
        p.layer for p in seen if p.layer is not None
    )


@pytest.mark.parametrize(
    ("faults", "error", "words"),
    [
        ("reset-at=700", PrinterReset, "restarted"),
        ("thermal-at=900", FirmwareError, "Thermal Runaway"),
    ],
)
def test_firmware_failure_stops_cleanly(
    simulator: Start, gcode: list[str], faults: str, error: type[Exception], words: str
) -> None:
    printer = simulator(faults)
    with pytest.raises(error, match=words) as info:
        stream(gcode, printer.port, settings=FAST)
    message = str(info.value)
    assert "last acknowledged: input line" in message
    acked = info.value.last_acked  # type: ignore[attr-defined]
    assert acked is not None and acked.source_line is not None
    # The named line really is the last one the printer ran before the failure.
    ran = job_log(printer.executed)
    assert acked.command in ran
    assert gcode[acked.source_line - 1].split(";")[0].strip() == acked.command


def test_missing_port() -> None:
    with pytest.raises(PortNotFound, match="/dev/ttyNOPE0 not found"):
        stream(["G28"], "/dev/ttyNOPE0")


def test_busy_port(simulator: Start) -> None:
    printer = simulator()
    holder = open_serial(printer.port, 115200)
    try:
        with pytest.raises(PortBusy, match="busy"):
            stream(["G28"], printer.port)
    finally:
        holder.close()


def test_disconnect_then_resume(simulator: Start, gcode: list[str], tmp_path: Path) -> None:
    """A pulled cable names the resume line; resuming from it completes the job."""
    link = str(tmp_path / "ttySIM")
    printer = simulator("disconnect-at=1500", link=link)
    with pytest.raises(PrinterDisconnected) as info:
        stream(gcode, printer.port, settings=FAST)
    resume_line = info.value.resume_line
    assert resume_line is not None and resume_line > 1000
    first_part = len(printer.executed)
    result = stream(gcode, printer.port, settings=FAST, resume_from=resume_line)
    assert result.status is JobStatus.COMPLETED
    resumed = job_log(printer.executed[first_part:])
    rest = commands(gcode[resume_line - 1 :])
    assert resumed[-len(rest) :] == rest
    preamble = resumed[: -len(rest)]
    assert "M190 S60" in preamble and "M109 S200" in preamble and "G28 X Y" in preamble
    assert any(c.startswith("G92 E") for c in preamble)


def test_pause_resume_and_cancel(simulator: Start, gcode: list[str]) -> None:
    """Pause parks the head at the firmware's position; resume goes back; cancel is safe."""
    printer = simulator()
    transport = open_serial(printer.port, 115200)
    states: list[SenderState] = []
    sender = Sender(transport, dataclasses.replace(FAST, progress_interval=0.0),
                    on_progress=lambda p: on_progress(p))  # fmt: skip
    paused = threading.Event()

    def on_progress(progress: Progress) -> None:
        states.append(progress.state)
        if progress.lines_done >= 500 and not paused.is_set():
            paused.set()
            sender.pause()
        if progress.state is SenderState.PAUSED and states.count(SenderState.PAUSED) == 1:
            sender.resume()
        if progress.lines_done >= 1500:
            sender.cancel()

    from printers.gcode import source_lines

    try:
        result = sender.run(source_lines(gcode))
    finally:
        transport.close()
    assert result.status is JobStatus.CANCELLED
    ran = printer.executed
    assert ran[ran.index("M400") + 1] == "M114"
    assert ran[-4:] == ["M104 S0", "M140 S0", "M107", "M84"]
    assert SenderState.PAUSED in states
    job = job_log(ran)
    # Parking and unparking lines sit between two consecutive job lines.
    cut = job.index("M400")
    assert job[:cut] == commands(gcode)[:cut]
