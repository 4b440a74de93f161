"""Travel: retraction length and speed, z-hop, combing inside the part."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from shapely import ops
from shapely.geometry import LineString, Point, Polygon

import frep
from slicer.gcode.layer import TravelAreas, timed_layer
from slicer.gcode.moves import Nozzle
from slicer.gcode.read import read_moves
from slicer.gcode.travel import MAX_RINGS, Rings, comb_route
from tests.helpers.slicing import slice_with


def _retractions(moves):
    return [m for m in moves if m.de < 0 and (m.x, m.y) == (m.x0, m.y0)]


@pytest.mark.parametrize(("length", "speed"), [(0.8, 35.0), (2.5, 60.0)])
def test_retraction_length_and_speed(length, speed):
    two = frep.sphere(4).translate(-6, 0, 0) | frep.sphere(4).translate(6, 0, 0)
    _, result = slice_with(two, f"retraction.length={length}", f"retraction.speed={speed}")
    layers = result.gcode.text().split("M73 P100")[0]  # without the end block's own
    r = _retractions(read_moves(layers))
    assert r and all(m.de == pytest.approx(-length) and m.f == pytest.approx(speed * 60)
                     for m in r)


def test_z_hop_lifts_retracted_travel():
    two = frep.sphere(3).translate(-5, 0, 0) | frep.sphere(3).translate(5, 0, 0)
    prof, result = slice_with(two, "z_hop=0.4")
    text = result.gcode.text().split(";LAYER:10\n")[1].split(";LAYER:11")[0]
    z = (10 + 1) * prof.print.layer_height
    lifts = [ln.split()[1] for ln in text.splitlines() if ln.startswith("G1 Z")]
    # Retracted travel (to the layer and between the balls) is lifted; printing is not.
    assert lifts[:2] == [f"Z{z + 0.2:.3f}", f"Z{z + 0.4:.3f}"] and f"Z{z:.3f}" in lifts
    assert lifts.count(f"Z{z + 0.4:.3f}") >= 2


def _ring_model():
    # A plate with a large hole: infill on both sides makes travels across the hole.
    return frep.box((30, 30, 1.2)) - frep.cylinder(9, 10)


def test_combing_keeps_travel_inside_and_saves_retractions():
    counts = {}
    for comb in (True, False):
        prof, result = slice_with(_ring_model(), f"combing={str(comb).lower()}",
                                  "infill_pattern=rectilinear")
        counts[comb] = result.gcode.stats.retractions
        if comb:
            moves = read_moves(result.gcode.text())
            regions = {p.index: p.islands[0].outline.buffer(prof.print.extrusion_width / 2 + 0.01)
                       for p in result.toolpaths.layers}
            retracted = False
            for m in moves:
                if m.de < 0:
                    retracted = True
                elif m.de > 0:
                    retracted = False
                elif m.layer >= 0 and (m.x, m.y) != (m.x0, m.y0) and not retracted:
                    seg = LineString([(m.x0, m.y0), (m.x, m.y)])
                    assert regions[m.layer].covers(seg)
    assert counts[True] < counts[False]


def _substring_points(ring, s, dist):
    """What combing walked before Rings: shapely.ops.substring, wrapping round."""
    total = ring.length
    if s + dist <= total:
        return [tuple(c) for c in np.asarray(ops.substring(ring, s, s + dist).coords)]
    return [tuple(c) for part in (ops.substring(ring, s, total),
                                  ops.substring(ring, 0.0, s + dist - total))
            for c in np.asarray(part.coords)]


def _plate():
    """A square plate with a round hole and a square one, for walking rings."""
    hole = Point(12, 15).buffer(5, quad_segs=12)
    return Polygon([(0, 0), (30, 0), (30, 30), (0, 30)],
                   [hole.exterior.coords, [(20, 5), (26, 5), (26, 11), (20, 11)]])


@seed(11)
@settings(max_examples=60, deadline=None)
@given(ring=st.integers(0, 2), s=st.floats(0, 1), dist=st.floats(0, 1),
       at_vertex=st.booleans())
def test_rings_walk_the_points_of_shapely_substring(ring, s, dist, at_vertex):
    rings = Rings(_plate())
    geom, total = rings.geoms[ring], rings.lengths[ring]
    start = s * total
    if at_vertex:  # starting on a vertex, where substring decides what to keep
        start = rings.walk(ring)[1][int(s * (len(rings.walk(ring)[1]) - 1))]
    assert rings.along(ring, start, dist * total) == \
        _substring_points(geom, start, dist * total)


def _comb_reference(region, allowed, a, b):
    """Combing as it was written with one shapely call per ring and per point."""
    line = LineString([a, b])
    if allowed.covers(line):
        return np.array([a, b])
    crossings = []
    for ring in [region.exterior, *region.interiors]:
        hit = line.intersection(ring)
        ts = [line.project(p) for p in shapely.get_parts(hit) if isinstance(p, Point)]
        if len(ts) >= 2:
            crossings.append((min(ts), max(ts), ring))
    if not crossings or len(crossings) > MAX_RINGS:
        return None
    crossings.sort(key=lambda c: c[0])
    pts = [np.asarray(a, dtype=float)]
    for t0, t1, ring in crossings:
        s0, s1 = ring.project(line.interpolate(t0)), ring.project(line.interpolate(t1))
        forward = (s1 - s0) % ring.length
        if forward <= ring.length / 2:
            pts.extend(_substring_points(ring, s0, forward))
        else:
            pts.extend(_substring_points(ring, s1, ring.length - forward)[::-1])
    pts.append(np.asarray(b, dtype=float))
    route = np.array(pts)
    return route if len(route) > 2 and allowed.covers(LineString(route)) else None


@pytest.mark.parametrize("seed_", [1, 2, 3])
def test_comb_route_is_the_shapely_route_point_for_point(seed_):
    region = _plate()
    allowed = region.buffer(0.2)
    rings = Rings(region)
    rng = np.random.default_rng(seed_)
    found = 0
    for a, b in rng.uniform(1, 29, (40, 2, 2)).tolist():
        got = comb_route(region, allowed, tuple(a), tuple(b), rings)
        want = _comb_reference(region, allowed, tuple(a), tuple(b))
        assert (got is None) == (want is None)
        if got is not None:
            assert np.array_equal(got, want)
            found += len(got) > 2
    assert found  # some of them went round a hole


def test_areas_carried_between_layers_change_no_byte():
    # A prism: every layer above the first has the outline of the one below.
    prof, result = slice_with(_ring_model() | frep.box((4, 30, 3)).translate(13, 0, 0),
                              "infill_pattern=rectilinear")
    layers = result.toolpaths.layers
    cache = TravelAreas()
    isl = [plan.islands for plan in layers]
    first = cache.of(isl[1], 0.45)
    assert cache.of(isl[2], 0.45)[0] is first[0] and cache.of(isl[2], 0.5)[0] is not first[0]
    state = Nozzle()
    fresh = [timed_layer(plan, prof, state).text() + "\n" for plan in layers]
    assert [b.split("\n", 5)[5] for b in result.gcode.layers] == fresh
