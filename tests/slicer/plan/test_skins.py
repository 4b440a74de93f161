"""Skins: top and bottom solid layers, monotonic solid infill, sliver-free slopes, bridges."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frep
from slicer.plan.toolpaths import Feature
from tests.helpers.models import bridge_deck
from tests.helpers.slicing import assert_inside, layer_paths, paths, segments, slice_with

SOLID = (Feature.SOLID_INFILL, Feature.TOP_SOLID_INFILL)


def _kinds(result, layer):
    return {p.feature for p in layer_paths(result.toolpaths.layers[layer]) if p.length > 0}


def test_top_and_bottom_layers_are_solid():
    _, result = slice_with(frep.box((20, 20, 4)), "top_layers=3", "bottom_layers=2")
    n = len(result.layers.layers)
    assert len(result.toolpaths.layers) == n
    for i in range(n):
        kinds = _kinds(result, i)
        if i < 2 or i >= n - 3:
            assert Feature.INTERNAL_INFILL not in kinds
            assert kinds & set(SOLID)
        else:
            assert Feature.INTERNAL_INFILL in kinds and Feature.SOLID_INFILL not in kinds
    assert _kinds(result, n - 1) >= {Feature.TOP_SOLID_INFILL}
    assert_inside(result)


@pytest.mark.parametrize("pattern", ["monotonic", "rectilinear"])
def test_solid_pattern(pattern):
    prof, result = slice_with(frep.box((20, 20, 1)), f"solid_pattern={pattern}")
    lines = [p for p in result.toolpaths.layers[2].islands[0].paths
             if p.feature is Feature.SOLID_INFILL]
    a = math.radians(prof.print.infill_angle)
    across = np.array([-math.sin(a), math.cos(a)])
    offsets = np.array([float(p.points[0] @ across) for p in lines])
    steps = np.diff(offsets)
    if pattern == "monotonic":
        assert np.all(steps > 0) or np.all(steps < 0)  # strictly across the area
    assert len(lines) > 30


def test_sloped_skins_have_no_slivers():
    """Hatched (the concentric loops' segments are short by nature)."""
    prof, result = slice_with(frep.sphere(10), "narrow_skins=pattern")
    w = prof.print.extrusion_width
    segs = np.vstack([np.zeros((0, 2, 2))] + [segments(p) for i, p in paths(result, *SOLID)
                                              if 80 <= i <= 97])
    lengths = np.hypot(*(segs[:, 1] - segs[:, 0]).T)
    # Lines across narrow rings would all be shorter than a width; a few short
    # chords remain where a wide ring's lines meet its curved edge.
    assert len(lengths) and np.mean(lengths < w) < 0.2
    assert_inside(result)


def test_bridges_span_the_gap_in_round_beads():
    prof, result = slice_with(bridge_deck())
    bridge = list(paths(result, Feature.BRIDGE_INFILL))
    assert bridge
    assert {i for i, _ in bridge} == {25}  # the first layer of the deck, above z = 5
    noz = prof.machine.nozzle_diameter
    for _, p in bridge:
        for a, b in segments(p):
            assert abs(b[0] - a[0]) > 5 * abs(b[1] - a[1])  # pillar to pillar, along x
        assert p.width == pytest.approx(noz, abs=1e-3)
        # A round bead of the nozzle's diameter, times the bridge flow.
        assert p.area == pytest.approx(prof.print.bridge_flow * math.pi * noz * noz / 4)
    # The deck's walls across the gap hang over air too, on its first layer only.
    assert {i for i, _ in paths(result, Feature.OVERHANG_PERIMETER)} == {25}


def _coverage(result, layer: int) -> float:
    """Share of the layer's area under the beads of its paths."""
    import shapely
    from shapely.geometry import LineString
    plan = result.toolpaths.layers[layer]
    beads = []
    for island in plan.islands:
        for p in island.paths:
            pts = np.vstack((p.points, p.points[:1])) if p.closed else p.points
            if len(pts) >= 2:
                beads.append(LineString(pts).buffer(p.width / 2, cap_style="flat"))
    region = shapely.union_all(list(result.layers.layers[layer].regions))
    return shapely.union_all(beads).intersection(region).area / region.area


def test_narrow_solid_rings_are_concentric_loops():
    """A sloped surface's solid rings are loops one width apart, not a zigzag, and cover
    the layer as well as the zigzag does."""
    shape = frep.sphere(10.0)
    _, result = slice_with(shape, "overhangs=false")
    _, zigzag = slice_with(shape, "overhangs=false", "narrow_skins=pattern")
    assert_inside(result)
    solid = set(SOLID)
    ringed = 0
    for i, (plan, ref) in enumerate(zip(result.toolpaths.layers, zigzag.toolpaths.layers,
                                        strict=True)):
        paths = [p for isl in plan.islands for p in isl.paths if p.feature in solid]
        lines = [p for isl in ref.islands for p in isl.paths if p.feature in solid]
        if paths and all(p.closed for p in paths):
            ringed += 1
            assert len(paths) <= max(1, len(lines) // 3)  # a few loops for many short lines
            # Loops are sized to the ring, so no strip is left between them.
            assert _coverage(result, i) >= _coverage(zigzag, i) - 0.005, i
    assert ringed >= 5  # rings on both caps
