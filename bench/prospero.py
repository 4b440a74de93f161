"""Prospero challenge and .vm models: frepslice's sampler against the reference (run by hand).

    python bench/prospero.py [--size N] [--layers]

Renders prospero.vm's N x N sign image on the +-1 square (pixel centres) with the
interval quadtree and shortened programs, and with the challenge's reference
algorithm (numpy, one array per clause) on the same pixels in the same run; prints
CPU seconds, the ratio and the pixels that differ. ``--layers`` adds per-layer
CPU times of the 3D .vm models and the gallery: whole programs, value-exact
shortening only, and with sign first (slicer.sample.signfirst) where it applies.
"""

from __future__ import annotations

import argparse
import resource
from pathlib import Path

import numpy as np

from frep import gallery, vm
from frep.box import Box
from slicer.sample import adaptive
from slicer.sample.adaptive import GridSpec, sample_adaptive
from slicer.sample.plane import lattice
from slicer.sample.signs import sign_image

MODELS = Path(__file__).resolve().parents[2] / "shared" / "models" / "fidget"


def cpu() -> float:
    """CPU seconds of this process and its children."""
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def reference(text: str, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """The challenge's algorithm: one numpy array per clause; True where the value < 0.

    Arrays are dropped after their last use (all of them at 1024^2 would be ~40 GB).
    """
    x, y = np.meshgrid(xs, ys)
    v: dict[str, np.ndarray] = {}
    out = ""
    clauses = [line.split() for line in text.splitlines()
               if line.strip() and not line.startswith("#")]
    last = {name: k for k, (_, op, *args) in enumerate(clauses) if op != "const"
            for name in args}
    for k, (out, op, *args) in enumerate(clauses):
        a = [v[n] for n in args] if op != "const" else []
        for n in args if op != "const" else []:
            if last[n] == k and n != out:
                del v[n]
        match op:
            case "var-x": v[out] = x
            case "var-y": v[out] = y
            case "const": v[out] = np.float64(args[0])
            case "add": v[out] = a[0] + a[1]
            case "sub": v[out] = a[0] - a[1]
            case "mul": v[out] = a[0] * a[1]
            case "max": v[out] = np.maximum(a[0], a[1])
            case "min": v[out] = np.minimum(a[0], a[1])
            case "neg": v[out] = -a[0]
            case "square": v[out] = a[0] * a[0]
            case "sqrt": v[out] = np.sqrt(a[0])
            case _: raise ValueError(f"op {op!r} is not in the challenge")
    return v[out] < 0


def prospero_shape(path: Path, size: int):
    """prospero.vm moved so that lattice point k p is the pixel centre k p + p / 2."""
    p = 2.0 / size
    return vm.load(path).translate(-p / 2, -p / 2)


def frepslice_image(shape, size: int, mode: str | None) -> np.ndarray:
    """The sign image of ``shape`` (:func:`prospero_shape`) by frepslice's sampler.

    frepslice's inside is field >= 0, i.e. the .vm value <= 0: the same pixels as the
    reference's value < 0 except where the value is exactly 0.
    """
    grid = GridSpec(-size // 2, -size // 2, size, size, 2.0 / size, 0.0)
    return sign_image(shape.tape, grid, mode)  # type: ignore[arg-type]


def prospero(size: int) -> None:
    path = MODELS / "prospero.vm"
    centres = -1.0 + (np.arange(size) + 0.5) * (2.0 / size)
    frepslice_image(prospero_shape(path, size), size, "exact")  # kernels loaded
    t = cpu()
    ref = reference(path.read_text(), centres, centres)
    t_ref = cpu() - t
    t = cpu()
    shape = prospero_shape(path, size)
    _ = shape.tape
    t_load = cpu() - t
    print(f"prospero {size}^2: reference {t_ref:.2f} s CPU; frepslice reads and compiles "
          f"the model in {t_load:.2f} s CPU")
    for mode in ("exact", None):
        times = []
        for _ in range(3):
            t = cpu()
            img = frepslice_image(shape, size, mode)
            times.append(cpu() - t)
        diff = int(np.count_nonzero(img != ref))
        print(f"  shortening={mode}: {min(times) * 1e3:.1f} ms CPU (best of 3), "
              f"x{t_ref / min(times):.0f} the reference; with reading x"
              f"{t_ref / (min(times) + t_load):.0f}; {diff} pixels differ", flush=True)


def _per_layer(shape, shorten: bool, sign_first: bool) -> float:
    """Mean CPU ms of sample_adaptive over five planes at 0.05 mm."""
    bb = shape.bbox
    zs = np.linspace(bb.lo[2] + 0.3, bb.hi[2] - 0.3, 5)
    old = adaptive.SIGN_PROBE_RATIO
    adaptive.SIGN_PROBE_RATIO = old if sign_first else -1.0
    try:
        sample_adaptive(shape.tape, lattice(bb, float(zs[0]), 0.05), shorten=shorten)
        t = cpu()
        for z in zs:
            sample_adaptive(shape.tape, lattice(bb, float(z), 0.05), shorten=shorten)
        return (cpu() - t) / zs.size * 1e3
    finally:
        adaptive.SIGN_PROBE_RATIO = old


def layers() -> None:
    box = Box.of((-1.2, -1.2, -1.2), (1.2, 1.2, 1.2))
    shapes = {f"{n}.vm": vm.load(MODELS / f"{n}.vm", bbox=box).scale(40.0)
              for n in ("bear", "colonnade", "tanglecube")}
    shapes.update({n: gallery.get(n).build() for n in gallery.names()})
    print(f"{'model':<22} {'tape':>6} {'whole ms':>9} {'exact ms':>9} {'sign-first ms':>14}"
          "  (0.05 mm, CPU; exact: value-exact shortening only)")
    for name, shape in shapes.items():
        row = [_per_layer(shape, False, False), _per_layer(shape, True, False),
               _per_layer(shape, True, True)]
        print(f"{name:<22} {len(shape.tape):>6} {row[0]:>9.1f} {row[1]:>9.1f} {row[2]:>14.1f}",
              flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--layers", action="store_true")
    args = ap.parse_args()
    prospero(args.size)
    if args.layers:
        layers()


if __name__ == "__main__":
    main()
