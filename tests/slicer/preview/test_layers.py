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


def _radii(layer, cx, cy):
    ends = layer.segments.reshape(-1, 2)
    return np.hypot(ends[:, 0] - cx, ends[:, 1] - cy)


@pytest.mark.parametrize(("move", "cw"), [("G2 X10 Y0 I-10 J0 E5", True),
                                           ("G3 X10 Y0 I-10 J0 E5", False)])
def test_full_circle_arcs_become_chords_on_the_circle(move, cw):
    (layer,) = read_extrusions(_one_layer(move))
    r = _radii(layer, 0.0, 0.0)
    assert r == pytest.approx(10.0, abs=1e-9)
    a, b = layer.segments[:, :2], layer.segments[:, 2:]
    lengths = np.hypot(*(b - a).T)
    assert lengths.sum() == pytest.approx(2 * math.pi * 10, rel=1e-3)
    # Chords stay within the tolerance of the arc: the sagitta of each is small.
    mids = (a + b) / 2
    assert np.hypot(*mids.T).min() >= 10.0 - 0.0101
    turn = a[0, 0] * b[0, 1] - a[0, 1] * b[0, 0]  # sign of the first step's rotation
    assert (turn < 0) == cw
    # E spread over the arc: one width for the whole move, from its full length.
    assert len(set(layer.widths)) == 1


@pytest.mark.parametrize(("move", "centre", "extreme"), [
    # from (10, 0) to (0, 10); ``extreme`` is a point the arc must pass near
    ("G2 X0 Y10 I-10 J0 E1", (0, 0), (0, -10)),   # clockwise: the long way round
    ("G3 X0 Y10 I-10 J0 E1", (0, 0), (7.071, 7.071)),  # counter-clockwise: the quarter
    ("G2 X0 Y10 R10 E1", (10, 10), (2.929, 2.929)),    # R > 0: the shorter arc
    ("G3 X0 Y10 R-10 E1", (10, 10), (20, 10)),         # R < 0: the longer arc
])
def test_partial_arcs_go_the_right_way(move, centre, extreme):
    (layer,) = read_extrusions(_one_layer(move))
    assert _radii(layer, *centre) == pytest.approx(10.0, abs=1e-9)
    ends = layer.segments.reshape(-1, 2)
    assert np.hypot(*(ends - extreme).T).min() < 0.5
    assert layer.segments[0, :2].tolist() == [10.0, 0.0]
    assert layer.segments[-1, 2:].tolist() == [0.0, 10.0]


def test_arc_travel_and_arcs_without_a_centre():
    text = _one_layer("G2 X-10 Y0 I-10 J0\nG1 X-10 Y5 E1\nG3 X0 Y5 E2\n")
    (layer,) = read_extrusions(text)
    arc = layer.travels[1:].reshape(-1, 2)  # after the travel to the arc's start
    assert np.hypot(*arc.T) == pytest.approx(10.0, abs=1e-9) and len(arc) > 20
    assert layer.segments[-1].tolist() == [-10.0, 5.0, 0.0, 5.0]  # no I/J/R: a straight line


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
