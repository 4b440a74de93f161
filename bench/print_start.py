"""How soon a model starts printing when it is sliced as it prints (run by hand).

    python bench/print_start.py [-p PROFILE] [--set KEY=VALUE ...] [MODEL ...]

For each gallery model, in one process: the whole slice to G-code as ``frepslice
slice`` does it (the baseline), then the streamed job of ``frepslice print MODEL``:
the time to place it (z range, footprint, bed checks), the time until the first
layer's last line can be sent and until the whole job is out, and the share of the
baseline that the printer waits before its first layer.
"""

from __future__ import annotations

import argparse
import time

from frep import gallery
from slicer.cli.print_job import open_model
from slicer.pipeline import slice_model
from slicer.settings.fdm import apply_overrides, load_profile


def _row(name: str, profile_name: str, sets: list[str]) -> str:
    profile = apply_overrides(load_profile(profile_name), sets)
    t0 = time.perf_counter()
    slice_model(gallery.get(name).build(), profile, name=name)
    whole = time.perf_counter() - t0
    t0 = time.perf_counter()
    job = open_model(f"gallery:{name}", profile_name, sets)
    placed = time.perf_counter() - t0
    first = None
    lines = 0
    for line in job.lines:
        lines += 1
        if first is None and line == ";LAYER:1":
            first = time.perf_counter() - t0
    total = time.perf_counter() - t0
    first = total if first is None else first
    return (f"{name:<22} {whole:>8.2f} {placed:>8.2f} {first:>8.2f} {total:>8.2f} "
            f"{lines:>8} {first / whole:>8.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-p", "--profile", default="prusa-mk3s")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("models", nargs="*", default=gallery.names(files=False))
    args = ap.parse_args()
    sets = ["thumbnails=''", *args.set]
    print(f"profile {args.profile} {' '.join(args.set)}")
    print(f"{'model':<22} {'slice s':>8} {'place s':>8} {'layer0 s':>8} {'stream s':>8} "
          f"{'lines':>8} {'wait/sl':>8}")
    for name in args.models:
        print(_row(name, args.profile, sets), flush=True)


if __name__ == "__main__":
    main()
