"""Lost oks: ADVANCED_OK resynchronisation, the early M105 probe, and the host's move model."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from printers import FlowMode, JobStatus, MachineSettings, SimulatedPrinter, StreamSettings, stream
from printers.gcode import MachineState, SourceLine
from printers.host.deadlines import MoveModel, move_time
from printers.host.flow import Sent, Tag, Window
from printers.protocol import format_line
from printers.sim.faults import FaultInjector, FaultSpec
from printers.sim.firmware import Firmware, FirmwareSettings
from tests.helpers.printing import commands, job_log, make_gcode

Start = Callable[..., SimulatedPrinter]

#: A full timeout would be counted, not waited for: it is long next to the early probe.
PATIENT = StreamSettings(ok_timeout=5.0, ok_probe=0.05, rx_timeout=10.0, connect_timeout=2.0)
MODES = [FlowMode.WINDOW, FlowMode.PING_PONG]


def wire(n: int, command: str) -> bytes:
    return (format_line(n, command) + "\n").encode()


def sent(n: int, command: str = "G1 X1", tag: Tag = Tag.JOB) -> Sent:
    return Sent(n, wire(n, command), SourceLine(command, n), tag)


# -- the simulator's ADVANCED_OK -------------------------------------------------------
def firmware(**overrides: object) -> Firmware:
    machine = MachineSettings(instant_moves=True)
    config = FirmwareSettings(advanced_ok=True, reset_on_connect=False, machine=machine,
                              **overrides)  # type: ignore[arg-type]  # fmt: skip
    board = Firmware(config, FaultInjector(FaultSpec()), lambda command: None, 0.0)
    board.outbox.clear()  # the boot banner
    return board


def test_advanced_ok_names_the_acknowledged_line() -> None:
    """As Marlin's ok_to_send(): N of the command at the read index, B counting it."""
    board = firmware()
    board.receive(wire(0, "M110 N0") + wire(1, "G90") + wire(2, "G1 X1 F600") + b"G91\n", 0.0)
    board.advance(0.0)
    oks = [line for line in board.outbox if line.startswith("ok")]
    # Four commands were queued at once; each ok frees one slot. The last had no N.
    assert [ok.split()[1] for ok in oks[:3]] == ["N0", "N1", "N2"]
    assert [ok.split()[-1] for ok in oks] == ["B0", "B1", "B2", "B3"]
    assert oks[3].startswith("ok P")


def test_ok_after_resend_is_plain() -> None:
    """Marlin's flush_and_request_resend() prints a bare ok even with ADVANCED_OK."""
    board = firmware()
    board.receive(wire(0, "M110 N0") + b"N1 G90*0\n", 0.0)
    board.advance(0.0)
    out = list(board.outbox)
    at = out.index("Resend: 1")
    assert out[at - 1 : at + 2] == ["Error:checksum mismatch, Last Line: 0", "Resend: 1", "ok"]
    assert "ok N0 P15 B3" in out  # the hello still gets its own ok


# -- window bookkeeping ----------------------------------------------------------------
@settings(max_examples=60, derandomize=True)
@given(st.integers(0, 20), st.integers(1, 12), st.integers(-2, 40))
def test_ack_through_retires_the_prefix(first: int, count: int, number: int) -> None:
    window = Window()
    for n in range(first, first + count):
        window.push(sent(n))
    done = window.ack_through(number)
    assert [s.number for s in done] == list(range(first, min(number, first + count - 1) + 1))
    assert window.bytes == sum(len(s.wire) for s in window)
    assert all(s.number > number for s in window)


def test_temperature_ok_without_m105_in_flight_retires_nothing() -> None:
    window = Window()
    window.push(sent(5))
    assert window.ack_through_m105() == []
    window.push(sent(6, "M105", Tag.PROBE))
    window.push(sent(7))
    assert [s.number for s in window.ack_through_m105()] == [5, 6]


LONG = "G1 X100.123 Y100.456 E1.23456 F2400"  # 43 bytes on the wire as line 10


@pytest.mark.parametrize(
    ("commands_", "budget", "fits"),
    [
        ([LONG, LONG], 127, True),  # 86 - 43 + 16 = 59
        (["G90"], 127, True),  # ping-pong: the probe is all the buffer may hold
        ([LONG, LONG, "G1 X10.5 Y2.5 F3000"], 127, True),  # 113 - 43 + 16 = 86
        (["G90", LONG, LONG, "G1 X10.5 Y2.5 F3000"], 127, False),  # 124 - 11 + 16 = 129
        (["G90", LONG, LONG], 100, False),  # 97 - 11 + 16 = 102
    ],
)
def test_probe_borrows_only_the_oldest_line(commands_: list[str], budget: int, fits: bool) -> None:
    window = Window()
    for command in commands_:
        window.push(sent(10, command))
    head = len(wire(10, commands_[0]))
    assert window.fits_past_head(16, budget) is (window.bytes - head + 16 <= budget) is fits


# -- the host's move model -------------------------------------------------------------
@pytest.mark.parametrize(
    ("start", "command", "seconds"),
    [
        ("G1 X0 Y0 F6000", "G1 X100 F6000", 100 / 100 + 100 / 500),
        ("G1 X0 Y0 F600", "G1 X0.1 F600", 2 * math.sqrt(0.1 / 500)),  # never reaches F
        ("G1 X10 Y0 F600", "G2 X10 Y0 I-10 J0 F600", 2 * math.pi * 10 / 10 + 10 / 500),
        ("G1 X10 Y0 F600", "G3 X-10 Y0 R10 F600", math.pi * 10 / 10 + 10 / 500),
        ("G1 X0 Y0 F600", "M104 S200", 0.0),
    ],
)
def test_move_time(start: str, command: str, seconds: float) -> None:
    before = MachineState().advance(start)
    assert move_time(before, before.advance(command), command) == pytest.approx(seconds)


def test_holds_of_moves_and_syncing_commands() -> None:
    model = MoveModel(unknown=7.0)
    holds = [model.admit(c) for c in ("G1 X100 F6000", "G1 X0 F6000", "G4 P500", "G28", "M104")]
    assert holds[0] == 0.0  # nothing planned ahead of it
    assert holds[1] == pytest.approx(1.2)  # waits at most for the block ahead
    assert holds[2] == pytest.approx(2 * 1.2 + 0.5)  # the planner drains, then the dwell
    assert holds[3:] == [7.0, 0.0]


# -- through the pseudo-terminal -------------------------------------------------------
@pytest.fixture(scope="module")
def short_job() -> list[str]:
    """Heat, home, then short moves only, so the host expects every ok promptly.

    The simulated machine runs 200 times faster than the host's move model assumes; the
    G92 skips the long first travel from home, which would rightly make the host wait
    seconds before suspecting a lost ok.
    """
    job = make_gcode(layers=6, moves_per_layer=100, seed=3)
    home = job.index("G28")
    return [*job[: home + 1], "G92 X100 Y100", *job[home + 1 :]]


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
@pytest.mark.parametrize("advanced", [False, True], ids=["plain-ok", "advanced-ok"])
def test_dropped_oks_cost_no_timeout(
    simulator: Start, short_job: list[str], mode: FlowMode, advanced: bool
) -> None:
    """Every command runs once; no lost ok waits for the ok timeout."""
    printer = simulator("drop-ok=0.015,seed=21", advanced_ok=advanced)
    result = stream(short_job, printer.port, settings=dataclasses.replace(PATIENT, flow=mode))
    assert result.status is JobStatus.COMPLETED
    assert job_log(printer.executed) == commands(short_job)
    assert printer.dropped_oks >= 5
    assert result.timeouts == 0
    if advanced and mode is FlowMode.WINDOW:
        # The next ok N.. makes good the lost one; only a lost ok with nothing after it
        # (the hello, the last line) needs a probe.
        assert result.recovered_oks > 0
        assert result.probes <= 2
    else:
        # Ping-pong stops at every lost ok; plain oks cannot say which line they are for.
        assert result.probes > 0 and result.recovered_oks == 0


def test_without_early_probe_each_stall_is_a_timeout(simulator: Start, short_job: list[str]) -> None:
    """The old path, for comparison: in ping-pong every lost ok is one full timeout."""
    printer = simulator("drop-ok=0.015,seed=21")
    quick = StreamSettings(flow=FlowMode.PING_PONG, ok_timeout=0.1, ok_probe=None,
                           rx_timeout=10.0, connect_timeout=2.0)  # fmt: skip
    result = stream(short_job[:300], printer.port, settings=quick)
    assert job_log(printer.executed) == commands(short_job[:300])
    assert result.probes == 0
    assert result.timeouts == printer.dropped_oks > 0


def test_probe_replies_lost_too(simulator: Start, short_job: list[str]) -> None:
    """Lost replies to the probes themselves still end with the whole job."""
    printer = simulator("drop-ok=0.08,seed=5")
    quick = dataclasses.replace(PATIENT, flow=FlowMode.PING_PONG, ok_timeout=0.2)
    result = stream(short_job[:160], printer.port, settings=quick)
    assert result.status is JobStatus.COMPLETED
    assert job_log(printer.executed) == commands(short_job[:160])


def test_false_probes_are_harmless(simulator: Start) -> None:
    """Moves slower than the host thinks draw probes; nothing overflows or runs twice."""
    job = ["G90", "M82", "G92 E0"] + [f"G1 X{0.3 * i:.1f} F6000" for i in range(1, 26)]
    slow = MachineSettings(max_feedrate=3.0, planner_blocks=4)
    printer = simulator(machine=slow)
    eager = dataclasses.replace(PATIENT, ok_probe=0.01)
    result = stream(job, printer.port, settings=eager)
    assert result.probes > 0 and result.timeouts == 0
    assert printer._firmware.overrun_bytes == 0
    assert job_log(printer.executed) == commands(job)
