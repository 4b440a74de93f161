"""A full powder-bed build on local processes and local Dask clusters (python bench/cluster.py).

The model is a 4 x 4 array of the gallery's rind on the SLS profile's 340 x 340 mm bed at
its 0.05 mm pixels, sent to Dask workers as a Python model file's text. ``--layers`` layers
spread over the height are written as a real bitmap stack by each executor; the stacks
must be byte-identical. Figures: layers/s and pixels/s, the speed-up over one local
process (same run), the gain per added worker, CPU seconds per layer (this process, its
children and the Dask workers), and the projected time of a 6,000-layer build: at the
rate measured, and on one free core from the CPU time.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import os
import resource
import tempfile
import time
from pathlib import Path

from slicer.cli.models import HyperFunOptions, load_model
from slicer.cli.workers import model_source
from slicer.parallel import ExecutorSettings, LocalExecutor, default_workers, open_executor
from slicer.raster.placement import LayerPlan, plan_layers
from slicer.raster.stack import write_png_stack
from slicer.settings.raster import load_raster_profile

#: The Python model: the rind centred in each of 4 x 4 cells of a quarter of the bed.
MODEL = """\
import numpy as np
from frep import gallery
from frep.deform import repeat

rind = gallery.get("rind").build()
c = (np.asarray(rind.bbox.lo) + np.asarray(rind.bbox.hi)) / 2
model = repeat(rind.translate(-c[0], -c[1], 0.0), (85.0, 85.0, 1.0), (4, 4, 1))
"""

#: Layers of the build the projection is for: 600 mm at 0.1 mm.
FULL_BUILD = 6000


def _cpu() -> float:
    """CPU seconds of this process and its finished children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _worker_cpu(ex: object) -> float:
    """CPU seconds the cluster's worker processes have used so far."""
    client = ex.client  # type: ignore[attr-defined]
    used = client.run(lambda: resource.getrusage(resource.RUSAGE_SELF)[:2])
    return sum(u + s for u, s in used.values())


def _subset(plan: LayerPlan, count: int) -> LayerPlan:
    """``count`` layers of ``plan`` spread evenly over its height (not the first or last)."""
    step = plan.count / (count + 1)
    picks = [round(step * (k + 1)) for k in range(count)]
    return dataclasses.replace(plan, z_top=tuple(plan.z_top[i] for i in picks),
                               z_model=tuple(plan.z_model[i] for i in picks))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layers", type=int, default=8, help="layers written per executor")
    ap.add_argument("--profile", default="sls-generic")
    args = ap.parse_args()
    profile = load_raster_profile(args.profile)
    lay = profile.layers
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rind4x4.py"
        path.write_text(MODEL)
        shape, _ = load_model(str(path))
        source = model_source(str(path), HyperFunOptions())
        full = plan_layers(shape, layer_height=lay.layer_height, pitch=lay.pixel_pitch,
                           build=profile.build_area)
        plan = _subset(full, args.layers)
        grid = plan.cover(lay.pixel_pitch)
        px = grid.nx * grid.ny
        cores = default_workers()
        print(f"{args.profile}: 4 x 4 rind, {full.count} layers of {grid.nx} x {grid.ny} px "
              f"({px / 1e6:.1f} Mpx) at {lay.pixel_pitch:g} mm; {args.layers} layers timed; "
              f"{cores} cores, load average {os.getloadavg()[0]:.1f} at the start")
        runs: list[tuple[str, int, ExecutorSettings | int]] = [("local", 1, 1), ("local", 2, 2)]
        if cores > 2:
            runs.append(("local", cores, cores))
        runs += [("dask local:1", 1, ExecutorSettings(cluster="local:1")),
                 ("dask local:N", cores, ExecutorSettings(cluster=f"local:{cores}"))]
        base = None
        digests = set()
        for label, n, how in runs:
            out = Path(tmp) / f"{label.replace(' ', '-')}-{n}.zip"
            if isinstance(how, int):
                cpu0 = _cpu()
                start = time.perf_counter()
                write_png_stack(shape, plan, out, pitch=lay.pixel_pitch, tile=lay.tile,
                                workers=LocalExecutor(how))
                wall = time.perf_counter() - start
                cpu = _cpu() - cpu0
            else:
                with open_executor(how, sources=[(shape, source)]) as ex:
                    # Workers start and rebuild the model before the clock starts.
                    write_png_stack(shape, _subset(full, 2 * n), out, pitch=lay.pixel_pitch,
                                    tile=lay.tile, workers=ex)
                    cpu0 = _cpu() + _worker_cpu(ex)
                    start = time.perf_counter()
                    write_png_stack(shape, plan, out, pitch=lay.pixel_pitch, tile=lay.tile,
                                    workers=ex)
                    wall = time.perf_counter() - start
                    cpu = _cpu() + _worker_cpu(ex) - cpu0
            digests.add(hashlib.sha256(out.read_bytes()).hexdigest())
            rate = args.layers / wall
            base = base or rate
            print(f"{label:13} {n:2d} worker{'s' if n > 1 else ' '}  {rate:6.3f} layers/s  "
                  f"{rate * px / 1e6:7.1f} Mpx/s  x{rate / base:4.2f} of 1 local "
                  f"({(rate / base - 1) / max(n - 1, 1):+.2f} per added worker)  "
                  f"CPU {cpu / args.layers:5.2f} s/layer  6,000 layers in "
                  f"{FULL_BUILD / rate / 3600:4.1f} h (one free core: "
                  f"{FULL_BUILD * cpu / args.layers / 3600:4.1f} h)")
        print("stacks identical across executors:", "yes" if len(digests) == 1 else "NO")
        print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
