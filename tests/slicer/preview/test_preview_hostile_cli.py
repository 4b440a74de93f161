"""Hostile G-code and options for ``preview``, ``print`` and ``slice --preview``: one line each."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from slicer.preview.layers import MAX_SHEET_PIXELS, parse_layer_spec, sheet_cell_size

GCODE = "G28\nM83\n;LAYER:0\n;TYPE:Perimeter\n{line}\nG1 X10 Y0 E0.5 F1200\nG1 X10 Y10 E0.5\n"


def run(args: list[str], cwd: Path, **env: str) -> subprocess.CompletedProcess[str]:
    """``frepslice ARGS`` in ``cwd`` (60 s at most), with ``env`` added to the environment."""
    return subprocess.run([sys.executable, "-m", "slicer", *args], cwd=cwd, text=True,
                          capture_output=True, timeout=60,
                          env={**os.environ, **env})


def one_error(proc: subprocess.CompletedProcess[str], text: str) -> None:
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert proc.stderr.count("\n") == 1 and text in proc.stderr, proc.stderr


@pytest.mark.parametrize(("line", "error"), [
    (";WIDTH:abc", None), (";WIDTH:nan", None), (";WIDTH:1e300", None), (";HEIGHT:", None),
    (";HEIGHT:nan", None), ("G2 X0 Y0 I100000000000000000 E1", None),
    ("G2 X0 Y0 I10000000000000 E1", None), (";LAYER:" + "9" * 5000, None),
    ("G1 X" + "9" * 400 + " E1", "t.gcode:5: X is not a finite number in 'G1 X999"),
    ("G1 X10000000 E1", "t.gcode:5: X is beyond 1e+06 mm in 'G1 X10000000 E1'"),
])
def test_preview_of_hostile_gcode(tmp_path: Path, line: str, error: str | None) -> None:
    (tmp_path / "t.gcode").write_text(GCODE.format(line=line))
    proc = run(["preview", "t.gcode", "-o", "t.png", "--layers", "all"], tmp_path)
    if error is None:
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr[-2000:]
        assert (tmp_path / "t.png").stat().st_size > 0
    else:
        one_error(proc, error)
        assert not (tmp_path / "t.png").exists()


@pytest.mark.parametrize(("args", "error"), [
    (["--size", "0"], "--size 0: must be 64..8192 px (got 0)"),
    (["--size=-5"], "--size -5: must be 64..8192 px (got -5)"),
    (["--size", "200000"], "--size 200000: must be 64..8192 px (got 200000)"),
    (["--layers", "0-100000000000"], "--layers 0-100000000000: layer 100000000000 does not "
                                     "exist (layers 0..2)"),
    (["--layers", "9" * 5000], "is not a layer N or a range A-B"),
])
def test_preview_options_are_checked(tmp_path: Path, args: list[str], error: str) -> None:
    (tmp_path / "t.gcode").write_text("M83\n" + "".join(
        f";LAYER:{i}\nG1 X{i % 2} Y1 E1\n" for i in range(3)))
    one_error(run(["preview", "t.gcode", "-o", "t.png", *args], tmp_path), error)


def test_preview_reads_at_most_its_layer_cap(tmp_path: Path) -> None:
    (tmp_path / "t.gcode").write_text("M83\n" + "".join(
        f";LAYER:{i}\nG1 X{i % 2} Y1 E1\n" for i in range(30)))
    one_error(run(["preview", "t.gcode", "-o", "t.png"], tmp_path, FREPSLICE_PREVIEW_LAYERS="20"),
              "t.gcode: more than 20 layers; a preview reads at most 20 "
              "(FREPSLICE_PREVIEW_LAYERS=N raises it)")
    proc = run(["preview", "t.gcode", "-o", "t.png", "--layers", "all", "--size", "4000"],
               tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "note: 30 layers drawn" in proc.stdout


def test_slice_preview_options_are_checked_before_slicing(tmp_path: Path) -> None:
    one_error(run(["slice", "gallery:sphere", "-o", "s.gcode", "--preview", "p",
                   "--preview-size", "200000"], tmp_path), "--preview-size 200000: must be")
    one_error(run(["slice", "gallery:sphere", "-o", "s.gcode", "--preview", "p",
                   "--preview-layers", "0-x"], tmp_path), "--preview-layers 0-x: '0-x' is not")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize(("line", "error"), [
    (";LAYER:" + "9" * 5000, "port /dev/ttyNOPE7 not found"),
    ("G1 X" + "9" * 400 + " E1", "t.gcode:5: a command of 407 characters; printers read at "
                                  "most 96"),
    ("G" + "1" * 5000, "t.gcode:5: a command of 5001 characters"),
    ("; estimated printing time (normal mode) = " + "9" * 400 + "d", "port /dev/ttyNOPE7"),
])
def test_print_reads_hostile_gcode_before_the_port(tmp_path: Path, line: str, error: str) -> None:
    (tmp_path / "t.gcode").write_text(GCODE.format(line=line))
    proc = run(["print", "t.gcode", "--port", "/dev/ttyNOPE7"], tmp_path)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert error in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr


def test_layer_specs_are_checked_without_listing_them() -> None:
    assert parse_layer_spec("0-3,2,1", 10) == [0, 1, 2, 3]
    assert parse_layer_spec("0-100000000000", None) == []  # the syntax only
    with pytest.raises(ValueError, match="layer 100000000000 does not exist"):
        parse_layer_spec("0-100000000000", 10)
    with pytest.raises(ValueError, match="layer 20 does not exist"):
        parse_layer_spec("20-30", 10)


def test_contact_sheet_cells_shrink_to_the_pixel_cap() -> None:
    assert sheet_cell_size(4, 800) == 800
    cell = sheet_cell_size(2000, 800)
    assert 64 <= cell < 800
    with pytest.raises(ValueError, match="do not fit a contact sheet"):
        sheet_cell_size(MAX_SHEET_PIXELS // 1000, 800)


@pytest.mark.parametrize(("manifest", "message"), [
    ([1, 2], "manifest format 'list', not frepslice-bitmap-stack"),
    ({"format": "frepslice-bitmap-stack", "pixel_pitch_mm": 0, "layers": []},
     "pixel_pitch_mm must be a number in (0, 10] mm (got 0)"),
    ({"format": "frepslice-bitmap-stack", "pixel_pitch_mm": float("nan"), "layers": []},
     "pixel_pitch_mm must be a number"),
    ({"format": "frepslice-bitmap-stack", "pixel_pitch_mm": 0.05, "layers": 5},
     "layers must be a list"),
    ({"format": "frepslice-bitmap-stack", "pixel_pitch_mm": 0.05,
      "layers": [{"file": "a.png", "index": 10 ** 30, "z_mm": 0.1}]}, "layer 0 must have"),
])
def test_bitmap_stack_manifests_are_checked(manifest: object, message: str) -> None:
    from slicer.preview.layers import stack_layers

    with pytest.raises(ValueError) as err:
        stack_layers(manifest)
    assert message in str(err.value)
    good = {"format": "frepslice-bitmap-stack", "pixel_pitch_mm": 0.05,
            "layers": [{"file": "a.png", "index": 0, "z_mm": 0.1}]}
    assert stack_layers(good) == (0.05, [("a.png", 0, 0.1)])
