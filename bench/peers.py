"""PrusaSlicer and CuraEngine run on one STL with the settings frepslice is given (benches only).

The settings are those of ``/work/shared/reference/peers.md``: 0.2 mm layers, 0.45 mm
lines, 2 walls, 4 top and 4 bottom layers, 20 % rectilinear (lines) infill, one skirt
loop, no support, 1.75 mm filament, an MK3S-sized bed. CuraEngine does not evaluate
the formulas of its definitions, so every derived setting compared is given.
"""

from __future__ import annotations

import resource
import shutil
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

__all__ = ["FREPSLICE_SETTINGS", "cpu_seconds", "cura_definitions", "peer_commands", "timed",
           "write_stl"]

BED = (250.0, 210.0, 210.0)
#: The same settings for frepslice, as ``--set`` overrides of the prusa-mk3s profile.
FREPSLICE_SETTINGS = [
    "layer_height=0.2", "first_layer_height=0.2", "extrusion_width=0.45",
    "external_perimeter_width=0.45", "first_layer_width=0.45", "perimeters=2",
    "top_layers=4", "bottom_layers=4", "infill_density=0.2", "infill_pattern=rectilinear",
    "skirt_loops=1", "brim_width=0", "support_material=none",
]
_CURA_SEARCH = (
    "/usr/share/cura/resources/definitions",
    "/usr/local/share/cura/resources/definitions",
    "/work/cura/cura-deb/usr/share/cura/resources/definitions",
)


def cura_definitions(given: str | None = None) -> Path | None:
    """fdmprinter.def.json: ``given`` (a file or its folder), else the usual places."""
    places = [given] if given else list(_CURA_SEARCH)
    for place in places:
        path = Path(place)
        if path.is_dir():
            path = path / "fdmprinter.def.json"
        if path.is_file():
            return path
    return None


def write_stl(path: Path, verts: np.ndarray, faces: np.ndarray) -> None:
    """A binary STL of ``faces`` (m, 3) int into ``verts`` (n, 3) float, placed as slicers
    place a part: centred on the bed and standing on z = 0."""
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    shift = np.array([BED[0] / 2 - (lo[0] + hi[0]) / 2, BED[1] / 2 - (lo[1] + hi[1]) / 2,
                      -lo[2]])
    tri = (verts[faces] + shift).astype(np.float32)  # (m, 3, 3)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-30)
    rec = np.zeros(len(faces), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"], rec["v"] = normal, tri
    with path.open("wb") as fh:
        fh.write(b"frepslice bench".ljust(80, b" "))
        fh.write(np.uint32(len(faces)).tobytes())
        fh.write(rec.tobytes())


def peer_commands(stl: Path, out: Path, definitions: Path | None, *, density: float = 0.2,
                  pattern: str = "rectilinear", top_layers: int = 4, bottom_layers: int = 4,
                  skirts: int = 1) -> dict[str, list[str]]:
    """The command of each installed peer slicer for ``stl``, writing into ``out``.

    ``density`` (0 to 1) and ``pattern`` (``rectilinear`` or ``grid``, Cura's ``lines``
    and ``grid``), the solid layers and the skirt loops vary the settings above.
    """
    found: dict[str, list[str]] = {}
    prusa = shutil.which("prusa-slicer") or shutil.which("PrusaSlicer")
    if prusa:
        found["PrusaSlicer"] = [
            prusa, "--export-gcode", "--gcode-flavor", "marlin2",
            "--bed-shape", "0x0,250x0,250x210,0x210", "--center", "125,105",
            "--nozzle-diameter", "0.4", "--filament-diameter", "1.75",
            "--extrusion-width", "0.45", "--first-layer-extrusion-width", "0.45",
            "--layer-height", "0.2", "--first-layer-height", "0.2", "--perimeters", "2",
            "--top-solid-layers", str(top_layers), "--bottom-solid-layers", str(bottom_layers),
            "--fill-density", f"{100 * density:g}%", "--fill-pattern", pattern,
            "--skirts", str(skirts), "--brim-width", "0", "--no-support-material",
            "-o", str(out / "prusa.gcode"), str(stl)]
    cura = shutil.which("CuraEngine")
    if cura and definitions is not None:
        # Not derived by CuraEngine: lines of one family are width / density apart, a
        # grid's two families twice that.
        families = 2 if pattern == "grid" else 1
        s = {"machine_width": 250, "machine_depth": 210, "machine_height": 210,
             "machine_heated_bed": "true", "machine_gcode_flavor": "RepRap (Marlin/Sprinter)",
             "layer_height": 0.2, "layer_height_0": 0.2, "line_width": 0.45,
             "wall_line_width": 0.45, "wall_line_width_0": 0.45, "wall_line_width_x": 0.45,
             "skin_line_width": 0.45, "infill_line_width": 0.45, "wall_line_count": 2,
             "top_layers": top_layers, "bottom_layers": bottom_layers,
             "infill_sparse_density": f"{100 * density:g}",
             "infill_pattern": "grid" if pattern == "grid" else "lines",
             "infill_line_distance": f"{families * 0.45 / density:g}",
             "adhesion_type": "skirt" if skirts else "none", "skirt_line_count": skirts,
             "support_enable": "false",
             "material_print_temperature": 210, "material_bed_temperature": 60}
        cmd = [cura, "slice", "-j", str(definitions)]
        for key, value in s.items():
            cmd += ["-s", f"{key}={value}"]
        cmd += ["-e0", "-s", "machine_nozzle_size=0.4", "-s", "material_diameter=1.75",
                "-l", str(stl), "-s", "center_object=true", "-o", str(out / "cura.gcode")]
        found["CuraEngine"] = cmd
    return found


def cpu_seconds() -> float:
    """CPU time of this process and of its finished children (user and system), s: on a
    machine other work shares, what a stage costs, where wall time is what it waited."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def timed(cmd: list[str], timeout: float = 3600,
          clock: Callable[[], float] = time.perf_counter) -> float:
    """Time of the whole command by ``clock`` (wall by default, or :func:`cpu_seconds`),
    s (process start included); NaN if it fails."""
    t0 = clock()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    if r.returncode != 0:
        return float("nan")
    return clock() - t0
