"""Adaptive layer heights against uniform ones and a peer's: run by hand (python bench/adaptive.py).

For the ball, the Rind and the sphere-spirals: layer count, estimated print
time and largest cusp (above the first layer, 0.2 mm in every run) at uniform
0.1 mm, uniform 0.2 mm and adaptive 0.1-0.3 mm (``cusp_height`` 0.03 mm, the
default), and the CPU seconds each slice took
(children included) with its ratio to the uniform 0.2 mm slice run in the same
process. The cusp of a layer ``h`` thick is ``h / 2`` times the largest ``|n_z|``
of the surface within it, from the model's exact normals (probed every 0.05
mm), the same measure for every stack; for the ball also from the analytic
sphere. CuraEngine (when installed) slices an STL of the same solid with its
adaptive layers (0.2 mm +- 0.1, its defaults otherwise); its layer count, time
estimate and largest cusp by the same measure are given beside. PrusaSlicer's
variable layer height is made in its GUI (the command line only reads a
profile stored in a 3MF), so it has no row.

    python bench/adaptive.py [--cura-definitions PATH] [MODEL ...]
    python bench/adaptive.py --picture docs/images/adaptive-sphere.png
"""

from __future__ import annotations

import argparse
import math
import re
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from peers import cura_definitions, write_stl  # noqa: E402

from frep import gallery  # noqa: E402
from slicer.cli.mesh import mesh_of  # noqa: E402
from slicer.gcode import format_duration  # noqa: E402
from slicer.pipeline import slice_model  # noqa: E402
from slicer.sample.heights import slope_profile  # noqa: E402
from slicer.sample.layers import slice_layers  # noqa: E402
from slicer.settings.fdm import apply_overrides, load_profile  # noqa: E402

MODELS = ("sphere", "rind", "sphere-spirals")
RUNS = {
    "uniform 0.1": ["layer_height=0.1"],
    "uniform 0.2": ["layer_height=0.2"],
    "adaptive 0.1-0.3": ["adaptive_layers=true", "layer_height_min=0.1",
                         "layer_height_max=0.3"],
}
PROBE = 0.05


def cpu() -> float:
    """CPU seconds of this process and its children, s."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def largest_cusp(profile, base: float, tops: np.ndarray, heights: np.ndarray) -> float:
    """The largest ``h |n_z| / 2`` over the layers but the first (tops above the model's
    bottom ``base``)."""
    return max(h * profile.max_over(base + t - h, base + t) / 2
               for t, h in zip(tops[1:], heights[1:], strict=True))


def sphere_cusp(tops: np.ndarray, heights: np.ndarray, r: float = 10.0) -> float:
    """The largest distance of a stepped ball's printed sides (mid-height sections) from
    the analytic sphere, over the layers but the first."""
    worst = 0.0
    for t, h in zip(tops[1:], heights[1:], strict=True):
        a, b = t - h - r, t - r
        rho = math.sqrt(max(r * r - ((a + b) / 2) ** 2, 0.0))
        worst = max(worst, *(abs(math.hypot(rho, z) - r) for z in (a, b)))
    return worst


def cura_layers(stl: Path, folder: Path, definitions: Path) -> tuple[np.ndarray, float] | None:
    """CuraEngine's adaptive layer tops (mm above the bed) and its time estimate, s."""
    cura = shutil.which("CuraEngine")
    if cura is None:
        return None
    out = folder / "cura.gcode"
    s = {"machine_width": 250, "machine_depth": 210, "machine_height": 210,
         "machine_gcode_flavor": "RepRap (Marlin/Sprinter)", "layer_height": 0.2,
         "layer_height_0": 0.2, "line_width": 0.45, "wall_line_width_0": 0.45,
         "wall_line_width_x": 0.45, "skin_line_width": 0.45, "infill_line_width": 0.45,
         "wall_line_count": 2, "infill_sparse_density": 20, "infill_line_distance": 2.25,
         "adaptive_layer_height_enabled": "true", "adaptive_layer_height_variation": 0.1,
         "adaptive_layer_height_variation_step": 0.01, "adaptive_layer_height_threshold": 0.2,
         "adhesion_type": "none", "support_enable": "false"}
    cmd = [cura, "slice", "-j", str(definitions)]
    for key, value in s.items():
        cmd += ["-s", f"{key}={value}"]
    cmd += ["-e0", "-s", "machine_nozzle_size=0.4", "-s", "material_diameter=1.75", "-l",
            str(stl), "-s", "center_object=true", "-o", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=3600, check=False)
    if r.returncode != 0 or not out.is_file():
        return None
    text = out.read_text()
    zs, z, first = [], 0.0, None  # each layer's height: that of its first extrusion
    for line in text.splitlines():
        if line.startswith(";LAYER:"):
            if first is not None:
                zs.append(first)
            first = None
        m = re.match(r"G[01] .*Z([-\d.]+)", line)
        if m:
            z = float(m.group(1))
        if first is None and re.match(r"G1 .*X.*E[\d.]", line):
            first = z
    if first is not None:
        zs.append(first)
    # The header's ;TIME: is written before the print is known; the last elapsed mark is it.
    elapsed = [float(v) for v in re.findall(r";TIME_ELAPSED:([\d.]+)", text)]
    return np.array(sorted(set(zs))), max(elapsed) if elapsed else float("nan")


def bench(name: str, definitions: Path | None) -> None:
    shape = gallery.get(name).build()
    base_prof = apply_overrides(load_profile("prusa-mk3s"), ["skirt_loops=0", "thumbnails=''"])
    m = base_prof.machine
    stack = slice_layers(shape, layer_height=0.2, pitch=0.5, bed=(m.bed_x, m.bed_y, m.max_z))
    z0 = -stack.placement.offset[2]
    top = stack.height
    profile = slope_profile(shape, shape.bbox, z0, z0 + top, PROBE)
    print(f"\n{name} ({top:.1f} mm tall)")
    print(f"{'':24}{'layers':>8}{'print time':>14}{'largest cusp':>14}{'CPU s':>9}{'ratio':>7}")
    rows = []
    for label, sets in RUNS.items():
        prof = apply_overrides(base_prof, sets)
        c0 = cpu()
        result = slice_model(shape, prof)
        dt = cpu() - c0
        tops = np.array([p.z for p in result.toolpaths.layers])
        heights = np.array([p.height for p in result.toolpaths.layers])
        exact = f" ({sphere_cusp(tops, heights):.3f})" if name == "sphere" else ""
        rows.append((label, len(tops), result.gcode.stats.time_s,
                     largest_cusp(profile, z0, tops, heights), exact, dt))
    ref = next(r[5] for r in rows if r[0] == "uniform 0.2")
    for label, count, time_s, cusp, exact, dt in rows:
        print(f"{label:24}{count:>8}{format_duration(time_s):>14}{cusp:>9.3f}{exact:>5}"
              f"{dt:>9.1f}{dt / ref:>7.2f}")
    if definitions is None:
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        mesh = mesh_of(shape, 0.2)
        stl = folder / f"{name}.stl"
        write_stl(stl, np.asarray(mesh.vertices), np.asarray(mesh.faces))
        got = cura_layers(stl, folder, definitions)
    if got is None:
        print(f"{'CuraEngine adaptive':24}  failed or not installed")
        return
    tops, time_s = got
    heights = np.diff(np.concatenate([[0.0], tops]))
    print(f"{'CuraEngine adaptive':24}{len(tops):>8}{format_duration(time_s) + '*':>14}"
          f"{largest_cusp(profile, z0, tops, heights):>9.3f}"
          f"{(f' ({sphere_cusp(tops, heights):.3f})' if name == 'sphere' else ''):>5}")
    print(f"{'':24}* CuraEngine's own estimate, at its own speeds; first tops "
          f"{', '.join(f'{t:.2f}' for t in tops[:4])} mm")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=list(MODELS))
    parser.add_argument("--cura-definitions", help="fdmprinter.def.json or its folder")
    parser.add_argument("--picture", metavar="PNG",
                        help="only draw the ball's adaptive layers (side view) into PNG")
    args = parser.parse_args()
    if args.picture:
        sphere_picture(Path(args.picture))
        return
    definitions = cura_definitions(args.cura_definitions)
    print("largest cusp: h |n_z| / 2 from the exact normals (for the ball, the analytic "
          "distance in brackets), mm; CPU s includes child processes")
    for name in args.models:
        bench(name, definitions)


def _colour(h: float, lo: float, hi: float) -> tuple[int, int, int]:
    """Blue (thinnest) to orange (thickest)."""
    t = min(max((h - lo) / max(hi - lo, 1e-9), 0.0), 1.0)
    return (int(40 + 215 * t), int(90 + 60 * t), int(200 - 170 * t))


def sphere_picture(path: Path) -> None:
    """A side view of the ball's adaptive layers (0.05-0.3 mm, cusp 0.02 mm): each layer
    as its printed step coloured by height, the height against z beside it, and the
    uniform 0.2 mm steps for comparison."""
    from PIL import Image, ImageDraw

    from slicer.sample.heights import AdaptiveLayers, adaptive_tops

    r, s = 10.0, 24.0  # mm, px per mm
    ball = gallery.get("sphere").build()
    spec = AdaptiveLayers(0.05, 0.3, 0.02, 1.5)
    tops, heights = adaptive_tops(ball, ball.bbox, -r, r, spec, 0.2)
    uni = [0.2 * (k + 1) for k in range(100)]
    w, h, pad = 1010, int(2 * r * s) + 90, 30
    img = Image.new("RGB", (w, h), (255, 255, 255))
    d = ImageDraw.Draw(img)
    base = h - 40

    def steps(x0: float, layer_tops: list[float], hs: list[float], coloured: bool) -> None:
        for t, lh in zip(layer_tops, hs, strict=True):
            mid = t - lh / 2 - r
            rho = math.sqrt(max(r * r - mid * mid, 0.0))
            fill = _colour(lh, 0.05, 0.3) if coloured else (200, 200, 200)
            edge = tuple(int(c * 0.75) for c in fill)  # each layer's top, a shade darker
            d.rectangle([x0, base - t * s, x0 + rho * s, base - (t - lh) * s], fill=fill,
                        outline=edge)
        arc = [(x0 + math.sqrt(max(r * r - (z / 10 - r) ** 2, 0)) * s, base - z / 10 * s)
               for z in range(0, 201)]
        d.line(arc, fill=(0, 0, 0), width=1)

    steps(pad, uni, [0.2] * 100, False)
    d.text((pad, 8), f"uniform 0.2 mm: {len(uni)} layers", fill=(0, 0, 0))
    x1 = pad + r * s + 60
    steps(x1, tops, heights, True)
    d.text((x1, 8), f"adaptive 0.05-0.3 mm, cusp 0.02 mm: {len(tops)} layers", fill=(0, 0, 0))
    x2, pw = x1 + r * s + 70, 240  # height against z
    for k, v in enumerate((0.05, 0.3)):
        d.rectangle([x1 + 150, 26 + 12 * k, x1 + 160, 36 + 12 * k], fill=_colour(v, 0.05, 0.3))
        d.text((x1 + 166, 25 + 12 * k), f"{v:g} mm", fill=(0, 0, 0))
    d.line([(x2, base), (x2 + pw, base)], fill=(0, 0, 0))
    d.line([(x2, base), (x2, base - 2 * r * s)], fill=(0, 0, 0))
    for v in (0.05, 0.1, 0.2, 0.3):
        x = x2 + v / 0.3 * pw
        d.line([(x, base), (x, base + 4)], fill=(0, 0, 0))
        d.text((x - 10, base + 6), f"{v:g}", fill=(0, 0, 0))
    d.text((x2 + 40, base + 20), "layer height, mm", fill=(0, 0, 0))
    d.text((x2 + 6, 24), "layer height against z (0 to 20 mm)", fill=(0, 0, 0))
    pts = []
    for t, lh in zip(tops, heights, strict=True):
        pts += [(x2 + lh / 0.3 * pw, base - (t - lh) * s), (x2 + lh / 0.3 * pw, base - t * s)]
    d.line(pts, fill=(200, 60, 30), width=2)
    img.save(path)


if __name__ == "__main__":
    main()
