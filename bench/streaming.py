"""Throughput of the serial host against the simulated printer, and the cost of lost oks.

Run by hand: ``python bench/streaming.py [--lines N] [--faults SPEC] [--drop-lines N]``.
Each run streams the same G-code through a real pseudo-terminal (pyserial on the host side)
into the simulated Marlin, whose link is paced at the baud rate (10 bits per byte, both
directions) with a 128-byte receive ring and a 4-slot command queue. The simulated planner
is made instantaneous, so only the serial link and the host limit the rate. Throughput is
the host-to-printer bytes (line numbers and checksums included) per second, as a fraction
of the link capacity baud / 10.

The second table streams a shorter job at 115200 baud with oks dropped (``--faults``,
default 1 %), in window and ping-pong mode, with the simulated firmware's ADVANCED_OK off
and on. "before" is the host without its lost-ok handling (``ok_probe=None``,
``advanced_ok=False``: every stall waits the 10 s ``ok_timeout``), "after" the defaults;
both run here, next to a fault-free run of the same job. Seconds lost per dropped ok is
(elapsed - fault-free elapsed) / oks dropped by the simulator.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from printers import (  # noqa: E402
    FaultSpec, FirmwareSettings, FlowMode, MachineSettings, SimulatedPrinter, SimulatorSettings,
    StreamResult, StreamSettings, stream,
)  # fmt: skip


def make_job(lines: int, seed: int = 1) -> list[str]:
    """Short extruding moves (0.2-0.6 mm), as on a finely tessellated curve."""
    rng = random.Random(seed)
    # The G92 puts the head where the moves start, so no long first travel is implied.
    out, x, y, e = ["G90", "M82", "G92 X100 Y100 E0"], 100.0, 100.0, 0.0
    for i in range(lines):
        if i % 200 == 0:
            out.append(f";LAYER:{i // 200}")
        x += rng.uniform(-0.4, 0.4)
        y += rng.uniform(-0.4, 0.4)
        e += rng.uniform(0.01, 0.03)
        out.append(f"G1 X{x:.3f} Y{y:.3f} E{e:.5f} F3000")
    return out


def simulate(
    job: list[str], baud: int, host: StreamSettings, faults: str = "", advanced_ok: bool = False
) -> tuple[StreamResult, int]:
    """Stream ``job`` once; return the result and the number of oks the simulator dropped."""
    machine = MachineSettings(instant_moves=True)
    firmware = FirmwareSettings(machine=machine, advanced_ok=advanced_ok)
    settings = SimulatorSettings(baud=baud, firmware=firmware, faults=FaultSpec.parse(faults))
    with SimulatedPrinter(settings) as printer:
        result = stream(job, printer.port, baud=baud, settings=host)
        return result, printer.dropped_oks


def run(baud: int, mode: FlowMode, job: list[str]) -> tuple[float, float, float, int]:
    """Return (lines/s, bytes/s, fraction of capacity, resends) of one streaming run."""
    result, _ = simulate(job, baud, StreamSettings(flow=mode))
    rate = result.bytes_sent / result.elapsed
    return result.lines / result.elapsed, rate, rate / (baud / 10), result.resends


def lost_oks(job: list[str], faults: str, baud: int = 115200) -> None:
    """Print the seconds each dropped ok costs, before and after, in the same process."""
    before = StreamSettings(ok_probe=None, advanced_ok=False)
    print(f"\n{len(job)} lines at {baud} baud with faults {faults!r}; ok_timeout "
          f"{before.ok_timeout:g} s, ok_probe {StreamSettings().ok_probe:g} s")  # fmt: skip
    print(f"{'mode':<10} {'firmware':<11} {'host':<7} {'elapsed':>8} {'dropped':>7} "
          f"{'timeouts':>8} {'probes':>6} {'healed':>6} {'s/drop':>7} {'ratio':>6}")  # fmt: skip
    for mode in (FlowMode.WINDOW, FlowMode.PING_PONG):
        for advanced in (False, True):
            clean, _ = simulate(job, baud, StreamSettings(flow=mode), advanced_ok=advanced)
            costs = []
            for label, host in (("before", before), ("after", StreamSettings())):
                host = dataclasses.replace(host, flow=mode)
                result, dropped = simulate(job, baud, host, faults, advanced)
                cost = (result.elapsed - clean.elapsed) / max(dropped, 1)
                costs.append(cost)
                # Below 50 ms a drop costs less than the run-to-run noise: no ratio.
                ratio = "" if label == "before" else "noise" if cost < 0.05 else \
                    f"{costs[0] / cost:.1f}"
                firmware = "advanced-ok" if advanced else "plain-ok"
                print(f"{mode.value:<10} {firmware:<11} {label:<7} {result.elapsed:>7.1f}s "
                      f"{dropped:>7} {result.timeouts:>8} {result.probes:>6} "
                      f"{result.recovered_oks:>6} {cost:>6.2f}s {ratio:>6}")  # fmt: skip


def main() -> int:
    """Print the throughput table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=3000, help="G1 lines per run")
    parser.add_argument("--faults", default="drop-ok=0.01,seed=3",
                        help="faults of the lost-ok table (simulate --faults grammar)")
    parser.add_argument("--drop-lines", type=int, default=600,
                        help="G1 lines per run of the lost-ok table (0: skip it)")
    parser.add_argument("--skip-throughput", action="store_true", help="only the lost-ok table")
    args = parser.parse_args()
    # The host logs each probe and timeout as a warning; the tables say how many there were.
    logging.getLogger("printers").setLevel(logging.ERROR)
    job = make_job(args.lines)
    body = [line for line in job if not line.startswith(";")]
    average = sum(len(line) for line in body) / len(body)
    print(f"{len(body)} commands, {average:.1f} B average before numbering; "
          "simulated planner: instantaneous moves, so only the link and the host limit the rate")
    print(f"{'baud':>7}  {'mode':<10} {'lines/s':>8} {'bytes/s':>8} {'capacity':>9} "
          f"{'of link':>8} {'resends':>7}")  # fmt: skip
    for baud in () if args.skip_throughput else (115200, 250000):
        for mode in (FlowMode.WINDOW, FlowMode.PING_PONG):
            lines, rate, fraction, resends = run(baud, mode, job)
            label = "window127" if mode is FlowMode.WINDOW else "ping-pong"
            print(f"{baud:>7}  {label:<10} {lines:>8.0f} {rate:>8.0f} {baud / 10:>9.0f} "
                  f"{fraction:>8.1%} {resends:>7}")  # fmt: skip
    if args.drop_lines > 0:
        lost_oks(make_job(args.drop_lines), args.faults)
    return 0


if __name__ == "__main__":
    sys.exit(main())
