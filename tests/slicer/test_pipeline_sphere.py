"""End-to-end checks of the sliced sphere against analytic geometry: its toolpaths, and the
G-code read back."""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

import frep
from slicer.gcode import extrusion_per_mm
from slicer.gcode.read import read_moves
from slicer.pipeline import slice_model
from slicer.plan.flow import bead_spacing
from slicer.plan.toolpaths import Feature
from slicer.settings.fdm import apply_overrides, load_profile
from tests.helpers.slicing import paths

R = 10.0


@pytest.fixture(scope="module", params=["prusa-mk3s", "ender3-v2"])
def sliced(request):
    # Overhang perimeters (the bottom cap's walls) are tested in test_overhangs, and
    # concentric skins (with gap fill of any width) in test_skins.
    profile = apply_overrides(load_profile(request.param),
                              ["overhangs=false", "narrow_skins=pattern"])
    result = slice_model(frep.sphere(R), profile, name="sphere")
    return profile, result, read_moves(result.gcode.text())


def _centre(profile):
    return profile.machine.bed_x / 2, profile.machine.bed_y / 2


def test_external_perimeter_lies_at_radius_minus_half_width(sliced):
    profile, result, _ = sliced
    cx, cy = _centre(profile)
    w, h = profile.print.extrusion_width, profile.print.layer_height
    layers_checked = 0
    by_layer = defaultdict(list)
    for i, p in paths(result, Feature.EXTERNAL_PERIMETER):
        by_layer[i].extend(np.hypot(p.points[:, 0] - cx, p.points[:, 1] - cy))
    for layer, radii in by_layer.items():
        z_mid = (layer + 0.5) * h - R
        expected = math.sqrt(R * R - z_mid * z_mid) - w / 2
        assert np.max(np.abs(np.array(radii) - expected)) < 0.02, layer
        layers_checked += 1
    # Every layer whose section is wider than one extrusion has a perimeter.
    wide = [i for i in range(int(round(2 * R / h)))
            if math.sqrt(R * R - ((i + 0.5) * h - R) ** 2) > w]
    assert set(wide) <= set(by_layer)
    assert layers_checked >= 90


def test_layer_count_is_height_over_layer_height(sliced):
    profile, result, _ = sliced
    expected = round(2 * R / profile.print.layer_height)
    assert len(result.layers.layers) == expected
    lines = result.gcode.text().splitlines()
    layer_marks = [line for line in lines if line.startswith(";LAYER:")]
    assert [int(c[7:]) for c in layer_marks] == list(range(expected))
    zs = [float(line[3:]) for line in lines if line.startswith(";Z:")]
    assert zs == pytest.approx([(i + 1) * profile.print.layer_height for i in range(expected)])


def test_perimeter_count(sliced):
    profile, result, _ = sliced
    for plan in result.toolpaths.layers:
        for island in plan.islands:
            region = island.outline
            if region.buffer(-profile.print.extrusion_width * 2.5).is_empty:
                continue  # too small for all loops
            ext = [p for p in island.paths if p.feature.value == "External perimeter"]
            inner = [p for p in island.paths if p.feature.value == "Perimeter"]
            assert len(ext) == 1 and len(inner) == profile.print.perimeters - 1


def test_infill_inside_innermost_perimeter(sliced):
    profile, result, _ = sliced
    cx, cy = _centre(profile)
    w, h = profile.print.extrusion_width, profile.print.layer_height
    n = profile.print.perimeters
    infill = (Feature.INTERNAL_INFILL, Feature.SOLID_INFILL, Feature.TOP_SOLID_INFILL,
              Feature.BRIDGE_INFILL)
    found = 0
    for i, p in paths(result, *infill):
        z_mid = (i + 0.5) * h - R
        s = bead_spacing(w, h)
        innermost = math.sqrt(R * R - z_mid * z_mid) - w / 2 - (n - 1) * s
        # Infill reaches into the innermost loop's band by its overlap in widths: sparse
        # lines by infill_overlap, solid lines (which abut the wall) by solid_infill_overlap.
        overlap = (profile.print.infill_overlap if p.feature is Feature.INTERNAL_INFILL
                   else profile.print.solid_infill_overlap)
        reach = innermost - s / 2 + overlap * w
        assert np.hypot(p.points[:, 0] - cx, p.points[:, 1] - cy).max() <= reach + 0.02, i
        found += 1
    assert found


def test_every_move_inside_the_bed(sliced):
    profile, _, moves = sliced
    for m in moves:
        if m.layer >= 0 and (m.x, m.y) != (m.x0, m.y0):
            assert 0 <= m.x <= profile.machine.bed_x and 0 <= m.y <= profile.machine.bed_y
            assert 0 <= m.z <= profile.machine.max_z


def test_extrusion_follows_the_flow_model(sliced):
    profile, _, moves = sliced
    k = extrusion_per_mm(profile.print.extrusion_width, profile.print.layer_height,
                         profile.filament.diameter)
    for m in moves:
        length = math.hypot(m.x - m.x0, m.y - m.y0)
        if m.de > 0 and length > 0.05 and m.layer >= 0:
            assert m.de / length == pytest.approx(k, rel=0.02)


@pytest.mark.parametrize("retract", [0.0, 5.0])
def test_e_monotone_when_absolute(retract):
    profile = apply_overrides(load_profile("ender3-v2"), [f"retraction.length={retract}"])
    text = slice_model(frep.sphere(R), profile).gcode.text()
    layers = text.split("M73 P100")[0]  # the layers, without the end block
    commands = [line.split(";")[0].strip() for line in layers.splitlines()]
    assert "M82" in commands and "M83" not in commands
    moves = read_moves(layers)
    es = [m.e for m in moves if m.layer >= 0]
    drops = 0
    for a, b in zip(es, es[1:]):
        if b < a - 1e-9:
            assert a - b == pytest.approx(retract, abs=1e-4)  # only retractions go back
            drops += 1
    # Net of retractions, E never decreases.
    unretracted = [m.e for m in moves if m.layer >= 0 and m.de > 0]
    assert all(b >= a - 1e-9 for a, b in zip(unretracted, unretracted[1:]))
    assert (drops > 0) == (retract > 0)


def test_retracts_only_when_leaving_the_island():
    profile = load_profile("prusa-mk3s")
    two = frep.sphere(5).translate(-10, 0, 0) | frep.sphere(5).translate(10, 0, 0)
    result = slice_model(two, profile)
    moves = read_moves(result.gcode.text())
    regions = {plan.index: [isl.outline for isl in plan.islands]
               for plan in result.toolpaths.layers}
    retracted = False
    for m in moves:
        if m.de < 0 and m.x == m.x0 and m.y == m.y0:
            retracted = True
        elif m.de == 0 and (m.x, m.y) != (m.x0, m.y0) and m.layer >= 1:
            a, b = Point(m.x0, m.y0), Point(m.x, m.y)
            same = any(r.buffer(0.3).covers(a) and r.buffer(0.3).covers(b)
                       for r in regions[m.layer])
            if not same:
                assert retracted, "travel between islands without retraction"
        elif m.de > 0:
            retracted = False
    assert result.gcode.stats.retractions >= 2 * len(result.layers.layers) - 2


def test_annotations_and_summary(sliced):
    _, result, moves = sliced
    text = result.gcode.text()
    for mark in (";LAYER_CHANGE", ";Z:", ";HEIGHT:", ";TYPE:External perimeter",
                 ";TYPE:Perimeter", ";TYPE:Internal infill", ";TYPE:Solid infill",
                 ";TYPE:Top solid infill", ";TYPE:Skirt/Brim",
                 "; filament used [mm] =", "; filament used [g] =",
                 "; estimated printing time (normal mode) ="):
        assert mark in text
    m73 = [line.split(";")[0].strip() for line in text.splitlines() if line.startswith("M73")]
    pct = [int(c.split()[1][1:]) for c in m73]
    assert pct == sorted(pct) and pct[-1] == 100
    used = float(text.split("; filament used [mm] = ")[1].split()[0])
    extruded = sum(m.de for m in moves
                   if m.de > 0 and m.layer >= 0 and (m.x, m.y) != (m.x0, m.y0))
    assert used == pytest.approx(extruded, rel=1e-3)


def test_skirt_surrounds_the_first_layer(sliced):
    profile, result, _ = sliced
    first = Polygon(result.layers.layers[0].regions[0].exterior)
    skirt = list(paths(result, Feature.SKIRT))
    assert skirt and {i for i, _ in skirt} == {0}
    for _, p in skirt:
        for x, y in p.points:
            assert first.exterior.distance(Point(x, y)) >= profile.print.skirt_distance
