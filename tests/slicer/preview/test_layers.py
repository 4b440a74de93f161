"""Layer previews: sizes, colours inside the footprint, nothing outside it."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import frep
from slicer.gcode.read import read_extrusions
from slicer.pipeline import slice_model
from slicer.preview.layers import BACKGROUND, COLOURS, draw_layer, parse_layer_spec
from slicer.settings.fdm import load_profile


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


def _one_layer(moves: str) -> str:
    return ";LAYER_CHANGE\n;Z:0.2\n;HEIGHT:0.2\nG1 Z0.2 F600\nG1 X10 Y0\n" + moves


@pytest.mark.parametrize(("annotation", "category"), [
    ("Support material", "Support"), ("Support material interface", "Support interface"),
    ("Bridge infill", "Bridge"), ("SUPPORT", "Support"), ("SUPPORT-INTERFACE",
                                                          "Support interface"),
    ("Internal Bridge", "Bridge"), ("Outer wall", "External perimeter"),
])
def test_support_and_bridge_reach_the_legend(annotation, category):
    from slicer.preview.layers import TRAVEL, legend_rows

    (layer,) = read_extrusions(_one_layer(f";TYPE:{annotation}\nG1 X20 Y0 E1\n"))
    assert layer.categories == (category,)
    rows = legend_rows(layer.categories, travel=True)
    assert rows == [(category, COLOURS[category]), ("Travel", TRAVEL)]
    assert legend_rows(layer.categories, travel=False) == [(category, COLOURS[category])]


def test_bitmap_stack_preview_draws_layers_to_scale(tmp_path):
    import json
    import zipfile

    from slicer.cli.preview import write_bitmap_previews

    stack = tmp_path / "ball.zip"
    r = subprocess.run([sys.executable, "-m", "slicer", "slice", "gallery:sphere", "-p",
                        "sls-generic", "-o", str(stack)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with zipfile.ZipFile(stack) as zf:
        manifest = json.loads(zf.read("manifest.json"))
    mid = len(manifest["layers"]) // 2
    entry = manifest["layers"][mid]
    size = 300
    (out,) = write_bitmap_previews(stack, tmp_path / "mid.png", str(mid), size)
    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape == (size, size, 3)
    solid = np.all(img == COLOURS["External perimeter"], axis=2)
    w, h = manifest["image_size_px"]
    mm_px = (size - 60) / max(w, h) / manifest["pixel_pitch_mm"]
    assert solid.sum() / mm_px ** 2 == pytest.approx(entry["area_mm2"], rel=0.03)
    assert entry["area_mm2"] == pytest.approx(math.pi * (100 - (entry["z_sampled_mm"] - 10) ** 2),
                                              rel=0.02)
    folder = tmp_path / "layers"
    written = write_bitmap_previews(stack, folder, "0,5", 120)
    assert [p.name for p in written] == ["layer_0000.png", "layer_0005.png"]


def test_slice_writes_layer_previews_beside_the_gcode(tmp_path):
    run = [sys.executable, "-m", "slicer", "slice", "gallery:sphere"]
    gcode, folder = tmp_path / "s.gcode", tmp_path / "previews"
    r = subprocess.run([*run, "-o", str(gcode), "--preview", str(folder),
                        "--preview-layers", "0-2", "--preview-size", "300",
                        "--set", "thumbnails=''"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in folder.iterdir())
    assert names == ["layer_0000.png", "layer_0001.png", "layer_0002.png"]
    assert Image.open(folder / names[0]).size[1] == 300
    bad = subprocess.run([*run, "-o", str(tmp_path / "t.gcode"), "--preview", str(folder),
                          "--preview-layers", "3-1"], capture_output=True, text=True)
    assert bad.returncode == 1 and "--preview-layers 3-1" in bad.stderr
    assert not (tmp_path / "t.gcode").exists()
