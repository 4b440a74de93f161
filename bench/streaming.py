"""Throughput of the serial host against the simulated printer, window versus ping-pong.

Run by hand: ``python bench/streaming.py [--lines N]``. Each run streams the same G-code
through a real pseudo-terminal (pyserial on the host side) into the simulated Marlin, whose
link is paced at the baud rate (10 bits per byte, both directions) with a 128-byte receive
ring and a 4-slot command queue. The simulated planner is made instantaneous, so only the
serial link and the host limit the rate. Throughput is the host-to-printer bytes (line
numbers and checksums included) per second, as a fraction of the link capacity baud / 10.
"""

from __future__ import annotations

import argparse
import dataclasses
import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from printers import (  # noqa: E402
    FirmwareSettings, FlowMode, MachineSettings, SimulatedPrinter, SimulatorSettings,
    StreamSettings, stream,
)  # fmt: skip


def make_job(lines: int, seed: int = 1) -> list[str]:
    """Short extruding moves (0.2-0.6 mm), as on a finely tessellated curve."""
    rng = random.Random(seed)
    out, x, y, e = ["G90", "M82", "G92 E0"], 100.0, 100.0, 0.0
    for i in range(lines):
        if i % 200 == 0:
            out.append(f";LAYER:{i // 200}")
        x += rng.uniform(-0.4, 0.4)
        y += rng.uniform(-0.4, 0.4)
        e += rng.uniform(0.01, 0.03)
        out.append(f"G1 X{x:.3f} Y{y:.3f} E{e:.5f} F3000")
    return out


def run(baud: int, mode: FlowMode, job: list[str]) -> tuple[float, float, float, int]:
    """Return (lines/s, bytes/s, fraction of capacity, resends) of one streaming run."""
    machine = MachineSettings(instant_moves=True)
    settings = SimulatorSettings(baud=baud, firmware=FirmwareSettings(machine=machine))
    with SimulatedPrinter(settings) as printer:
        result = stream(job, printer.port, baud=baud,
                        settings=dataclasses.replace(StreamSettings(), flow=mode))  # fmt: skip
    rate = result.bytes_sent / result.elapsed
    return result.lines / result.elapsed, rate, rate / (baud / 10), result.resends


def main() -> int:
    """Print the throughput table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=3000, help="G1 lines per run")
    args = parser.parse_args()
    job = make_job(args.lines)
    body = [line for line in job if not line.startswith(";")]
    average = sum(len(line) for line in body) / len(body)
    print(f"{len(body)} commands, {average:.1f} B average before numbering; "
          "simulated planner: instantaneous moves, so only the link and the host limit the rate")
    print(f"{'baud':>7}  {'mode':<10} {'lines/s':>8} {'bytes/s':>8} {'capacity':>9} "
          f"{'of link':>8} {'resends':>7}")  # fmt: skip
    for baud in (115200, 250000):
        for mode in (FlowMode.WINDOW, FlowMode.PING_PONG):
            lines, rate, fraction, resends = run(baud, mode, job)
            label = "window127" if mode is FlowMode.WINDOW else "ping-pong"
            print(f"{baud:>7}  {label:<10} {lines:>8.0f} {rate:>8.0f} {baud / 10:>9.0f} "
                  f"{fraction:>8.1%} {resends:>7}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
