"""What support costs a user: the whole ``frepslice slice`` with and without it (run by hand).

    python bench/support.py [--runs N] [--mode everywhere|build-plate] [MODEL ...]

Each model (gallery names; default the rind and sphere-spirals) is sliced by
the command line as a user runs it, with the default profile, ``runs`` times
without support and ``runs`` times with ``--set support_material=MODE``,
alternating, so that load from other work on the machine falls on both alike.
Times are CPU seconds of the command and every process it started (user and
system); the ratio of the medians is the cost of support (target 1.5 at most).
The G-code of the last runs is read back for the support's share of lines and
filament.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from peers import cpu_seconds

#: A G-code move that extrudes: its E value (relative extrusion, mm of filament);
#: moves without X or Y (retraction and its recovery) are left out.
_E = re.compile(r"^G1 (?=[^;]*[XY])[^;]*E([0-9.]+)")


def slice_cpu(model: str, out: Path, sets: list[str]) -> float:
    """CPU seconds of one ``frepslice slice`` of ``model`` into ``out``, children included."""
    cmd = [sys.executable, "-m", "slicer", "slice", model, "-o", str(out)]
    for s in sets:
        cmd += ["--set", s]
    t0 = cpu_seconds()
    subprocess.run(cmd, check=True, capture_output=True)
    return cpu_seconds() - t0


def gcode_summary(path: Path) -> tuple[int, int, float, float]:
    """(lines, support lines, filament mm, support filament mm) of a G-code file; support
    is what follows a ``;TYPE:Support`` comment (body or interface) until the next type."""
    lines = sup_lines = 0
    total = sup = 0.0
    in_support = False
    with path.open() as f:
        for line in f:
            lines += 1
            if line.startswith(";TYPE:"):
                in_support = line.startswith(";TYPE:Support")
                continue
            m = _E.match(line)
            if m:
                total += float(m.group(1))
                if in_support:
                    sup += float(m.group(1))
                    sup_lines += 1
    return lines, sup_lines, total, sup


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="runs of each (default 3)")
    ap.add_argument("--mode", default="everywhere", choices=("everywhere", "build-plate"))
    ap.add_argument("models", nargs="*", default=["rind", "sphere-spirals"])
    args = ap.parse_args()
    print(f"frepslice slice, prusa-mk3s, CPU seconds (children included), "
          f"median of {args.runs} alternating runs; support_material={args.mode}")
    print(f"{'model':<16} {'without':>8} {'with':>8} {'ratio':>6} {'lines':>8} "
          f"{'support':>8} {'filament':>9} {'support':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.models:
            model = name if ":" in name or "." in name else f"gallery:{name}"
            off, on = Path(tmp, "off.gcode"), Path(tmp, "on.gcode")
            # One run each first, not timed: it compiles and caches what a user's
            # first slice would.
            slice_cpu(model, off, [])
            without, with_ = [], []
            for _ in range(args.runs):
                without.append(slice_cpu(model, off, []))
                with_.append(slice_cpu(model, on, [f"support_material={args.mode}"]))
            a, b = statistics.median(without), statistics.median(with_)
            lines, sup_lines, fil, sup_fil = gcode_summary(on)
            print(f"{name:<16} {a:8.2f} {b:8.2f} {b / a:6.2f} {lines:8d} {sup_lines:8d} "
                  f"{fil:9.1f} {sup_fil:8.1f}", flush=True)


if __name__ == "__main__":
    main()
