"""The command line, run as a user runs it: exit codes, one-line errors, no stray files."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from slicer.gcode.read import read_moves


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "slicer", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_slice_gallery_model_writes_gcode(tmp_path):
    out = tmp_path / "sphere.gcode"
    r = run("slice", "gallery:sphere", "-o", str(out), "--set", "perimeters=3", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "100 layers" in r.stdout and "estimated print time" in r.stdout
    moves = read_moves(out.read_text())
    assert any(m.feature == "External perimeter" for m in moves)
    assert "; perimeters = 3" in out.read_text()
    assert [p.name for p in tmp_path.iterdir()] == ["sphere.gcode"]


def test_lists(tmp_path):
    r = run("profiles", cwd=tmp_path)
    assert r.returncode == 0 and "prusa-mk3s" in r.stdout and "ender3-v2" in r.stdout
    r = run("gallery", cwd=tmp_path)
    assert r.returncode == 0 and "gallery:sphere" in r.stdout and "gallery:csg" in r.stdout


def test_python_model_and_keep_position(tmp_path):
    model = tmp_path / "m.py"
    model.write_text("import frep\nmodel = frep.box((10, 10, 4), center=(30, 40, 2))\n")
    out = tmp_path / "m.gcode"
    r = run("slice", str(model), "-o", str(out), "--keep-position", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    xs = [m.x for m in read_moves(out.read_text())
          if m.feature == "External perimeter" and m.de > 0]
    assert min(xs) == pytest.approx(25.225, abs=0.01) and max(xs) == pytest.approx(34.775,
                                                                                    abs=0.01)


BAD = {
    "unknown model": (["gallery:nope"], "unknown gallery model 'nope'"),
    "missing file": (["nofile.py"], "no such model file"),
    "unknown profile": (["gallery:sphere", "-p", "nope"], "unknown profile 'nope'"),
    "unknown setting": (["gallery:sphere", "--set", "colour=red"], "--set colour: unknown key"),
    "out of range": (["gallery:sphere", "--set", "infill_density=2"],
                     "infill_density: must be at most 1"),
    "wrong type": (["gallery:sphere", "--set", "perimeters=two"], "expected an integer"),
    "raising model": (["raises.py"], "raises.py: the model file raised ZeroDivisionError"),
    "no model": (["empty.py"], "empty.py: defines no 'model'"),
    "not a shape": (["number.py"], "'model' is an int, not a frep shape"),
    "too large": (["huge.py"], "the build volume is 250 mm"),
    "wider than the bed": (["wide.py"], "does not fit the bed"),
    "reaches its box": (["clipped.py"], "reaches its bounding box"),
    "unbounded": (["unbounded.py"], "unbounded"),
    "bad profile file": (["gallery:sphere", "-p", "bad.toml"],
                         "bad.toml [print] perimeters: must be at most 50"),
    "unknown profile key": (["gallery:sphere", "-p", "typo.toml"],
                            "typo.toml [speed] travle: unknown key"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_gives_one_line_error(tmp_path, case):
    (tmp_path / "raises.py").write_text("x = 1 / 0\n")
    (tmp_path / "empty.py").write_text("import frep\n")
    (tmp_path / "number.py").write_text("model = 3\n")
    (tmp_path / "huge.py").write_text("import frep\nmodel = frep.sphere(400)\n")
    (tmp_path / "wide.py").write_text("import frep\nmodel = frep.box((255, 30, 5))\n")
    (tmp_path / "clipped.py").write_text(
        "import frep\nmodel = frep.sphere(10).bounded(((-5, -5, -5), (5, 5, 5)))\n")
    (tmp_path / "unbounded.py").write_text("import frep\nmodel = frep.half_space((0, 0, 1))\n")
    (tmp_path / "bad.toml").write_text("[print]\nperimeters = 99\n")
    (tmp_path / "typo.toml").write_text("[speed]\ntravle = 100\n")
    before = set(tmp_path.iterdir())
    args, message = BAD[case]
    r = run("slice", *args, "-o", str(tmp_path / "out.gcode"), cwd=tmp_path)
    assert r.returncode == 1
    assert message in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert set(tmp_path.iterdir()) == before  # nothing half-written
