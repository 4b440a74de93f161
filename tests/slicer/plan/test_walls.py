"""Walls: perimeter widths and order, seams, thin walls, gap fill, small features, brim."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frep
from slicer.plan.toolpaths import Feature
from tests.helpers.slicing import assert_flow, assert_inside, slice_with

def _bed_centre(prof):
    return prof.machine.bed_x / 2, prof.machine.bed_y / 2


@pytest.mark.parametrize("outer", [0.45, 0.6])
def test_external_width_and_perimeter_count(outer):
    prof, result, moves = slice_with(frep.box((20, 20, 2)), f"external_perimeter_width={outer}",
                                     "perimeters=3")
    cx, cy = _bed_centre(prof)
    ext = [m for m in moves if m.feature == "External perimeter" and m.de > 0 and m.layer == 5]
    assert ext and all(m.width == pytest.approx(outer, abs=1e-3) for m in ext)
    # The external loop's centre line is half its own width inside the 20 mm square.
    xs = [abs(m.x - cx) for m in ext] + [abs(m.y - cy) for m in ext]
    assert max(xs) == pytest.approx(10 - outer / 2, abs=0.02)
    for plan in result.toolpaths.layers:
        for isl in plan.islands:
            kinds = [p.feature for p in isl.paths if p.closed]
            assert kinds.count(Feature.EXTERNAL_PERIMETER) == 1
            assert kinds.count(Feature.PERIMETER) == 2
    assert_flow(moves, prof)
    assert_inside(result, moves)


@pytest.mark.parametrize("order", ["internal-first", "external-first"])
def test_wall_order(order):
    _, result, _ = slice_with(frep.box((10, 10, 1)), f"wall_order={order}")
    for plan in result.toolpaths.layers:
        loops = [p.feature for p in plan.islands[0].paths if p.closed]
        first = Feature.EXTERNAL_PERIMETER if order == "external-first" else Feature.PERIMETER
        assert loops[0] is first


@pytest.mark.parametrize("seam", ["aligned", "rear", "nearest", "random"])
def test_seams(seam):
    prof, result, _ = slice_with(frep.cylinder(5, 4), f"seam={seam}")
    starts = np.array([[p.points[0] for p in plan.islands[0].paths
                        if p.feature is Feature.EXTERNAL_PERIMETER][0]
                       for plan in result.toolpaths.layers])
    cx, cy = _bed_centre(prof)
    spread = np.ptp(starts, axis=0).max()
    if seam == "rear":
        assert np.all(starts[:, 1] - cy > 4.5)  # the back of the cylinder
    if seam in ("rear", "aligned"):
        assert spread < 0.5  # a straight seam line up the wall
    if seam == "random":
        assert spread > 3.0


@pytest.mark.parametrize("thickness", [0.35, 0.6, 0.8])
def test_thin_walls_are_printed_at_their_width(thickness):
    fin = frep.box((thickness, 20, 2))
    prof, result, moves = slice_with(fin)
    for layer in range(1, 9):
        lines = [m for m in moves if m.layer == layer and m.de > 0]
        assert lines, layer
        thin = [m for m in lines if m.feature == "Gap fill"]
        assert sum(m.length for m in thin) > 18.0
        assert all(m.width == pytest.approx(thickness, abs=0.03) for m in thin)
    assert_flow(moves, prof)
    assert_inside(result, moves)


def test_gap_between_perimeters_is_filled():
    prof, result, moves = slice_with(frep.box((1.6, 20, 1)))
    gaps = [m for m in moves if m.feature == "Gap fill" and m.de > 0 and m.layer == 2]
    # 1.6 mm: one loop (0.45 wide each side) leaves a 0.7 mm band in the middle.
    assert sum(m.length for m in gaps) > 15
    assert all(m.width == pytest.approx(0.7, abs=0.05) for m in gaps)
    assert_flow(moves, prof)


def test_small_features_appear():
    pins = frep.union(frep.box((8, 8, 1), (0, 0, 0.5)),
                      frep.cylinder(0.25, 3).translate(0, 0, 2.5))
    prof, result, moves = slice_with(pins)
    cx, cy = _bed_centre(prof)
    top = [m for m in moves if m.layer >= 8 and m.de > 0]
    assert {m.layer for m in top} >= set(range(8, 14))
    assert all(math.hypot(m.x - cx, m.y - cy) < 0.3 for m in top)


def test_brim_surrounds_the_first_layer():
    prof, result, moves = slice_with(frep.cylinder(5, 2), "brim_width=3")
    cx, cy = _bed_centre(prof)
    brim = [m for m in moves if m.feature == "Skirt/Brim" and m.de > 0]
    assert brim and {m.layer for m in brim} == {0}
    r = [math.hypot(m.x - cx, m.y - cy) for m in brim]
    assert min(r) == pytest.approx(5 + 0.225, abs=0.05)
    assert max(r) <= 5 + 3 + 0.05
    assert_flow(moves, prof)
