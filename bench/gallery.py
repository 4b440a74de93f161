"""Slice the gallery and print time and G-code statistics per model (run by hand).

    python bench/gallery.py [-p PROFILE] [--arcs] [MODEL ...]

For each model: layers, slicing time, G-code lines and bytes, filament (m, g),
estimated print time and retractions; with ``--arcs`` the same with arc fitting
on, and the ratio of lines and bytes (what a serial link must carry).
"""

from __future__ import annotations

import argparse
import time

from frep import gallery
from slicer.gcode import format_duration
from slicer.pipeline import slice_model
from slicer.settings.fdm import apply_overrides, load_profile


def _row(name: str, profile, arcs: bool, label: str) -> tuple[str, dict]:
    prof = apply_overrides(profile, ["arc_fitting=true"]) if arcs else profile
    t0 = time.perf_counter()
    result = slice_model(gallery.get(name).build(), prof, name=name)
    dt = time.perf_counter() - t0
    st = result.gcode.stats
    text = result.gcode.text()
    return (f"{label:<22} {st.layers:>6} {dt:>8.1f} {st.lines:>9} {len(text) / 1e6:>7.2f} "
            f"{st.filament_mm / 1000:>7.2f} {st.filament_g:>7.1f} "
            f"{format_duration(st.time_s):>11} {st.retractions:>6}"), \
        {"lines": st.lines, "bytes": len(text)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-p", "--profile", default="prusa-mk3s")
    ap.add_argument("--arcs", action="store_true", help="also slice with arc fitting on")
    ap.add_argument("models", nargs="*", default=gallery.names(files=False))
    args = ap.parse_args()
    profile = load_profile(args.profile)
    print(f"profile {args.profile}")
    print(f"{'model':<22} {'layers':>6} {'slice s':>8} {'lines':>9} {'MB':>7} "
          f"{'fil m':>7} {'fil g':>7} {'est. time':>11} {'retr':>6}")
    for name in args.models:
        line, plain = _row(name, profile, False, name)
        print(line, flush=True)
        if args.arcs:
            line, arcs = _row(name, profile, True, "  + arcs")
            print(line +
                  f"   lines x{arcs['lines'] / plain['lines']:.2f}, "
                  f"bytes x{arcs['bytes'] / plain['bytes']:.2f}", flush=True)


if __name__ == "__main__":
    main()
