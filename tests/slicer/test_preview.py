"""Layer previews: sizes, colours inside the footprint, nothing outside it."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import frep
from slicer.gcode_read import read_extrusions
from slicer.pipeline import slice_model
from slicer.preview import BACKGROUND, COLOURS, draw_layer, parse_layer_spec
from slicer.settings import load_profile


@pytest.fixture(scope="module")
def sphere_layers():
    text = slice_model(frep.sphere(10), load_profile("prusa-mk3s")).gcode.text()
    return read_extrusions(text)


def test_layers_are_read_back(sphere_layers):
    assert len(sphere_layers) == 100
    assert [round(l.z, 3) for l in sphere_layers[:3]] == [0.2, 0.4, 0.6]
    assert sphere_layers[-1].z == pytest.approx(20.0)
    assert "Skirt/Brim" in sphere_layers[0].categories


def test_layer_image_colours_lie_in_the_footprint(sphere_layers):
    layer = sphere_layers[50]
    size, margin = 400, 30
    bounds = (125 - 11, 105 - 11, 125 + 11, 105 + 11)
    img = np.asarray(draw_layer(layer, bounds, size, legend=False))
    assert img.shape == (size, size, 3)
    scale = (size - 2 * margin) / 22
    r_model = math.sqrt(100 - (layer.z - 0.1 - 10) ** 2)
    ys, xs = np.nonzero(np.any(img != BACKGROUND, axis=2))
    keep = ys < size - 25  # leave out the scale bar and the label rows
    keep &= ys > 20
    cx = margin + 11 * scale
    r_px = np.hypot(xs[keep] - cx, ys[keep] - (size - margin - 11 * scale))
    assert r_px.max() <= r_model * scale + 2  # nothing drawn outside the section
    ext = np.all(img == COLOURS["External perimeter"], axis=2)
    ey, ex = np.nonzero(ext)
    er = np.hypot(ex - cx, ey - (size - margin - 11 * scale)) / scale
    assert ext.sum() > 100 and np.median(er) == pytest.approx(r_model - 0.225, abs=0.15)


@pytest.mark.parametrize(("spec", "expected"), [
    ("3", [3]), ("1,4", [1, 4]), ("2-4", [2, 3, 4]), ("every:40", [0, 40, 80]),
    ("all", list(range(100))),
])
def test_layer_specs(spec, expected):
    assert parse_layer_spec(spec, 100) == expected


@pytest.mark.parametrize("bad", ["100", "5-2", "every:0", "x"])
def test_bad_layer_specs(bad):
    with pytest.raises(ValueError):
        parse_layer_spec(bad, 100)


def test_preview_cli_contact_sheet_and_folder(tmp_path):
    gcode = tmp_path / "s.gcode"
    run = [sys.executable, "-m", "slicer"]
    subprocess.run([*run, "slice", "gallery:sphere", "-o", str(gcode)], check=True,
                   capture_output=True)
    sheet = tmp_path / "sheet.png"
    r = subprocess.run([*run, "preview", str(gcode), "-o", str(sheet), "--layers", "0,1,2,3",
                        "--size", "200"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert Image.open(sheet).size == (2 * (200 + 150), 2 * 200)
    folder = tmp_path / "layers"
    r = subprocess.run([*run, "preview", str(gcode), "-o", str(folder), "--layers", "5-6"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["layer_0005.png", "layer_0006.png"]
    r = subprocess.run([*run, "preview", str(gcode), "-o", str(sheet), "--layers", "500"],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "does not exist" in r.stderr and "Traceback" not in r.stderr
