"""Skin areas against their definition, on stacks of layers that nest and that cross."""

from __future__ import annotations

import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry.base import BaseGeometry

from slicer.plan.planner import skin_areas

TOL = 1e-9  # mm^2 of symmetric difference: the same area up to rounding


def _layers(centres: list[tuple[float, float, float]]) -> list[BaseGeometry]:
    """Discs (x, y, radius), some with a hole, as a layer stack."""
    out = []
    for k, (x, y, r) in enumerate(centres):
        disc = shapely.Point(x, y).buffer(r, quad_segs=16)
        if k % 3 == 1:
            disc = disc.difference(shapely.Point(x, y).buffer(r / 3, quad_segs=16))
        out.append(disc)
    return out


def _reference(regions: list[BaseGeometry], i: int, top: int,
               bottom: int) -> tuple[BaseGeometry, BaseGeometry]:
    """The definition in plain overlays: solid where a layer within reach lacks the
    point, exposed where the layer above lacks it."""
    n = len(regions)
    here = regions[i]

    def all_of(ks: range) -> BaseGeometry:
        if any(k < 0 or k >= n for k in ks):
            return shapely.Polygon()
        return shapely.intersection_all([here, *(regions[k] for k in ks)])

    kept = shapely.intersection(all_of(range(i + 1, i + 1 + top)),
                                all_of(range(i - bottom, i)))
    solid = here.difference(kept)
    exposed = here.difference(regions[i + 1]) if i + 1 < n else here
    return (exposed if top else shapely.Polygon()), solid


def _same(a: BaseGeometry, b: BaseGeometry) -> bool:
    return shapely.symmetric_difference(a, b).area < TOL


radii = st.lists(st.floats(2.0, 10.0), min_size=3, max_size=7)


@settings(derandomize=True, max_examples=15, deadline=None)
@given(radii=radii, shift=st.floats(0.0, 3.0), order=st.sampled_from(["up", "down", "as drawn"]))
def test_skin_areas_follow_their_definition(radii: list[float], shift: float, order: str):
    if order != "as drawn":
        radii = sorted(radii, reverse=order == "down")  # a slope: each layer within the next
    regions = _layers([(shift * k, 0.0, r) for k, r in enumerate(radii)])
    for top, bottom in ((2, 2), (3, 1), (0, 2)):
        for i in range(len(regions)):
            exposed, solid = skin_areas(regions, i, top, bottom)
            want_exposed, want_solid = _reference(regions, i, top, bottom)
            assert _same(solid, want_solid)
            assert _same(exposed, want_exposed)
            assert exposed.difference(solid).area < TOL  # exposed skin is solid skin


def test_a_cylinder_is_solid_only_at_its_ends():
    regions = _layers([(0.0, 0.0, 5.0)] * 8)
    areas = [skin_areas(regions, i, 3, 3)[1].area for i in range(8)]
    full = regions[0].area
    assert [a > full / 2 for a in areas] == [True] * 3 + [False] * 2 + [True] * 3


@settings(derandomize=True, max_examples=15, deadline=None)
@given(runs=st.lists(st.tuples(st.floats(2.0, 10.0), st.integers(1, 5)), min_size=1, max_size=4))
def test_runs_of_equal_layers_follow_the_definition(runs: list[tuple[float, int]]):
    # A prism's layers are equal vertex for vertex (copies, not the same object): the
    # overlays they skip must not change the areas.
    regions = []
    for r, count in runs:
        disc = shapely.Point(0.0, 0.0).buffer(r, quad_segs=16)
        regions += [shapely.affinity.translate(disc, 0.0, 0.0) for _ in range(count)]
    for top, bottom in ((2, 2), (3, 1), (0, 2)):
        for i in range(len(regions)):
            exposed, solid = skin_areas(regions, i, top, bottom)
            want_exposed, want_solid = _reference(regions, i, top, bottom)
            assert _same(solid, want_solid) and _same(exposed, want_exposed)
