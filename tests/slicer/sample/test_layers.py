"""Layer sampling against analytic sections; placement on the bed; model errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

import frep
from slicer.errors import SlicingError
from slicer.sample.layers import narrow_features, slice_layers
from slicer.sample.section import section

BED = (250.0, 210.0, 210.0)


@pytest.mark.parametrize("z", [-9.5, -5.0, 0.0, 3.3, 9.0])
def test_sphere_section_is_the_analytic_circle(z):
    s = frep.sphere(10)
    polys = section(s, s.bbox, z, 0.05)
    assert len(polys) == 1 and not polys[0].interiors
    pts = np.asarray(polys[0].exterior.coords)
    r = np.hypot(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(r - math.sqrt(100 - z * z))) < 0.01
    assert polys[0].exterior.is_ccw


def test_torus_section_has_a_hole_and_the_right_area():
    s = frep.torus(15, 5)
    polys = section(s, s.bbox, 0.0, 0.05)
    assert len(polys) == 1 and len(polys[0].interiors) == 1
    assert polys[0].area == pytest.approx(math.pi * (20 ** 2 - 10 ** 2), rel=1e-4)
    assert not polys[0].interiors[0].is_ccw


def test_nested_islands():
    # A ball inside a hollow ball: island, hole, island.
    s = (frep.sphere(10) - frep.sphere(8)) | frep.sphere(5)
    polys = sorted(section(s, s.bbox, 0.0, 0.05), key=lambda p: p.area)
    assert len(polys) == 2
    assert polys[0].area == pytest.approx(math.pi * 25, rel=1e-3)
    assert polys[1].area == pytest.approx(math.pi * (100 - 64), rel=1e-3)


def test_model_is_centred_and_dropped():
    s = frep.box((10, 6, 4), (-40, 30, 17))
    stack = slice_layers(s, layer_height=0.2, pitch=0.05, bed=BED)
    assert len(stack.layers) == 20
    x0, y0, x1, y1 = stack.bounds
    assert (x0 + x1) / 2 == pytest.approx(125, abs=1e-6)
    assert (y0 + y1) / 2 == pytest.approx(105, abs=1e-6)
    assert x1 - x0 == pytest.approx(10, abs=0.01)
    assert stack.layers[0].z == pytest.approx(0.2)


def test_keep_position_keeps_coordinates():
    s = frep.box((10, 6, 4), (40, 30, 2))
    stack = slice_layers(s, layer_height=0.2, pitch=0.05, bed=BED, keep_position=True)
    assert stack.bounds[0] == pytest.approx(35, abs=0.01)
    with pytest.raises(SlicingError, match="below the bed"):
        slice_layers(frep.sphere(3), layer_height=0.2, pitch=0.05, bed=BED, keep_position=True)


@pytest.mark.parametrize(("shape", "message"), [
    (frep.sphere(10).bounded(((-5, -5, -5), (5, 5, 5))), "reaches its bounding box"),
    (frep.half_space((0, 0, 1)), "unbounded"),
    (frep.box((10, 10, 300)), "the build volume is 210 mm"),
    (frep.box((10, 10, 212)), "tall"),
    (frep.sphere(5) - frep.sphere(6), "empty"),
])
def test_model_errors_say_which(shape, message):
    with pytest.raises(SlicingError, match=message):
        slice_layers(shape, layer_height=0.2, pitch=0.1, bed=BED)


def test_first_layer_height():
    stack = slice_layers(frep.sphere(10), layer_height=0.2, pitch=0.05, bed=BED,
                         first_layer_height=0.3)
    zs = [layer.z for layer in stack.layers]
    assert zs[:3] == pytest.approx([0.3, 0.5, 0.7])
    assert [layer.height for layer in stack.layers[:2]] == pytest.approx([0.3, 0.2])
    assert zs[-1] >= 20.0 - 1e-6 and zs[-2] < 20.0
    # Layer 0 is sampled at its own mid-height, 0.15 mm above the lowest point.
    r0 = math.sqrt(100 - (10 - 0.15) ** 2)
    assert stack.layers[0].regions[0].area == pytest.approx(math.pi * r0 * r0, rel=2e-3)


def test_first_layer_height_reaches_the_gcode():
    from slicer.gcode import extrusion_per_mm
    from slicer.gcode.read import read_moves
    from slicer.pipeline import slice_model
    from slicer.settings.fdm import apply_overrides, load_profile

    profile = apply_overrides(load_profile("prusa-mk3s"), ["first_layer_height=0.3",
                                                           "thumbnails=''"])
    text = slice_model(frep.box((20, 20, 5)), profile).gcode.text()
    heights = [line for line in text.splitlines() if line.startswith(";HEIGHT:")]
    assert heights[:2] == [";HEIGHT:0.300", ";HEIGHT:0.200"]
    first = [m for m in read_moves(text) if m.layer == 0 and m.de > 0
             and m.feature == "External perimeter" and math.hypot(m.x - m.x0, m.y - m.y0) > 1]
    assert first and all(m.z == pytest.approx(0.3) for m in first)
    layer0 = text.split(";LAYER:0\n")[1].split(";LAYER:1\n")[0]
    width = float(layer0.split(";TYPE:External perimeter\n;WIDTH:")[1].split()[0])
    k = extrusion_per_mm(width, 0.3, profile.filament.diameter)
    ratios = [m.de / math.hypot(m.x - m.x0, m.y - m.y0) for m in first]
    assert np.median(ratios) == pytest.approx(k, rel=0.02)


def _narrow_by_definition(polys, width):
    """The region minus its opening, every piece over width^2 / 2 (no shortcut)."""
    from frep.contours import polygons_of

    out = []
    for p in polys:
        core = p.buffer(-width / 2)
        rest = p if core.is_empty else p.difference(core.buffer(width / 2 * (1 + 1e-6)))
        out.extend(q for q in polygons_of(rest) if q.area > width * width / 2)
    return sorted(out, key=lambda q: -q.area)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), width=st.sampled_from([0.3, 0.45, 1.0]))
def test_narrow_features_equal_their_definition(seed, width):
    # Blobs with thin arms and necks of random widths, some just under and just over the
    # extrusion width, and wavy outlines with many concave corners.
    from shapely.geometry import LineString, Point
    from shapely.ops import unary_union

    rng = np.random.default_rng(seed)
    parts = [Point(rng.uniform(-10, 10, 2)).buffer(rng.uniform(1, 4))
             for _ in range(int(rng.integers(1, 4)))]
    for _ in range(int(rng.integers(1, 5))):
        a, b = rng.uniform(-12, 12, (2, 2))
        parts.append(LineString([a, b]).buffer(width * rng.uniform(0.3, 1.4) / 2))
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    r = 6 + rng.uniform(0.1, 1.0) * np.sin(rng.integers(5, 40) * t)
    parts.append(Polygon(np.c_[r * np.cos(t) + 20, r * np.sin(t)]))
    merged = unary_union(parts)
    polys = list(getattr(merged, "geoms", [merged]))
    got, want = narrow_features(polys, width), _narrow_by_definition(polys, width)
    assert [q.area for q in got] == [q.area for q in want]
    assert all(a.equals(b) for a, b in zip(got, want, strict=True))


def test_a_prism_is_cut_once_and_its_layers_are_its_profile() -> None:
    from frep.operations import extrude
    from slicer.sample.prisms import profile_layers

    pts = [(0, 0), (20, 0), (20, 8), (6, 15), (0, 15)]
    # Drilled by a cylinder taller than the plate, or cut by a disc in the plane.
    hole = frep.shape.Shape(4.0 - (frep.expr.X - 10.0) ** 2 - (frep.expr.Y - 5.0) ** 2)
    disc_cut = extrude(pts, 0.0, 2.0) - hole
    assert profile_layers(disc_cut, [-0.1, 0.1, 1.9, 2.1]) == [False, True, True, False]
    plate = extrude(pts, 0.0, 2.0) - frep.cylinder(2.0, 3.0, (10.0, 5.0, 1.5))
    assert profile_layers(plate, [-0.1, 0.1, 1.9, 2.1, 3.1]) == [False] + [True] * 2 + [False] * 2
    assert profile_layers(frep.sphere(3.0), [0.0]) == [False]
    stack = slice_layers(plate, layer_height=0.2, pitch=0.05, bed=BED)
    assert len(stack.layers) == 10
    first = stack.layers[0].regions
    assert len(first) == 1 and len(first[0].interiors) == 1
    exact = Polygon(pts).area - math.pi * 4.0
    assert first[0].area == pytest.approx(exact, rel=2e-4)
    for layer in stack.layers[1:]:
        assert [p.wkb for p in layer.regions] == [p.wkb for p in first]
    # The whole field cut at one height gives the same contour to within the sampling.
    mid = section(plate, plate.bbox, 1.0, 0.05)[0]
    placed = shapely.affinity.translate(mid, *(np.asarray(first[0].centroid.coords[0])
                                               - np.asarray(mid.centroid.coords[0])))
    assert placed.symmetric_difference(first[0]).area < 0.002 * first[0].length
