"""Thumbnails drawn from a slice's layers: analytic answers, the ray-marched picture, G-code."""

from __future__ import annotations

import io
import math
import re
from functools import cache

import numpy as np
import pytest
from PIL import Image

import frep
from frep.shape import Shape
from slicer.pipeline import slice_model
from slicer.preview.render import MODEL_RGB, Render, render_shape, shade
from slicer.preview.stack import render_stack, stack_box
from slicer.preview.thumbnails import read_thumbnails, thumbnail_block, thumbnail_png
from slicer.sample.layers import LayerStack, slice_layers
from slicer.settings.fdm import apply_overrides, load_profile

#: The MK3S profile's thumbnails and the supersampling each gets.
MK3S = ((16, 16, 4), (220, 124, 2))
SHAPES = {
    "sphere": lambda: frep.sphere(10.0),
    "torus": lambda: frep.torus(15.0, 5.0),
    "cube-less-ball": lambda: frep.box((20.0, 20.0, 20.0)) - frep.sphere(13.0),
    # An overhang and a step: planes see the upper box from below only at its edge.
    "overhang": lambda: frep.box((8.0, 8.0, 16.0)) | frep.box((20.0, 6.0, 4.0),
                                                              (4.0, 0.0, 6.0)),
}


@cache
def sliced(name: str) -> tuple[Shape, LayerStack]:
    shape = SHAPES[name]()
    return shape, slice_layers(shape, layer_height=0.2, pitch=0.05, bed=(250.0, 210.0, 210.0),
                               first_layer_height=0.2)


def stack_render(name: str, w: int = 220, h: int = 124, s: int = 2) -> Render:
    shape, layers = sliced(name)
    return render_stack(shape, layers, w, h, "iso", supersample=s, margin=0.04)


def pixel_rgb(r: Render, point: np.ndarray) -> np.ndarray:
    col, row = r.camera.project(np.asarray(point, dtype=float)[None, :])[0]
    return np.asarray(r.image)[int(row), int(col), :3].astype(float)


def facing_rgb(r: Render) -> np.ndarray:
    """The colour of a surface whose normal points straight at the camera."""
    d = np.asarray(r.camera.direction)
    return shade(-d[None, :], d, np.ones(1), MODEL_RGB)[0] * 255


def test_sphere_silhouette_and_centre_are_the_analytic_ones():
    r = stack_render("sphere")
    radius_px = 10.0 / r.camera.pixel
    # The disc's area in pixels (coverage counts partial pixels by their share).
    assert r.coverage.sum() == pytest.approx(math.pi * radius_px ** 2, rel=0.005)
    rows, cols = np.indices(r.coverage.shape) + 0.5
    w = r.coverage / r.coverage.sum()
    centre = r.camera.project(np.zeros((1, 3)))[0]
    assert (cols * w).sum() == pytest.approx(centre[0], abs=0.05)
    assert (rows * w).sum() == pytest.approx(centre[1], abs=0.05)
    # The pixel at the disc's centre: the mean of its rays' shading with the exact normals.
    col, row = (int(v) for v in centre)
    d = np.asarray(r.camera.direction)
    o = r.camera.rays(2)[2 * row:2 * row + 2, 2 * col:2 * col + 2].reshape(-1, 3)
    b = o @ d
    t = -b - np.sqrt(b * b - (o * o).sum(axis=1) + 100.0)  # |o + t d| = 10, the near root
    normals = (o + t[:, None] * d) / 10.0
    expected = shade(normals, d, np.ones(4), MODEL_RGB).mean(axis=0) * 255
    assert pixel_rgb(r, np.zeros(3)) == pytest.approx(expected, abs=1)
    alpha = np.asarray(r.image)[..., 3]
    assert alpha[0, 0] == 0 and alpha[int(centre[1]), int(centre[0])] == 255


def test_torus_extent_and_facing_point_are_the_analytic_ones():
    major, minor = 15.0, 5.0
    r = stack_render("torus")
    right, up = np.asarray(r.camera.right), np.asarray(r.camera.up)
    # The support of a flat torus along a unit vector v: major * |v_xy| + minor * |v|.
    width = 2 * (major * np.hypot(*right[:2]) + minor) / r.camera.pixel
    height = 2 * (major * np.hypot(*up[:2]) + minor) / r.camera.pixel
    assert r.coverage.max(axis=0).sum() == pytest.approx(width, abs=0.5)
    assert r.coverage.max(axis=1).sum() == pytest.approx(height, abs=0.5)
    # The point whose normal is -direction is the torus's nearest to the camera: visible.
    d = np.asarray(r.camera.direction)
    n = -d
    ring = n[:2] / np.hypot(*n[:2])
    point = np.append(major * ring, 0.0) + minor * n
    assert pixel_rgb(r, point) == pytest.approx(facing_rgb(r), abs=3)


@pytest.mark.parametrize(("w", "h", "s"), MK3S)
@pytest.mark.parametrize("name", sorted(SHAPES))
def test_layer_route_draws_what_ray_marching_draws(name, w, h, s):
    shape, layers = sliced(name)
    new = render_stack(shape, layers, w, h, "iso", supersample=s, margin=0.04)
    old = render_shape(shape, w, h, "iso", bed=None, plate=False, shadows=False, supersample=s,
                       margin=0.04, frame=stack_box(layers))
    a, b = (np.asarray(x.image).astype(float) for x in (new, old))
    # Premultiplied, so a colour under zero alpha does not count.
    pa, pb = a[..., :3] * a[..., 3:] / 255, b[..., :3] * b[..., 3:] / 255
    diff = np.abs(pa - pb).max(axis=2)
    assert diff.mean() < 3.5
    assert np.mean(diff > 32) < 0.03
    # Rims thinner than a tenth of a millimetre along the ray (the cube's knife edges
    # round the ball) are found by intervals, not always by samples: a few edge pixels.
    assert new.coverage.sum() == pytest.approx(old.coverage.sum(), rel=0.06)


def test_an_empty_stack_or_a_view_from_below_is_refused():
    shape, layers = sliced("sphere")
    with pytest.raises(ValueError, match="empty"):
        render_stack(shape, LayerStack((), layers.placement, layers.bounds), 16)
    with pytest.raises(ValueError, match="look down"):
        render_stack(shape, layers, 16, view="front")


def test_sliced_gcode_carries_the_layer_thumbnails_and_nothing_else_changes():
    shape = frep.sphere(6.0)
    profile = apply_overrides(load_profile("prusa-mk3s"), ["skirt_loops=0", "top_layers=2",
                                                           "bottom_layers=2"])
    result = slice_model(shape, profile, name="ball")
    text = result.gcode.text()
    thumbs = read_thumbnails(text)
    assert [(w, h) for w, h, _ in thumbs] == [(16, 16), (220, 124)]
    for w, h, data in thumbs:
        assert data == thumbnail_png(shape, w, h, result.layers)
        with Image.open(io.BytesIO(data)) as img:
            assert img.format == "PNG" and img.size == (w, h)
            alpha = np.asarray(img.convert("RGBA"))[..., 3]
        assert alpha[0, 0] == 0 and alpha[h // 2, w // 2] == 255
    # The block is all the thumbnails change: the ray-marched one in its place gives
    # the same file around it.
    block = thumbnail_block(shape, [(16, 16), (220, 124)], result.layers)
    marched = thumbnail_block(shape, [(16, 16), (220, 124)])
    assert text.startswith(block) and marched != block
    without = re.sub(r";\n; thumbnail begin .*?; thumbnail end\n;\n", "", text, flags=re.S)
    assert without == text[len(block):]
