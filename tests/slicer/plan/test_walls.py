"""Walls: perimeter widths and order, seams, thin walls, gap fill, small features, brim."""

from __future__ import annotations

import numpy as np
import pytest

import frep
from slicer.plan.flow import bead_spacing, width_for_spacing
from slicer.plan.toolpaths import Feature
from tests.helpers.slicing import assert_inside, bed_centre, layer_paths, paths, points, slice_with


@pytest.mark.parametrize("outer", [0.45, 0.6])
def test_external_width_and_perimeter_count(outer):
    prof, result = slice_with(frep.box((20, 20, 2)), f"external_perimeter_width={outer}",
                              "perimeters=3")
    cx, cy = bed_centre(prof)
    ext = [(i, p) for i, p in paths(result, Feature.EXTERNAL_PERIMETER) if i == 5]
    assert ext and all(p.width == pytest.approx(outer, abs=1e-3) for _, p in ext)
    # The external loop's centre line is half its own width inside the 20 mm square.
    pts = points(ext)
    reach = np.concatenate((np.abs(pts[:, 0] - cx), np.abs(pts[:, 1] - cy)))
    assert reach.max() == pytest.approx(10 - outer / 2, abs=0.02)
    for plan in result.toolpaths.layers:
        for isl in plan.islands:
            kinds = [p.feature for p in isl.paths if p.closed]
            assert kinds.count(Feature.EXTERNAL_PERIMETER) == 1
            assert kinds.count(Feature.PERIMETER) == 2
    assert_inside(result)


@pytest.mark.parametrize("order", ["internal-first", "external-first"])
def test_wall_order(order):
    _, result = slice_with(frep.box((10, 10, 1)), f"wall_order={order}")
    for plan in result.toolpaths.layers:
        loops = [p.feature for p in plan.islands[0].paths if p.closed]
        first = Feature.EXTERNAL_PERIMETER if order == "external-first" else Feature.PERIMETER
        assert loops[0] is first


@pytest.mark.parametrize("seam", ["aligned", "rear", "nearest", "random"])
def test_seams(seam):
    prof, result = slice_with(frep.cylinder(5, 4), f"seam={seam}")
    starts = np.array([[p.points[0] for p in plan.islands[0].paths
                        if p.feature is Feature.EXTERNAL_PERIMETER][0]
                       for plan in result.toolpaths.layers])
    cx, cy = bed_centre(prof)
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
    _, result = slice_with(fin)
    for layer in range(1, 9):
        drawn = [p for p in layer_paths(result.toolpaths.layers[layer]) if p.length > 0]
        assert drawn, layer
        thin = [p for p in drawn if p.feature is Feature.GAP_FILL]
        assert sum(p.length for p in thin) > 18.0
        assert all(p.width == pytest.approx(thickness, abs=0.03) for p in thin)
    assert_inside(result)


def test_gap_between_perimeters_is_filled():
    prof, result = slice_with(frep.box((1.6, 20, 1)))
    gaps = [p for i, p in paths(result, Feature.GAP_FILL) if i == 2]
    # 1.6 mm: one loop each side (its band ends w/2 + s/2 from the surface) leaves a
    # band of 1.6 - w - s in the middle, filled by a bead that fills it: s + h (1 - pi/4).
    w, h = prof.print.extrusion_width, prof.print.layer_height
    band = 1.6 - w - bead_spacing(w, h)
    assert sum(p.length for p in gaps) > 15
    assert all(p.width == pytest.approx(width_for_spacing(band, h), abs=0.02) for p in gaps)


def test_small_features_appear():
    pins = frep.union(frep.box((8, 8, 1), (0, 0, 0.5)),
                      frep.cylinder(0.25, 3).translate(0, 0, 2.5))
    prof, result = slice_with(pins)
    cx, cy = bed_centre(prof)
    top = [(i, p) for i, p in paths(result) if i >= 8 and p.length > 0]
    assert {i for i, _ in top} >= set(range(8, 14))
    pts = points(top)
    assert np.all(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) < 0.3)


def test_brim_surrounds_the_first_layer():
    prof, result = slice_with(frep.cylinder(5, 2), "brim_width=3")
    cx, cy = bed_centre(prof)
    brim = list(paths(result, Feature.SKIRT))
    assert brim and {i for i, _ in brim} == {0}
    pts = points(brim)
    r = np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)
    assert r.min() == pytest.approx(5 + 0.225, abs=0.05)
    assert r.max() <= 5 + 3 + 0.05
