"""Bitmap stacks: layers match the analytic sections, pruning changes nothing, bytes repeat."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from PIL import Image

import frep
from frep import gallery
from slicer.raster import apply_raster_overrides, load_raster_profile, slice_raster
from slicer.raster.bitmap import Grid, Rasterizer, coverage

R = 4.0


def _stack(tmp_path, shape, *sets, antialias=False, name="s.zip"):
    prof = apply_raster_overrides(load_raster_profile("sls-generic"), list(sets))
    out = tmp_path / name
    slice_raster(shape, prof, out, antialias=antialias)
    with zipfile.ZipFile(out) as z:
        man = json.loads(z.read("manifest.json"))
        imgs = [Image.open(io.BytesIO(z.read(layer["file"]))) for layer in man["layers"]]
    return out, man, imgs


def _centres(man):
    """Pixel-centre coordinates of the images (row 0 at +y), bed frame."""
    p = man["pixel_pitch_mm"]
    w, h = man["image_size_px"]
    x0, y0 = man["origin_mm"]
    xs = x0 + (np.arange(w) + 0.5) * p
    ys = y0 + (np.arange(h)[::-1] + 0.5) * p
    return np.meshgrid(xs, ys)


@pytest.mark.parametrize("tile", [0, 16])
def test_sphere_layers_match_the_analytic_disc(tmp_path, tile):
    _, man, imgs = _stack(tmp_path, frep.sphere(R), f"tile={tile}")
    p = man["pixel_pitch_mm"]
    cx, cy, cz = man["model_offset_mm"]
    gx, gy = _centres(man)
    dist = np.hypot(gx - cx, gy - cy)
    assert man["layer_count"] == len(imgs) == round(2 * R / man["layer_height_mm"])
    for layer, img in zip(man["layers"], imgs, strict=True):
        assert img.mode == "1" and list(img.size) == man["image_size_px"]
        got = np.asarray(img, dtype=bool)
        z = layer["z_sampled_mm"] - cz
        rz = np.sqrt(max(R * R - z * z, 0.0))
        disc = dist <= rz
        iou = (got & disc).sum() / max((got | disc).sum(), 1)
        assert iou >= 0.995, (layer["index"], iou)
        wrong = got != disc
        assert np.all(np.abs(dist[wrong] - rz) <= p), layer["index"]


def test_antialiased_grey_sums_give_the_section_area(tmp_path):
    _, man, imgs = _stack(tmp_path, frep.sphere(R), antialias=True)
    p = man["pixel_pitch_mm"]
    cx, cy, cz = man["model_offset_mm"]
    gx, gy = _centres(man)
    dist = np.hypot(gx - cx, gy - cy)
    for layer, img in zip(man["layers"], imgs, strict=True):
        assert img.mode == "L"
        a = np.asarray(img).astype(float)
        z = layer["z_sampled_mm"] - cz
        rz = np.sqrt(R * R - z * z)
        area = a.sum() / 255 * p * p
        # Straight-edge coverage on a circle: the error is far below a pixel per edge pixel.
        assert area == pytest.approx(np.pi * rz * rz, abs=0.02 * 2 * np.pi * rz * p)
        grey = (a > 0) & (a < 255)
        assert np.all(np.abs(dist[grey] - rz) <= p)
        assert np.array_equal(a >= 128, dist <= rz)


def test_manifest_and_deterministic_bytes(tmp_path):
    model = frep.torus(6, 2)
    a, man, imgs = _stack(tmp_path, model, "layer_height=0.2", name="a.zip")
    b, _, _ = _stack(tmp_path, model, "layer_height=0.2", name="b.zip")
    assert a.read_bytes() == b.read_bytes()
    assert man["pixel_pitch_mm"] == 0.05 and man["layer_height_mm"] == 0.2
    assert man["layer_count"] == 20 and len(man["layers"]) == 20
    assert [layer["z_mm"] for layer in man["layers"]] == pytest.approx(
        [0.2 * (i + 1) for i in range(20)])
    assert [layer["z_sampled_mm"] for layer in man["layers"]] == pytest.approx(
        [0.2 * (i + 0.5) for i in range(20)])
    w, h = man["image_size_px"]
    # The torus (outer radius 8) sits centred in the 340 mm area, one empty pixel around.
    assert (w, h) == (322, 322)
    assert man["origin_mm"] == pytest.approx([170 - 8.05, 170 - 8.05])
    with zipfile.ZipFile(a) as z:
        assert {i.date_time for i in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        assert z.namelist()[-1] == "manifest.json"


@pytest.mark.parametrize("name", ["csg", "day-and-night-solid"])
@pytest.mark.parametrize("antialias", [False, True])
def test_tile_pruning_changes_no_pixel(name, antialias):
    shape = gallery.get(name).build()
    b = shape.bbox
    grid = Grid(b.lo[0] - 0.1, b.lo[1] - 0.1, 0.1, int(b.size[0] / 0.1) + 2,
                int(b.size[1] / 0.1) + 2)
    pruned = Rasterizer(shape, antialias=antialias, tile=8)
    dense = Rasterizer(shape, antialias=antialias, tile=0)
    for z in np.linspace(b.lo[2], b.hi[2], 5)[1:-1]:
        a = pruned.layer(grid, z).astype(int)
        c = dense.layer(grid, z).astype(int)
        if not antialias:
            assert np.array_equal(a, c)
        else:
            # A pixel whose whole square is proven full or empty is exact; the estimate
            # from f / |grad f| may differ there by a grey level or two, never more.
            diff = a != c
            assert np.all(np.isin(a[diff], (0, 255))) and np.all(np.abs(a - c) <= 2)
            assert diff.mean() < 1e-3
    assert pruned.stats.evaluated < dense.stats.evaluated
    assert pruned.stats.tiles_full + pruned.stats.tiles_empty > 0


@seed(7)
@settings(max_examples=60, deadline=None)
@given(st.floats(-1.2, 1.2), st.floats(0, 2 * np.pi))
def test_coverage_is_the_area_under_a_straight_edge(d, theta):
    nx, ny = np.cos(theta), np.sin(theta)
    u = (np.arange(200) + 0.5) / 200 - 0.5
    px, py = np.meshgrid(u, u)
    # Inside: points whose distance to the edge along -n is below d from the centre.
    brute = np.mean(px * nx + py * ny <= d)
    got = coverage(np.array([d]), np.array([nx]), np.array([ny]))[0]
    assert got == pytest.approx(brute, abs=0.012)


def test_keep_position_keeps_model_coordinates(tmp_path):
    model = frep.box((10, 6, 2), center=(30, 40, 1))
    prof = load_raster_profile("sls-generic")
    out = tmp_path / "k.zip"
    slice_raster(model, prof, out, keep_position=True)
    with zipfile.ZipFile(out) as z:
        man = json.loads(z.read("manifest.json"))
        img = np.asarray(Image.open(io.BytesIO(z.read("layers/00010.png"))), dtype=bool)
    assert man["model_offset_mm"] == [0, 0, 0] and man["layer_count"] == 20
    gx, gy = _centres(man)
    assert gx[img].min() == pytest.approx(25.025) and gx[img].max() == pytest.approx(34.975)
    assert gy[img].min() == pytest.approx(37.025) and gy[img].max() == pytest.approx(42.975)


@pytest.mark.parametrize("antialias", [False, True])
def test_a_prism_is_drawn_once_and_every_layer_is_its_disc(tmp_path, antialias):
    # A cylinder is a disc between z caps: one image for every layer, the analytic disc.
    from slicer.sample.prisms import profile_layers

    cyl = frep.cylinder(R, 2.0)
    assert all(profile_layers(cyl, [-0.9, 0.0, 0.9]))
    out, man, imgs = _stack(tmp_path, cyl, antialias=antialias)
    with zipfile.ZipFile(out) as z:
        pngs = [z.read(layer["file"]) for layer in man["layers"]]
    assert len(pngs) == 20 and len(set(pngs)) == 1
    p = man["pixel_pitch_mm"]
    cx, cy, _ = man["model_offset_mm"]
    gx, gy = _centres(man)
    inside = np.hypot(gx - cx, gy - cy) <= R
    a = np.asarray(imgs[0]).astype(float) / (255.0 if antialias else 1.0)
    assert np.array_equal(a >= 0.5, inside)
    assert a.sum() * p * p == pytest.approx(np.pi * R * R, rel=0.01)
