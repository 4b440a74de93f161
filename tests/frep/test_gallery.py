"""Gallery models: registered, inside the build volume, plausible volumes, slice cleanly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from frep import gallery
from frep.escher import day_and_night, day_and_night_solid, rind, sphere_spirals
from frep.escher.outlines import BIRD, LIZARD, SQUARE
from frep.escher.reptiles import BLOCK
from frep.escher.rind import head, skin
from frep.shape import Shape
from slicer.sample.layers import slice_layers

ESCHER = ["day-and-night", "day-and-night-solid", "reptile-relief", "sphere-spirals", "rind"]
BED = (250.0, 210.0, 210.0)
#: Coarse in-plane pitch per model, to keep the slicing tests fast.
PITCH = {"day-and-night": 0.5, "day-and-night-solid": 0.5, "reptile-relief": 0.4}
#: Programs that carry a symbolic gradient (the normalised morph) are longer.
TAPE_LIMIT = {"day-and-night": 1500, "day-and-night-solid": 1500}


def grid_volume(shape: Shape, pitch: float) -> float:
    b = shape.bbox
    assert b is not None
    axes = [np.arange(lo + pitch / 2, hi, pitch) for lo, hi in zip(b.lo, b.hi, strict=True)]
    total = 0
    for z in axes[2]:
        gx, gy = np.meshgrid(axes[0], axes[1])
        v = shape.evaluate(np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, z)])
        total += int((v >= 0).sum())
    return total * pitch**3


def section_area(shape: Shape, z: float, pitch: float, x0: float = -25, x1: float = 25) -> float:
    xs = np.arange(x0 + pitch / 2, x1, pitch)
    ys = np.arange(-25 + pitch / 2, 25, pitch)
    gx, gy = np.meshgrid(xs, ys)
    v = shape.evaluate(np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, z)])
    return float((v >= 0).sum()) * pitch**2


def test_registry_keeps_the_basic_models() -> None:
    names = gallery.names()
    assert {"sphere", "torus", "csg", *ESCHER} <= set(names)
    assert names == sorted(names)
    with pytest.raises(KeyError):
        gallery.get("no-such-model")


@pytest.mark.parametrize("name", ESCHER)
def test_model_is_documented_cheap_and_fits(name: str) -> None:
    entry = gallery.get(name)
    shape = entry.build()
    assert entry.description and entry.build.__doc__ and "Construction" in entry.build.__doc__
    assert len(shape.tape) < TAPE_LIMIT.get(name, 800)
    assert shape.bbox is not None
    assert all(s <= b for s, b in zip(shape.bbox.size, BED, strict=True))


@pytest.mark.parametrize("outline", [BIRD, LIZARD])
def test_outlines_are_simple_polygons_of_modest_size(outline: list[tuple[float, float]]) -> None:
    assert 30 <= len(outline) <= 80
    assert Polygon(outline).is_valid


def test_day_and_night_tiles_run_from_bird_to_square() -> None:
    tiles = day_and_night(steps=5)
    bird, square = Polygon(BIRD).area, Polygon(SQUARE).area
    assert section_area(tiles, 1.5, 0.2) == pytest.approx(bird, rel=0.02)
    assert section_area(tiles, 1.5, 0.2, 4 * 48 - 25, 4 * 48 + 25) == pytest.approx(square,
                                                                                    rel=0.02)
    vol = grid_volume(tiles, 0.5)
    assert 5 * 3.0 * min(bird, square) * 0.8 < vol < 5 * 3.0 * max(bird, square) * 1.3
    assert day_and_night(steps=3).bbox.hi[0] == pytest.approx(2 * 48 + 22)  # type: ignore[union-attr]


def test_day_and_night_solid_sections() -> None:
    solid = day_and_night_solid()
    assert section_area(solid, 0.05, 0.2) == pytest.approx(Polygon(BIRD).area, rel=0.03)
    assert section_area(solid, 39.95, 0.2) == pytest.approx(Polygon(SQUARE).area, rel=0.03)
    vol = grid_volume(solid, 0.8)
    assert 40 * 0.8 * Polygon(BIRD).area < vol < 40 * 1.2 * Polygon(SQUARE).area


def test_reptile_relief_volume() -> None:
    shape = gallery.get("reptile-relief").build()
    block = BLOCK[0] * BLOCK[1] * BLOCK[2]
    vol = grid_volume(shape, 0.5)
    lizard = Polygon(LIZARD).area
    assert block + 0.3 * lizard < vol < block + 3.0 * lizard * 1.05
    top = shape.evaluate([[0.0, 0.0, 7.9], [0.0, 0.0, 8.1], [45.0, 25.0, 5.2]])
    assert top[0] > 0 > top[1] and top[2] < 0  # 3 mm of relief on the body, none off it


def test_sphere_spirals_volume_between_half_and_full_shell() -> None:
    shape = sphere_spirals()
    full = 4 / 3 * math.pi * (20.0**3 - 18.0**3)
    vol = grid_volume(shape, 0.4)
    assert full / 2 < vol < full
    assert shape.bbox.size[2] == pytest.approx(40.0 - 0.4)  # type: ignore[union-attr]


def test_rind_is_a_partial_shell_of_the_head() -> None:
    h, r = head(), rind()
    assert 55.0 < h.bbox.size[2] < 65.0  # type: ignore[union-attr]
    shell = grid_volume(skin(), 0.6)
    vol = grid_volume(r, 0.6)
    assert 0.35 * shell < vol < 0.8 * shell
    assert 0.8 * 1.6 * 5800 < shell < 1.2 * 1.6 * 5800  # 1.6 mm on the 5800 mm^2 surface


@pytest.mark.parametrize("name", [*ESCHER, "sphere-spirals.hf"])
def test_model_slices(name: str) -> None:
    shape = gallery.get(name).build()
    stack = slice_layers(shape, layer_height=0.4, pitch=PITCH.get(name, 0.3), bed=BED)
    assert stack.layers and all(layer.regions for layer in stack.layers[:3])
    xmin, ymin, xmax, ymax = stack.bounds
    assert 0 <= xmin < xmax <= BED[0] and 0 <= ymin < ymax <= BED[1]
