"""M73 remaining time of a model printed while it is sliced, run by hand (python bench/m73.py).

A stream does not know the time of the layers to come; it guesses it from a
coarse look at their sizes (slicer.sample.sizes) and scales the time of the
layers done. For each model, against the whole program's own M73 R (which
knows the total): mean and worst error in minutes, the same for the plain
count of layers left (the baseline, in the same run), and R at a quarter,
half and three quarters of the layers (streamed / exact).

    python bench/m73.py [MODEL ...]
"""

from __future__ import annotations

import argparse
import re

import numpy as np

from frep import gallery
from slicer.gcode import stream_gcode
from slicer.pipeline import layer_weights, slice_model
from slicer.plan.planner import plan_layers
from slicer.sample.layers import slice_layers, stream_layers
from slicer.settings.fdm import apply_overrides, load_profile

_R = re.compile(r"^M73 P\d+ R(\d+)", re.M)


def _minutes(text: str) -> np.ndarray:
    return np.array([int(r) for r in _R.findall(text)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("models", nargs="*", default=["sphere", "torus", "csg", "rind",
                                                        "sphere-spirals"])
    args = parser.parse_args()
    prof = apply_overrides(load_profile("prusa-mk3s"), ["thumbnails=''", "flavor=marlin2"])
    m, p = prof.machine, prof.print
    bed = (m.bed_x, m.bed_y, m.max_z)
    print(f"{'model':16} {'total':>6} {'guessed: mean / worst':>22} {'counted: mean / worst':>22}"
          "   R at 25/50/75% (guessed/exact)")
    for name in args.models:
        shape = gallery.get(name).build()
        exact = _minutes(slice_model(shape, prof).gcode.text())
        stack = slice_layers(shape, layer_height=p.layer_height, pitch=p.resolution, bed=bed)
        plans = plan_layers(stack, p, nozzle=m.nozzle_diameter).layers
        sizes = stream_layers(shape, layer_height=p.layer_height, pitch=p.resolution,
                              bed=bed).sizes()
        found = {}
        for label, weights in (("guessed", layer_weights(sizes, prof)), ("counted", None)):
            r = _minutes("".join(stream_gcode(plans, len(plans), prof, weights=weights)))
            n = min(len(r), len(exact))
            err = np.abs(r[1:n] - exact[1:n])  # the first layer knows nothing yet
            found[label] = (r, f"{err.mean():8.1f} / {err.max():4d} min")
        g = found["guessed"][0]
        n = len(g)
        marks = " ".join(f"{g[int(n * q)]}/{exact[int(n * q)]}" for q in (0.25, 0.5, 0.75))
        print(f"{name:16} {exact[0]:3d} min {found['guessed'][1]:>22} {found['counted'][1]:>22}"
              f"   {marks}", flush=True)


if __name__ == "__main__":
    main()
