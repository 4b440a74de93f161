"""What each slicer lays down, against the exact solid: run by hand (python bench/deposition.py).

For a ball (radius 10 mm), a flat torus (15 / 5 mm) and a 20 x 20 x 10 mm box,
at 100% infill and at the MK3S profile's default (20% grid): the G-code is read
back as bands (each extrusion as wide as its E implies, over the layer height;
tests/helpers/deposition.py) and compared layer by layer with the exact
section. Printed per slicer: the unfilled and doubled share of the section
(mean and worst over the layers but the first and last two) and the seconds the
slice took. frepslice slices the function; PrusaSlicer and CuraEngine, when
installed, slice an STL of the same solid (20,480 triangles for the ball) with
the same widths, layers, walls and skins.

    python bench/deposition.py [--cura-definitions PATH] [MODEL ...]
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
import trimesh

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from peers import cura_definitions, peer_commands, write_stl  # noqa: E402

import frep  # noqa: E402
from slicer.pipeline import slice_model  # noqa: E402
from slicer.settings.fdm import apply_overrides, load_profile  # noqa: E402
from tests.helpers.deposition import (  # noqa: E402
    box_section,
    coverage,
    sphere_section,
    summary,
    torus_section,
)

CENTRE = (125.0, 105.0)  # where the peers and frepslice centre a part (bench/peers.py)


def _torus_mesh(major: float, minor: float, nu: int = 256, nv: int = 96) -> trimesh.Trimesh:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, nu, endpoint=False),
                       np.linspace(0, 2 * np.pi, nv, endpoint=False), indexing="ij")
    x = (major + minor * np.cos(v)) * np.cos(u)
    y = (major + minor * np.cos(v)) * np.sin(u)
    z = minor * np.sin(v)
    verts = np.column_stack((x.ravel(), y.ravel(), z.ravel()))
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a, b = i * nv + j, ((i + 1) % nu) * nv + j
    c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
    faces = np.vstack((np.column_stack((a.ravel(), b.ravel(), c.ravel())),
                       np.column_stack((a.ravel(), c.ravel(), d.ravel()))))
    mesh = trimesh.Trimesh(verts, faces, process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def models() -> dict[str, tuple[frep.Shape, trimesh.Trimesh, Callable]]:
    """Name: (function model, mesh of it, its exact section in bed coordinates)."""
    cx, cy = CENTRE
    return {
        "sphere": (frep.sphere(10.0), trimesh.creation.icosphere(5, radius=10.0),
                   sphere_section(10.0, (cx, cy, 10.0))),
        "torus": (frep.torus(15.0, 5.0), _torus_mesh(15.0, 5.0),
                  torus_section(15.0, 5.0, (cx, cy, 5.0))),
        "box": (frep.box((20.0, 20.0, 10.0)), trimesh.creation.box((20.0, 20.0, 10.0)),
                box_section((20.0, 20.0, 10.0), (cx, cy, 5.0))),
    }


def ours(shape: frep.Shape, full: bool) -> tuple[str, float]:
    prof = apply_overrides(load_profile("prusa-mk3s"),
                           ["skirt_loops=0", "thumbnails=''"] + (["infill_density=1"] if full
                                                                  else []))
    t0 = time.perf_counter()
    text = slice_model(shape, prof).gcode.text()
    return text, time.perf_counter() - t0


def peers(stl: Path, folder: Path, definitions: Path | None,
          full: bool) -> dict[str, Callable[[], tuple[str, float]]]:
    """Each installed peer on ``stl`` with frepslice's settings here, as a run giving
    (G-code, seconds)."""
    cmds = peer_commands(stl, folder, definitions, density=1.0 if full else 0.2,
                         pattern="rectilinear" if full else "grid", top_layers=5, skirts=0)
    out = {"PrusaSlicer": folder / "prusa.gcode", "CuraEngine": folder / "cura.gcode"}
    return {who: lambda cmd=cmd, path=out[who]: _run(cmd, path) for who, cmd in cmds.items()}


def _run(cmd: list[str], out: Path) -> tuple[str, float]:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, check=False)
    dt = time.perf_counter() - t0
    if r.returncode != 0 or not out.is_file():
        raise RuntimeError(f"{cmd[0]} failed: {(r.stderr or r.stdout).strip()[-300:]}")
    return out.read_text(), dt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("models", nargs="*", help="sphere, torus, box (default all)")
    parser.add_argument("--cura-definitions", help="fdmprinter.def.json for CuraEngine")
    args = parser.parse_args()
    found = models()
    names = args.models or list(found)
    defs = cura_definitions(args.cura_definitions)
    print("unfilled and doubled share of the exact section per layer, % "
          "(mean / worst, first and last two layers left out)")
    print(f"{'model':7} {'infill':7} {'slicer':12} {'unfilled':>15} {'doubled':>15} "
          f"{'layers':>6} {'seconds':>8}")
    compared: set[str] = set()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name in names:
            shape, mesh, section = found[name]
            stl = folder / f"{name}.stl"
            write_stl(stl, np.asarray(mesh.vertices), np.asarray(mesh.faces))
            for full in (True, False):
                runs = {"frepslice": lambda full=full, shape=shape: ours(shape, full),
                        **peers(stl, folder, defs, full)}
                compared |= set(runs)
                base = None
                for who, run in runs.items():
                    try:
                        text, secs = run()
                    except RuntimeError as err:
                        print(f"{name:7} {'100%' if full else '20%':7} {who:12} {err}")
                        continue
                    s = summary(coverage(text, section))
                    base = secs if base is None else base
                    print(f"{name:7} {'100%' if full else 'default':7} {who:12} "
                          f"{100 * s['unfilled_mean']:6.2f} / {100 * s['unfilled_worst']:6.2f} "
                          f"{100 * s['doubled_mean']:6.2f} / {100 * s['doubled_worst']:6.2f} "
                          f"{int(s['layers']):6d} {secs:8.2f}"
                          + ("" if who == "frepslice" else f"  (frepslice / {who} "
                             f"{base / secs:.2f}x the time)"))
    missing = {"PrusaSlicer", "CuraEngine"} - compared
    if missing:
        print(f"not found, not compared: {', '.join(sorted(missing))} (CuraEngine needs "
              "Cura's definitions: --cura-definitions)")


if __name__ == "__main__":
    main()
