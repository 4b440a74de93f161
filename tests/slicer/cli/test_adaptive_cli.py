"""Adaptive layers and graded infill from the command line: summary, fields, errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from slicer.gcode.read import read_moves

PLATE = """plate(x[3], a[1], s[1])
{
  array v[3];
  v = [-15, -15, 0];
  s = [0];
  s[1] = 0.25 + 0.01 * x[1];
  plate = hfBlock(x, v, 30, 30, 1.2);
}
"""
BBOX = "--bbox=-20,-20,-1,20,20,3"
SMALL = ["--set", "top_layers=1", "--set", "bottom_layers=1", "--set", "skirt_loops=0",
         "--set", "thumbnails=''", "--set", "perimeters=1", "--set", "resolution=0.1"]


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "slicer", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_adaptive_summary_gives_the_uniform_count(tmp_path):
    model = tmp_path / "dome.py"
    model.write_text("import frep\nmodel = frep.sphere(4.0)\n")
    out = tmp_path / "dome.gcode"
    r = run("slice", str(model), "-o", str(out), "--set", "adaptive_layers=true", *SMALL,
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    heights = [round(float(line[8:]), 3) for line in text.splitlines()
               if line.startswith(";HEIGHT:")]
    count = text.count(";LAYER_CHANGE")
    assert f"{count} layers (adaptive; 40 at a uniform 0.2 mm)" in r.stdout
    assert count > 40 and max(heights) > 0.2
    assert sorted(heights)[2] == pytest.approx(0.07)  # layer_height_min, the default
    assert min(heights) >= 0.07 / 2 - 0.007  # the top two layers share what is left


def _infill_x(text: str) -> list[float]:
    return [(m.x + m.x0) / 2 for m in read_moves(text)
            if m.feature == "Internal infill" and m.de > 0 for _ in range(round(m.length))]


@pytest.mark.parametrize("how", ["attribute", "profile"])
def test_a_hyperfun_attribute_or_a_profile_grades_the_infill(tmp_path, how):
    (tmp_path / "plate.hf").write_text(PLATE)
    args = ["--set", 'infill_density="attribute:1"']
    if how == "profile":
        (tmp_path / "dens.hf").write_text("d(x[3], a[1]) { d = 0.25 + 0.01 * x[1]; }\n")
        (tmp_path / "graded.toml").write_text('[print]\ninfill_density = "hyperfun:dens.hf"\n')
        args = ["-p", "graded.toml"]
    r = run("slice", "plate.hf", BBOX, "-o", "p.gcode", *args, *SMALL, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    xs = _infill_x((tmp_path / "p.gcode").read_text())
    centre = (min(xs) + max(xs)) / 2
    left = sum(1 for x in xs if x < centre - 7.5)  # density about 0.1 to 0.18 there
    right = sum(1 for x in xs if x > centre + 7.5)  # about 0.33 to 0.4
    assert right / left == pytest.approx(0.36 / 0.14, rel=0.25)


@pytest.mark.parametrize(("sets", "message"), [
    (['infill_density="attribute:1"'], "[print] infill_density: attribute:1 needs a "
                                       "HyperFun model that sets s[1]"),
    (['infill_density="volume:3"'], "--set [print] infill_density: expected a number"),
    (["adaptive_layers=true", "layer_height_min=0.01"],
     "--set [print] layer_height_min: must be at least 0.1 x the nozzle diameter"),
])
def test_bad_fields_are_one_line_errors(tmp_path, sets, message):
    args = [a for s in sets for a in ("--set", s)]
    r = run("slice", "gallery:sphere", "-o", "s.gcode", *args, cwd=tmp_path)
    assert r.returncode == 1 and r.stderr.count("\n") == 1, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())
