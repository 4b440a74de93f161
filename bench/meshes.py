"""Mesh slicing benchmark, run by hand (python bench/meshes.py): time per stage, other slicers.

Slices a 20,000-triangle sphere and a 400,000-triangle part (a wavy torus)
from STL with layer 0.2 mm, 2 perimeters, 20% rectilinear infill, and the
function sphere for comparison. If PrusaSlicer or CuraEngine is on the PATH it
slices the same STL with the same settings and the ratio is printed.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

import frep
from frep.mesh import load_mesh
from frep.shape import Shape
from slicer.gcode import emit_gcode
from slicer.plan.planner import plan_layers
from slicer.sample.layers import slice_layers
from slicer.settings.fdm import apply_overrides, load_profile

SETTINGS = ["layer_height=0.2", "perimeters=2", "infill_density=0.2",
            "infill_pattern=rectilinear"]


def sphere_20k() -> trimesh.Trimesh:
    """An icosphere of radius 20 mm with 20,480 triangles."""
    return trimesh.creation.icosphere(5, radius=20.0)


def wavy_torus_400k() -> trimesh.Trimesh:
    """A torus (radii 40 and 12 mm) with a 1 mm ripple; 500 x 400 quads, 400,000 triangles."""
    nu, nv = 500, 400
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, nu, endpoint=False),
                       np.linspace(0, 2 * np.pi, nv, endpoint=False), indexing="ij")
    r = 12.0 + 1.0 * np.sin(9 * u) * np.sin(6 * v)
    x = (40.0 + r * np.cos(v)) * np.cos(u)
    y = (40.0 + r * np.cos(v)) * np.sin(u)
    z = r * np.sin(v) + 13.0
    verts = np.column_stack((x.ravel(), y.ravel(), z.ravel()))
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = i * nv + j
    b = ((i + 1) % nu) * nv + j
    c = ((i + 1) % nu) * nv + (j + 1) % nv
    d = i * nv + (j + 1) % nv
    faces = np.vstack((np.column_stack((a.ravel(), b.ravel(), c.ravel())),
                       np.column_stack((a.ravel(), c.ravel(), d.ravel()))))
    mesh = trimesh.Trimesh(verts, faces, process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def run_pipeline(shape: Shape, name: str) -> dict[str, float]:
    """Seconds per stage for one model through the shared pipeline."""
    profile = apply_overrides(load_profile("prusa-mk3s"), SETTINGS)
    m = profile.machine
    t = {}
    t0 = time.perf_counter()
    layers = slice_layers(shape, layer_height=profile.print.layer_height,
                          pitch=profile.print.resolution, bed=(m.bed_x, m.bed_y, m.max_z))
    t["layers"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    paths = plan_layers(layers, profile.print)
    t["toolpaths"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    gcode = emit_gcode(paths, profile, name)
    t["gcode"] = time.perf_counter() - t0
    t["count"] = len(layers.layers)
    t["chars"] = len(gcode.text())
    return t


def other_slicers(stl: Path, out: Path) -> dict[str, float]:
    """Wall time of PrusaSlicer / CuraEngine on ``stl`` with the same settings, if installed."""
    found = {}
    prusa = shutil.which("prusa-slicer") or shutil.which("PrusaSlicer")
    if prusa:
        cmd = [prusa, "--export-gcode", "--layer-height", "0.2", "--perimeters", "2",
               "--fill-density", "20%", "--fill-pattern", "rectilinear", "--center", "125,105",
               "--output", str(out / "prusa.gcode"), str(stl)]
        found["PrusaSlicer"] = _timed(cmd)
    cura = shutil.which("CuraEngine")
    definitions = _cura_definitions()
    if cura and definitions is not None:
        # CuraEngine slices the mesh where it stands (its front end places it), so it gets
        # a copy already centred on the bed and standing on z = 0.
        placed = out / "placed.stl"
        mesh = trimesh.load(stl, force="mesh")
        lo, hi = mesh.bounds
        mesh.apply_translation([125 - (lo[0] + hi[0]) / 2, 105 - (lo[1] + hi[1]) / 2, -lo[2]])
        mesh.export(placed)
        cmd = [cura, "slice", "-j", str(definitions), "-s", "layer_height=0.2",
               "-s", "layer_height_0=0.2", "-s", "wall_line_count=2",
               "-s", "infill_sparse_density=20", "-s", "infill_pattern=lines",
               "-s", "machine_width=250", "-s", "machine_depth=210", "-s", "machine_height=210",
               "-s", "material_diameter=1.75", "-e0", "-l", str(placed),
               "-o", str(out / "cura.gcode")]
        found["CuraEngine"] = _timed(cmd)
    return found


def _cura_definitions() -> Path | None:
    """fdmprinter.def.json from an installed Cura, which CuraEngine needs for its defaults."""
    for folder in ("/usr/share/cura/resources/definitions",
                   "/usr/local/share/cura/resources/definitions"):
        path = Path(folder) / "fdmprinter.def.json"
        if path.is_file():
            return path
    return None


def _timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=3600, check=False)
    if r.returncode != 0:
        return float("nan")
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--skip-large", action="store_true", help="only the 20k sphere")
    args = parser.parse_args()
    models = [("sphere-20k", sphere_20k)]
    if not args.skip_large:
        models.append(("wavy-torus-400k", wavy_torus_400k))
    print(f"settings: {', '.join(SETTINGS)}; profile prusa-mk3s")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for name, make in models:
            mesh = make()
            stl = out / f"{name}.stl"
            stl.write_bytes(mesh.export(file_type="stl"))
            t0 = time.perf_counter()
            shape = load_mesh(stl)
            t_load = time.perf_counter() - t0
            t = run_pipeline(shape, name)
            total = t_load + t["layers"] + t["toolpaths"] + t["gcode"]
            print(f"\n{name}: {len(mesh.faces)} triangles, {t['count']} layers, "
                  f"{stl.stat().st_size / 1e6:.1f} MB STL")
            print(f"  load+repair {t_load:7.2f} s")
            print(f"  sections    {t['layers']:7.2f} s  ({1000 * t['layers'] / t['count']:.1f} "
                  "ms/layer)")
            print(f"  toolpaths   {t['toolpaths']:7.2f} s")
            print(f"  gcode       {t['gcode']:7.2f} s")
            print(f"  total       {total:7.2f} s")
            if name.startswith("sphere"):
                f = run_pipeline(frep.sphere(20.0), "function-sphere")
                print(f"  function sphere r=20: layers {f['layers']:.2f} s; mesh sections are "
                      f"{f['layers'] / t['layers']:.1f}x faster than sampling the function")
            others = other_slicers(stl, out)
            if not others:
                print("  PrusaSlicer / CuraEngine: not installed, no comparison")
            for who, secs in others.items():
                print(f"  {who:11} {secs:7.2f} s  (frepslice / {who} = {total / secs:.2f})")


if __name__ == "__main__":
    main()
