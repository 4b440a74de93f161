"""Layer sampling benchmark: dense against adaptive, run by hand (python bench/sampling.py)."""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np
import shapely
from shapely.geometry import MultiPolygon

import frep
from frep import gallery, jit
from frep.eval_array import evaluate_xyz
from frep.expr import BinOp, UnOp, X, Y, Z, binary, unary
from frep.shape import Shape
from slicer.sample.adaptive import sample_adaptive
from slicer.sample.layers import slice_layers
from slicer.sample.plane import lattice
from slicer.sample.section import section

BED = (250.0, 210.0, 210.0)
LAYER = 0.2


def sphere_spirals() -> Shape:
    """Sphere r = 20 mm shell (2 mm) minus four helical bands."""
    if "sphere-spirals" in gallery.names():
        return gallery.get("sphere-spirals").build()
    shell = frep.sphere(20.0) - frep.sphere(18.0)
    angle = binary(BinOp.ATAN2, Y, X)
    bands = unary(UnOp.COS, 4.0 * angle - 0.35 * Z) - 0.55
    return (shell - Shape(bands)).bounded(frep.sphere(20.0).bbox)


def blobs30() -> Shape:
    """30 ellipsoids united by R0 in a 40 x 40 x 40 mm box."""
    rng = np.random.default_rng(30)
    s = frep.ellipsoid(rng.uniform(3, 7, 3), (0, 0, 0))
    for _ in range(29):
        s = s | frep.ellipsoid(rng.uniform(2, 6, 3), rng.uniform(-13, 13, 3))
    return s


def models() -> dict[str, Callable[[], Shape]]:
    out: dict[str, Callable[[], Shape]] = {"sphere-spirals": sphere_spirals, "blobs30": blobs30}
    if "rind" in gallery.names():
        out["rind"] = gallery.get("rind").build
    return out


def _time(fn: Callable[[], object]) -> tuple[float, object]:
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def _hausdorff(a: list, b: list) -> float:
    if not a and not b:
        return 0.0
    return float(shapely.hausdorff_distance(MultiPolygon(a).boundary, MultiPolygon(b).boundary))


def bench_model(name: str, shape: Shape, pitch: float, dense_layers: int) -> dict[str, float]:
    bbox = shape.bbox
    assert bbox is not None
    _ = shape.tape
    zs = np.linspace(bbox.lo[2] + 1.0, bbox.hi[2] - 1.0, dense_layers)
    grid0 = lattice(bbox, float(zs[0]), pitch)
    dense_samples = grid0.nx * grid0.ny
    t_dense, t_adapt, t_numpy, ev, haus = [], [], [], [], []
    for z in zs:
        td, d = _time(lambda z=z: section(shape, bbox, float(z), pitch, sampler="dense"))
        ta, a = _time(lambda z=z: section(shape, bbox, float(z), pitch))
        with jit.use(False):
            tn, _ = _time(lambda z=z: section(shape, bbox, float(z), pitch))
        t_numpy.append(tn)
        ev.append(sample_adaptive(shape.tape, lattice(bbox, float(z), pitch)).evaluated)
        t_dense.append(td)
        t_adapt.append(ta)
        haus.append(_hausdorff(a, d))  # type: ignore[arg-type]
    whole = {}
    for w in (1, 2):
        whole[w], stack = _time(lambda w=w: slice_layers(shape, layer_height=LAYER, pitch=pitch,
                                                           bed=BED, workers=w))
    return {
        "layers": len(stack.layers),  # type: ignore[attr-defined]
        "dense_ms": 1e3 * statistics.median(t_dense),
        "adapt_ms": 1e3 * statistics.median(t_adapt),
        "numpy_ms": 1e3 * statistics.median(t_numpy),
        "dense_samples": dense_samples,
        "adapt_frac": statistics.mean(ev) / dense_samples,
        "haus_pitch": max(haus) / pitch,
        "whole_1": whole[1],
        "whole_2": whole[2],
        "dense_whole_est": statistics.median(t_dense) * len(stack.layers),  # type: ignore[attr-defined]
    }


def sphere_error(pitch: float) -> float:
    s = frep.sphere(20.0)
    worst = 0.0
    for z in (-17.3, -9.1, 0.0, 4.4, 12.7, 19.0):
        rings = sample_adaptive(s.tape, lattice(s.bbox, z, pitch)).rings
        r = np.hypot(rings[0][:, 0], rings[0][:, 1])
        worst = max(worst, float(np.max(np.abs(r - math.sqrt(400 - z * z)))))
    return worst / pitch


def thin_features(pitch: float) -> list[tuple[str, float, float]]:
    out = []
    for label, shape, width in (
        ("wall 0.1 mm", frep.box((0.1, 10, 10), (0.013, 0, 0)), 0.1),
        ("pin 0.3 mm", frep.cylinder(0.15, 10, (0.021, -0.007, 0)), 0.3),
        ("wall 0.03 mm", frep.box((0.03, 10, 10), (0.025, 0, 0)), 0.03),
    ):
        polys = section(shape, shape.bbox, 0.0, pitch)
        dense = section(shape, shape.bbox, 0.0, pitch, sampler="dense")
        w = min((min(p.bounds[2] - p.bounds[0], p.bounds[3] - p.bounds[1]) for p in polys),
                default=0.0)
        wd = min((min(p.bounds[2] - p.bounds[0], p.bounds[3] - p.bounds[1]) for p in dense),
                 default=0.0)
        out.append((label, width, w, wd))
    return out


_STARTUP = """
import time
t = time.perf_counter()
import numpy as np
import frep
from frep.eval_array import evaluate_xyz
from frep.eval_interval import evaluate_interval
tape = (frep.sphere(2.0) | frep.torus(3.0, 1.0)).tape
a = np.linspace(-3, 3, 1000)
evaluate_xyz(tape, a, a, a)
t1 = time.perf_counter()
evaluate_interval(tape, a, a + 0.1, a, a + 0.1, 0.0, 0.0)
t2 = time.perf_counter()
for _ in range(100):
    evaluate_xyz(tape, a, a, a)
t3 = time.perf_counter()
for _ in range(100):
    evaluate_interval(tape, a, a + 0.1, a, a + 0.1, 0.0, 0.0)
t4 = time.perf_counter()
print(t1 - t, t2 - t1, (t3 - t2) / 100, (t4 - t3) / 100)
"""


def startup() -> list[tuple[float, ...]]:
    """First and warm call times of both evaluators in fresh processes (twice: the first
    process may compile and fill the disk cache, the second loads it)."""
    out = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", _STARTUP], capture_output=True, text=True,
                           check=True, env=dict(os.environ))
        out.append(tuple(float(v) for v in r.stdout.split()))
    return out


#: Voxels the STL route may hold at once (float32): about 4 GB.
STL_VOXELS = 1_000_000_000


def stl_route(shape: Shape, pitch: float) -> dict[str, float] | None:
    """The mesh route at ``pitch``: marching cubes of the whole volume, then mesh sections.

    Returns the time of each stage, the triangle count and the Hausdorff distance of
    the mesh sections from the adaptive contours (over the pitch), or None when the
    volume would not fit in memory.
    """
    from skimage import measure

    from frep.mesh.section import MeshSlicer

    bbox = shape.bbox
    assert bbox is not None
    lo = np.array(bbox.lo) - 2 * pitch
    n = np.ceil((np.array(bbox.hi) + 2 * pitch - lo) / pitch).astype(int) + 1
    if int(np.prod(n)) > STL_VOXELS:
        return None
    xs, ys, zs = (lo[k] + pitch * np.arange(n[k]) for k in range(3))
    t0 = time.perf_counter()
    vol = np.zeros((n[2], n[1], n[0]), dtype=np.float32)
    gx, gy = np.meshgrid(xs, ys)
    for k, z in enumerate(zs):
        vals = evaluate_xyz(shape.tape, gx.ravel(), gy.ravel(), np.full(gx.size, z))
        vol[k] = np.nan_to_num(vals, nan=-1.0).reshape(gx.shape)
    t_field = time.perf_counter() - t0
    t0 = time.perf_counter()
    verts, faces, _, _ = measure.marching_cubes(vol, 0.0, spacing=(pitch, pitch, pitch))
    del vol
    verts = verts[:, ::-1] + lo  # (z, y, x) -> (x, y, z)
    t_mc = time.perf_counter() - t0
    zmin, zmax = float(verts[:, 2].min()), float(verts[:, 2].max())
    levels = zmin + LAYER * (np.arange(max(1, math.ceil((zmax - zmin) / LAYER - 1e-6))) + 0.5)
    t0 = time.perf_counter()
    mesher = MeshSlicer(verts.astype(np.float64), faces.astype(np.int64), oriented=False)
    sections = [mesher.section(float(z)).polygons for z in levels]
    t_sec = time.perf_counter() - t0
    picks = levels[:: max(1, len(levels) // 8)]
    haus = max(_hausdorff(mesher.section(float(z)).polygons,
                          section(shape, bbox, float(z), pitch)) for z in picks)
    return {"field": t_field, "mc": t_mc, "sections": t_sec, "triangles": len(faces),
            "layers": len(sections), "haus_pitch": haus / pitch}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--dense-layers", type=int, default=3,
                    help="layers sampled densely per model and pitch (dense is slow)")
    ap.add_argument("--pitches", type=float, nargs="+", default=[0.05, 0.02])
    ap.add_argument("--stl-route", action="store_true",
                    help="also time the mesh route (marching cubes + sections); slow, GBs")
    args = ap.parse_args()
    print(f"models: {', '.join(models())} (gallery: {', '.join(gallery.names())})")
    print(f"evaluators: {'numba (frep.jit)' if jit.enabled() else 'numpy'}"
          f" (numba installed: {jit.AVAILABLE}, FREPSLICE_JIT={os.environ.get('FREPSLICE_JIT')})")
    for k, (imp, first_iv, warm_d, warm_iv) in enumerate(startup()):
        print(f"fresh process {k + 1}: import + first dense call {imp:.2f} s, first interval "
              f"call {first_iv:.3f} s; warm 1000 points {1e3 * warm_d:.3f} ms, "
              f"1000 boxes {1e3 * warm_iv:.3f} ms")
    head = (f"{'model':15} {'pitch':>5} {'layers':>6} {'dense ms':>9} {'adapt ms':>9} {'ratio':>6} "
            f"{'dense samp':>10} {'adapt %':>8} {'haus/p':>8} {'whole 1t s':>10} "
            f"{'whole 2t s':>10} {'2t/1t':>6} {'dense est s':>11} {'numpy ms':>9} {'np/this':>7}")
    print(head)
    for name, build in models().items():
        shape = build()
        for pitch in args.pitches:
            r = bench_model(name, shape, pitch, args.dense_layers)
            print(f"{name:15} {pitch:5.2f} {r['layers']:6d} {r['dense_ms']:9.1f} {r['adapt_ms']:9.1f} "
                  f"{r['dense_ms'] / r['adapt_ms']:6.1f} {r['dense_samples']:10d} "
                  f"{100 * r['adapt_frac']:8.2f} {r['haus_pitch']:8.5f} {r['whole_1']:10.2f} "
                  f"{r['whole_2']:10.2f} {r['whole_2'] / r['whole_1']:6.2f} "
                  f"{r['dense_whole_est']:11.1f} {r['numpy_ms']:9.1f} "
                  f"{r['numpy_ms'] / r['adapt_ms']:7.2f}")
    if args.stl_route:
        print(f"{'STL route':15} {'pitch':>5} {'field s':>8} {'mc s':>7} {'sect s':>7} "
              f"{'total s':>8} {'triangles':>10} {'haus/p':>7}")
        for name, build in models().items():
            for pitch in args.pitches:
                r = stl_route(build(), pitch)
                if r is None:
                    print(f"{name:15} {pitch:5.2f}  volume over {STL_VOXELS:.0e} voxels: "
                          "does not fit in memory")
                    continue
                total = r["field"] + r["mc"] + r["sections"]
                print(f"{name:15} {pitch:5.2f} {r['field']:8.2f} {r['mc']:7.2f} "
                      f"{r['sections']:7.2f} {total:8.2f} {r['triangles']:10d} "
                      f"{r['haus_pitch']:7.3f}")
    for pitch in args.pitches:
        print(f"sphere r=20 analytic error at {pitch} mm: {sphere_error(pitch):.2e} of the pitch")
    for label, width, w, wd in thin_features(0.05):
        print(f"{label} at 0.05 mm: adaptive width {w:.4f} mm, dense width {wd:.4f} mm "
              f"(true {width} mm)")


if __name__ == "__main__":
    main()
