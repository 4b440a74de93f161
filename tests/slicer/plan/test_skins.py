"""Skins: top and bottom solid layers, monotonic solid infill, sliver-free slopes, bridges."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frep
from slicer.plan.toolpaths import Feature
from tests.helpers.slicing import assert_flow, assert_inside, slice_with


def _kinds(moves, layer):
    return {m.feature for m in moves if m.layer == layer and m.de > 0}


def test_top_and_bottom_layers_are_solid():
    prof, result, moves = slice_with(frep.box((20, 20, 4)), "top_layers=3", "bottom_layers=2")
    n = len(result.layers.layers)
    for i in range(n):
        kinds = _kinds(moves, i)
        if i < 2 or i >= n - 3:
            assert "Internal infill" not in kinds
            assert kinds & {"Solid infill", "Top solid infill"}
        else:
            assert "Internal infill" in kinds and "Solid infill" not in kinds
    assert _kinds(moves, n - 1) >= {"Top solid infill"}
    assert_flow(moves, prof)
    assert_inside(result, moves)


@pytest.mark.parametrize("pattern", ["monotonic", "rectilinear"])
def test_solid_pattern(pattern):
    prof, result, moves = slice_with(frep.box((20, 20, 1)), f"solid_pattern={pattern}")
    lines = [p for p in result.toolpaths.layers[2].islands[0].paths
             if p.feature.value == "Solid infill"]
    a = math.radians(prof.print.infill_angle)
    across = np.array([-math.sin(a), math.cos(a)])
    offsets = np.array([float(p.points[0] @ across) for p in lines])
    steps = np.diff(offsets)
    if pattern == "monotonic":
        assert np.all(steps > 0) or np.all(steps < 0)  # strictly across the area
    assert len(lines) > 30
    assert_flow(moves, prof)


def test_sloped_skins_have_no_slivers():
    """Hatched (the concentric loops' segments are short by nature)."""
    prof, result, moves = slice_with(frep.sphere(10), "narrow_skins=pattern")
    w = prof.print.extrusion_width
    solid = [m for m in moves if 80 <= m.layer <= 97 and m.de > 0
             and m.feature in ("Solid infill", "Top solid infill")]
    short = [m for m in solid if m.length < w]
    # Lines across narrow rings would all be shorter than a width; a few short
    # chords remain where a wide ring's lines meet its curved edge.
    assert solid and len(short) / len(solid) < 0.2
    assert_inside(result, moves)


def _bridge_model():
    pillars = frep.box((3, 10, 5), (-8.5, 0, 2.5)) | frep.box((3, 10, 5), (8.5, 0, 2.5))
    return pillars | frep.box((20, 10, 1.4), (0, 0, 5.7))


def test_bridges_span_the_gap_with_bridge_flow_speed_and_fan():
    prof, result, moves = slice_with(_bridge_model(), "fan_speed=0.5", "bridge_fan_speed=1.0")
    bridge = [m for m in moves if m.feature == "Bridge infill" and m.de > 0]
    assert bridge
    layers = {m.layer for m in bridge}
    assert layers == {25}  # the first layer of the deck, above z = 5
    for m in bridge:
        assert abs(m.x - m.x0) > 5 * abs(m.y - m.y0)  # pillar to pillar, along x
        assert m.f == pytest.approx(prof.speed.bridge * 60)
        assert m.width == pytest.approx(prof.machine.nozzle_diameter, abs=1e-3)
    assert_flow(moves, prof)
    for m in moves:
        if m.de > 0 and m.length > 0 and m.layer >= 1:
            over_air = m.feature in ("Bridge infill", "Overhang perimeter")
            assert m.fan == (1.0 if over_air else pytest.approx(128 / 255)), m
    # The deck's walls across the gap hang over air too, on its first layer only.
    assert {m.layer for m in moves if m.feature == "Overhang perimeter"} == {25}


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
    prof, result, moves = slice_with(shape, "overhangs=false")
    _, zigzag, _ = slice_with(shape, "overhangs=false", "narrow_skins=pattern")
    assert_flow(moves, prof)
    assert_inside(result, moves)
    solid = {Feature.SOLID_INFILL, Feature.TOP_SOLID_INFILL}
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
