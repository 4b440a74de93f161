"""Whole slices stage by stage beside PrusaSlicer and CuraEngine, in one process (run by hand).

    python bench/stages.py [--cura-definitions PATH] [--skip-large] [--no-stl-route]
                           [--stl-pitch MM] [--cpu] [MODEL ...]

Every gallery model, the 20,480-triangle sphere and the 400,000-triangle wavy
torus of ``bench/meshes.py`` are sliced with the settings of ``bench/peers.py``
(those the peers get), timing each stage: model (build or load and repair),
sample, plan, G-code, thumbnails (the profile's sizes), and support on its own
(support everywhere, planned over the same layers; not part of the slice, as the
peers slice without support). ``whole`` is the slice plus the process start-up
of ``frepslice slice`` (measured once), what a user waits for. PrusaSlicer and
CuraEngine slice an STL of the same part (meshes: the same file; functions:
marching cubes at 0.2 mm, not timed), and ``x peer`` is frepslice's whole time
over theirs.

The STL route is what slicing a function takes without frepslice: the field
of sphere-spirals sampled densely at ``--stl-pitch`` (0.05 mm), marching cubes
(scikit-image), a binary STL, CuraEngine on it; the target is frepslice's whole
slice within 1/20 of it.

``--cpu`` times everything, the peers and start-up too, in CPU seconds (user and
system, of the process and its children) instead of wall seconds: on a machine
that other work shares, wall times measure the load; the peers run threads, so
their CPU time can exceed their wall time.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from meshes import sphere_20k, wavy_torus_400k
from peers import (
    FREPSLICE_SETTINGS,
    cpu_seconds,
    cura_definitions,
    peer_commands,
    timed,
    write_stl,
)

from frep import gallery
from frep.eval_array import evaluate_xyz
from frep.mesh import load_mesh
from frep.shape import Shape
from frep.values import finite_field
from slicer.gcode import emit_gcode
from slicer.plan.planner import plan_layers
from slicer.plan.support import plan_support
from slicer.preview.thumbnails import thumbnail_block
from slicer.sample.layers import slice_layers
from slicer.settings.fdm import Profile, apply_overrides, load_profile, parse_sizes

STAGES = ("model", "sample", "plan", "gcode", "thumbs")
#: Pitch (mm) of the STL made for the peers from a function (not the STL route's).
PEER_PITCH = 0.2


Clock = Callable[[], float]


def startup_seconds(runs: int = 3, clock: Clock = time.perf_counter) -> float:
    """Best time (by ``clock``) of a process that imports what ``frepslice slice``
    imports, s."""
    code = "import slicer.cli.main, slicer.pipeline"
    best = float("inf")
    for _ in range(runs):
        t0 = clock()
        subprocess.run([sys.executable, "-c", code], check=True)
        best = min(best, clock() - t0)
    return best


def slice_stages(make: Callable[[], Shape], profile: Profile, name: str,
                 clock: Clock = time.perf_counter) -> dict[str, float]:
    """Seconds per stage of one whole slice of the shape ``make`` returns, as the pipeline
    runs them, and support (everywhere) planned over the same layers on its own."""
    t: dict[str, float] = {}
    t0 = clock()
    shape = make()
    t["model"] = clock() - t0
    m = profile.machine
    t0 = clock()
    layers = slice_layers(shape, layer_height=profile.print.layer_height,
                          pitch=profile.print.resolution, bed=(m.bed_x, m.bed_y, m.max_z),
                          first_layer_height=profile.print.first_layer_height)
    t["sample"] = clock() - t0
    t0 = clock()
    paths = plan_layers(layers, profile.print, nozzle=m.nozzle_diameter)
    t["plan"] = clock() - t0
    t0 = clock()
    emit_gcode(paths, profile, name).text()
    t["gcode"] = clock() - t0
    t0 = clock()
    thumbnail_block(shape, parse_sizes(profile.gcode.thumbnails), layers)
    t["thumbs"] = clock() - t0
    proc = apply_overrides(profile, ["support_material=everywhere"]).print
    regions = [_union(layer.regions) for layer in layers.layers]
    t0 = clock()
    plan_support(regions, layers.layers[0].height, proc)
    t["support"] = clock() - t0
    t["layers"] = len(layers.layers)
    return t


def _union(polys):  # type: ignore[no-untyped-def]
    import shapely

    return shapely.union_all(list(polys))


def dense_mesh(shape: Shape, pitch: float, slab: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Marching cubes of the field sampled at every ``pitch`` mm over its box (plus a pitch).

    Sampled and meshed ``slab`` planes at a time (neighbouring slabs share a
    plane), so memory stays at one slab however fine the pitch.

    Returns
    -------
    verts : (n, 3) float32
    faces : (m, 3) int64
    """
    from skimage import measure

    assert shape.bbox is not None
    lo = np.asarray(shape.bbox.lo) - pitch
    counts = np.ceil((np.asarray(shape.bbox.hi) + pitch - lo) / pitch).astype(int) + 1
    xs, ys, zs = (lo[k] + pitch * np.arange(counts[k]) for k in range(3))
    gx, gy = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    verts: list[np.ndarray] = []
    faces: list[np.ndarray] = []
    offset = 0
    for k0 in range(0, len(zs) - 1, slab):
        planes = zs[k0:k0 + slab + 1]
        vol = np.empty((len(xs), len(ys), len(planes)), dtype=np.float32)
        for j, z in enumerate(planes):
            vol[:, :, j] = evaluate_xyz(shape.tape, gx, gy, np.full(gx.size, z)).reshape(
                len(xs), len(ys))
        vol = finite_field(vol)
        vol[vol == 0] = 1e-9  # no sample exactly on the surface: a manifold mesh
        if vol.max() < 0 or vol.min() >= 0:
            continue
        v, f, _, _ = measure.marching_cubes(vol, level=0.0, spacing=(pitch,) * 3,
                                            gradient_direction="descent")
        verts.append((v + (xs[0], ys[0], planes[0])).astype(np.float32))
        faces.append(f.astype(np.int64) + offset)
        offset += len(v)
    return np.concatenate(verts), np.concatenate(faces)


def stl_route(shape: Shape, pitch: float, out: Path, definitions: Path | None,
              clock: Clock = time.perf_counter) -> dict[str, float]:
    """Seconds of the STL route: dense sampling and marching cubes, STL, CuraEngine."""
    t: dict[str, float] = {}
    t0 = clock()
    verts, faces = dense_mesh(shape, pitch)
    t["mesh"] = clock() - t0
    t["triangles"] = len(faces)
    stl = out / "stl-route.stl"
    t0 = clock()
    write_stl(stl, verts, faces)
    t["stl"] = clock() - t0
    del verts, faces
    for who, cmd in peer_commands(stl, out, definitions).items():
        if who == "CuraEngine":
            t[who] = timed(cmd, clock=clock)
    return t


def _function_stl(shape: Shape, path: Path) -> None:
    verts, faces = dense_mesh(shape, PEER_PITCH)
    write_stl(path, verts, faces)


def _mesh_maker(stl: Path) -> Callable[[], Shape]:
    return lambda: load_mesh(stl)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cura-definitions", metavar="PATH",
                    help="fdmprinter.def.json or its folder (default: the usual places)")
    ap.add_argument("--skip-large", action="store_true", help="leave out the 400k wavy torus")
    ap.add_argument("--no-stl-route", action="store_true", help="leave out the STL route")
    ap.add_argument("--stl-pitch", type=float, default=0.05, metavar="MM")
    ap.add_argument("--cpu", action="store_true",
                    help="CPU seconds (children included) instead of wall seconds")
    ap.add_argument("models", nargs="*", default=gallery.names(files=False))
    args = ap.parse_args()
    clock: Clock = cpu_seconds if args.cpu else time.perf_counter
    definitions = cura_definitions(args.cura_definitions)
    profile = apply_overrides(load_profile("prusa-mk3s"), FREPSLICE_SETTINGS)
    start = startup_seconds(clock=clock)
    print(f"prusa-mk3s with {', '.join(FREPSLICE_SETTINGS)}; "
          f"{'CPU' if args.cpu else 'wall'} seconds")
    print(f"thumbnails {profile.gcode.thumbnails}; process start-up {start:.2f} s; "
          f"CuraEngine definitions: {definitions or 'not found'}")
    head = (f"{'model':<22} {'layers':>6} " + " ".join(f"{s:>7}" for s in STAGES)
            + f" {'support':>7} {'whole':>7} {'Prusa':>7} {'x peer':>6} {'Cura':>7} {'x peer':>6}")
    print(head)
    wholes: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        jobs: list[tuple[str, Callable[[], Shape], Path]] = []
        for name in args.models:
            stl = out / f"{name}.stl"
            jobs.append((name, gallery.get(name).build, stl))
        for name, make in (("sphere-20k", sphere_20k), ("wavy-torus-400k", wavy_torus_400k)):
            if name.startswith("wavy") and args.skip_large:
                continue
            stl = out / f"{name}.stl"
            stl.write_bytes(make().export(file_type="stl"))
            jobs.append((name, _mesh_maker(stl), stl))
        for name, make, stl in jobs:
            t = slice_stages(make, profile, name, clock)
            whole = start + sum(t[s] for s in STAGES)
            wholes[name] = whole
            if not stl.exists():
                _function_stl(make(), stl)
            peers = {who: timed(cmd, clock=clock)
                     for who, cmd in peer_commands(stl, out, definitions).items()}
            cells = []
            for who in ("PrusaSlicer", "CuraEngine"):
                secs = peers.get(who, float("nan"))
                cells.append(f"{secs:7.2f} {whole / secs:6.2f}")
            print(f"{name:<22} {int(t['layers']):>6} " + " ".join(f"{t[s]:7.2f}" for s in STAGES)
                  + f" {t['support']:7.2f} {whole:7.2f} " + " ".join(cells), flush=True)
        if not args.no_stl_route and "sphere-spirals" in wholes:
            r = stl_route(gallery.get("sphere-spirals").build(), args.stl_pitch, out,
                          definitions, clock)
            route = r["mesh"] + r["stl"] + r.get("CuraEngine", float("nan"))
            print(f"\nSTL route, sphere-spirals at {args.stl_pitch:g} mm: dense field and "
                  f"marching cubes {r['mesh']:.1f} s ({int(r['triangles']):,} triangles), "
                  f"STL {r['stl']:.1f} s, CuraEngine {r.get('CuraEngine', float('nan')):.1f} s: "
                  f"{route:.1f} s in all")
            print(f"frepslice whole slice {wholes['sphere-spirals']:.2f} s = "
                  f"1/{route / wholes['sphere-spirals']:.1f} of the STL route (target 1/20)")


if __name__ == "__main__":
    main()
