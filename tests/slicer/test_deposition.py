"""What the printer lays down: each bead as the band its E implies, against the exact solid.

The G-code is read back (tests.helpers.deposition); the sections are analytic
(a ball's disc, a torus's ring, a box's square), not the slicer's own samples.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import frep
from frep import gallery
from slicer.gcode import extrusion_per_mm
from slicer.gcode.read import read_moves
from slicer.plan.flow import bead_spacing
from slicer.plan.toolpaths import Feature
from slicer.settings.fdm import load_profile
from tests.helpers.deposition import (
    box_section,
    coverage,
    sphere_section,
    summary,
    torus_section,
)
from tests.helpers.slicing import bed_centre, paths, slice_with

TOP = "Top solid infill"
SOLID = ("Solid infill", TOP)


def _model(name: str, centre: tuple[float, float]):
    cx, cy = centre
    if name == "sphere":
        return gallery.get("sphere").build(), sphere_section(10.0, (cx, cy, 10.0))
    if name == "torus":
        return gallery.get("torus").build(), torus_section(15.0, 5.0, (cx, cy, 5.0))
    return frep.box((20.0, 20.0, 10.0)), box_section((20.0, 20.0, 10.0), (cx, cy, 5.0))


def _sliced(name: str, *sets: str):
    shape, section = _model(name, bed_centre(load_profile("prusa-mk3s")))
    prof, result = slice_with(shape, *sets)
    text = result.gcode.text()
    return prof, result, text, coverage(text, section, prof.filament.diameter)


@pytest.fixture(scope="module", params=["sphere", "torus", "box"])
def solid_part(request):
    """Each model at 100% infill, with the MK3S profile's grid pattern."""
    return request.param, *_sliced(request.param, "infill_density=1")


@pytest.fixture(scope="module")
def box_default():
    return _sliced("box")


def test_full_infill_fills_the_section_once(solid_part):
    name, _, _, _, layers = solid_part
    s = summary(layers)
    assert s["unfilled_mean"] <= 0.01, (name, s)
    assert s["doubled_mean"] <= 0.025, (name, s)
    assert s["unfilled_worst"] <= 0.03, (name, s)


def test_full_infill_is_solid_infill_whatever_the_pattern(solid_part):
    name, prof, result, _, _ = solid_part
    assert prof.print.infill_pattern == "grid"
    assert not list(paths(result, Feature.INTERNAL_INFILL)), name
    assert list(paths(result, Feature.SOLID_INFILL)), name


def test_every_top_solid_layer_of_the_box_is_filled(box_default):
    prof, _, _, layers = box_default
    top = [c for c in layers if c.z > 10.0 - prof.print.top_layers * prof.print.layer_height]
    assert len(top) == prof.print.top_layers
    for c in top:
        assert c.categories & set(SOLID), c
        assert c.unfilled <= 0.01, c
    # Between them, the sparse grid covers a fifth of the area inside the walls (less
    # the crossings, where its two families of lines, a tenth each, meet).
    w, h, n = prof.print.extrusion_width, prof.print.layer_height, prof.print.perimeters
    inner = (20.0 - 2 * (w / 2 + (n - 0.5) * bead_spacing(w, h))) ** 2
    walls = 400.0 - inner - 80.0 * h * (1 - math.pi / 4) / 2
    middle = [c for c in layers if 3.0 < c.z < 7.0]
    assert middle
    for c in middle:
        assert 0.18 <= ((1 - c.unfilled) * 400.0 - walls) / inner <= 0.205, c


@pytest.mark.parametrize("name", ["torus", "sphere"])
def test_the_top_is_a_top_surface(name):
    prof, result, text, layers = _sliced(name)
    assert TOP in layers[-1].categories
    top_speed = prof.speed.top_solid_infill * 60
    feeds = {m.f for m in read_moves(text) if m.feature == TOP and m.de > 0}
    # Slowed down for layer time on a small top, never sped up past the top speed.
    assert feeds and max(feeds) <= top_speed + 1e-6


def test_narrow_top_rings_are_top_solid_infill():
    """A step leaves a ring 2 mm wide exposed: its concentric loops are top surface."""
    step = frep.union(frep.box((20, 20, 2), (0, 0, 1)), frep.box((16, 16, 2), (0, 0, 3)))
    prof, result = slice_with(step, "min_layer_time=0")  # at full speed
    cx, cy = bed_centre(prof)
    below_step = 2.0 / prof.print.layer_height - 1
    tops = [p for i, p in paths(result, Feature.TOP_SOLID_INFILL) if i == below_step]
    assert tops and any(p.closed for p in tops)
    for p in tops:
        reach = np.maximum(np.abs(p.points[:, 0] - cx), np.abs(p.points[:, 1] - cy))
        assert np.all((reach > 8.0 - 0.25) & (reach < 10.0))
    speeds = {m.f for m in read_moves(result.gcode.text())
              if m.feature == TOP and m.de > 0 and m.layer == below_step}
    assert speeds == {prof.speed.top_solid_infill * 60}


def test_inner_perimeter_lies_one_bead_spacing_inside_the_external_one():
    prof, result = slice_with(gallery.get("sphere").build(), "overhangs=false")
    cx, cy = bed_centre(prof)
    w, h = prof.print.extrusion_width, prof.print.layer_height
    expected = bead_spacing(w, h)
    assert expected == pytest.approx(w - h * (1 - math.pi / 4))
    checked = 0
    for i in range(20, 80, 10):
        radii = {}
        for feature in (Feature.EXTERNAL_PERIMETER, Feature.PERIMETER):
            found = [p for k, p in paths(result, feature) if k == i]
            pts = np.vstack([p.points for p in found])
            radii[feature] = float(np.median(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)))
        gap = radii[Feature.EXTERNAL_PERIMETER] - radii[Feature.PERIMETER]
        assert gap == pytest.approx(expected, abs=0.005), i
        checked += 1
    assert checked == 6


def test_each_feature_extrudes_by_the_flow_model(solid_part):
    """E per mm of every move follows the cross-section of its annotated width."""
    name, prof, _, text, _ = solid_part
    h, d = prof.print.layer_height, prof.filament.diameter
    seen = set()
    for m in read_moves(text):
        if m.de <= 0 or m.length < 0.1 or m.feature in (None, "Bridge infill"):
            continue
        height = m.height or h
        assert m.de / m.length == pytest.approx(extrusion_per_mm(m.width, height, d),
                                                rel=0.02), (name, m)
        seen.add(m.feature)
    assert {"External perimeter", "Perimeter", "Solid infill"} <= seen


@pytest.mark.parametrize(("spacing_factor", "unfilled"), [(1.0, 0.0), (1.1, 1 - 1 / 1.1)])
def test_the_deposition_model_on_known_lines(spacing_factor, unfilled):
    """Ten lines of the flow model's beads, laid one bead spacing apart, fill the
    rectangle they span; laid 10% further apart, they leave a tenth of each gap."""
    w, h, d = 0.45, 0.2, 1.75
    s = bead_spacing(w, h) * spacing_factor
    k = extrusion_per_mm(w, h, d)
    lines = ["M83", ";LAYER:0", ";TYPE:Solid infill"]
    for i in range(10):
        y = i * s
        lines += [f"G0 X0 Y{y:.5f} Z{h}", f"G1 X20 Y{y:.5f} E{20 * k:.5f}"]
    band = bead_spacing(w, h)
    exact = box_section((20.0, 9 * s + band, 1.0), (10.0, 4.5 * s, 0.5))
    (c,) = coverage("\n".join(lines), exact, d)
    share_gaps = 9 * (s - band) / (9 * s + band)
    assert c.unfilled == pytest.approx(share_gaps, abs=1e-4)
    assert share_gaps == pytest.approx(unfilled * 9 * s / (9 * s + band), abs=1e-9)
    assert c.doubled == pytest.approx(0.0, abs=1e-4)
    assert c.outside == pytest.approx(0.0, abs=1e-4)
