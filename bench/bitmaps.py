"""Bitmap layers with and without tile pruning, run by hand (python bench/bitmaps.py)."""

from __future__ import annotations

import argparse
import time

import numpy as np

from frep import gallery
from slicer.raster.bitmap import Rasterizer
from slicer.raster.placement import plan_layers

BUILD = (340.0, 340.0, 420.0)


def run(name: str, pitch: float, layers: int, antialias: bool) -> None:
    shape = gallery.get(name).build()
    plan = plan_layers(shape, layer_height=0.1, pitch=pitch, build=BUILD)
    grid = plan.model_grid(plan.cover(pitch))
    picks = np.linspace(0, plan.count - 1, layers + 2).round().astype(int)[1:-1]
    zs = [plan.z_model[i] for i in picks]
    times: dict[int, float] = {}
    images: dict[int, list[np.ndarray]] = {}
    stats = {}
    for tile in (16, 0):
        r = Rasterizer(shape, antialias=antialias, tile=tile)
        r.layer(grid, zs[0])  # compile and warm up outside the timing
        r.stats.pixels = r.stats.evaluated = 0
        start = time.perf_counter()
        images[tile] = [r.layer(grid, z) for z in zs]
        times[tile] = (time.perf_counter() - start) / len(zs)
        stats[tile] = r.stats
    # Antialiased pixels proven full or empty may differ from the estimate by a grey or two.
    diff = max(int(np.abs(a.astype(int) - b).max()) for a, b in zip(images[16], images[0],
                                                                   strict=True))
    s = stats[16]
    print(f"{name:20} {grid.nx:5d} x {grid.ny:<5d} {'aa' if antialias else '1-bit':5} "
          f"pruned {times[16] * 1000:8.1f} ms/layer ({s.evaluated / s.pixels:6.1%} of pixels "
          f"evaluated)   every pixel {times[0] * 1000:8.1f} ms/layer   "
          f"speed-up {times[0] / times[16]:5.1f}x   max difference {diff} grey levels")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--models", default="sphere-spirals,day-and-night-solid,rind")
    ap.add_argument("--pitch", type=float, default=0.05)
    ap.add_argument("--layers", type=int, default=6, help="layers timed per model")
    ap.add_argument("--antialias", action="store_true", help="also time 8-bit antialiased")
    args = ap.parse_args()
    print(f"pitch {args.pitch} mm, {args.layers} layers spread over each model's height")
    for name in args.models.split(","):
        run(name, args.pitch, args.layers, False)
        if args.antialias:
            run(name, args.pitch, args.layers, True)


if __name__ == "__main__":
    main()
