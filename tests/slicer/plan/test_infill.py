"""Sparse infill patterns: density, containment, overlap with the innermost perimeter."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Point, box

import frep
from slicer.plan.flow import bead_spacing
from slicer.plan.infill import fill_pattern
from slicer.plan.toolpaths import Feature
from tests.helpers.slicing import assert_inside, bed_centre, paths, points, slice_with

PATTERNS = ["rectilinear", "grid", "triangles", "honeycomb", "concentric", "gyroid"]


@pytest.mark.parametrize("pattern", PATTERNS)
@pytest.mark.parametrize("density", [0.1, 0.25, 0.6])
def test_pattern_covers_its_density(pattern, density):
    area = box(0, 0, 30, 30)
    w = 0.45
    # A gyroid's sections vary with height: average over one period.
    zs = np.linspace(0, 2.45 * w / density, 8, endpoint=False) if pattern == "gyroid" else [1.3]
    covered = []
    grown = area.buffer(1e-6)
    for z in zs:
        paths = fill_pattern(area, pattern, density, w, 45.0, 3, float(z), (0.0, 0.0))
        covered.append(sum(p.length for p in paths) * w / area.area)
        assert all(grown.covers(Point(*q)) for p in paths for q in p.points)
    assert np.mean(covered) == pytest.approx(density, rel=0.1)


@pytest.mark.parametrize("pattern", PATTERNS)
def test_patterns_in_a_print(pattern):
    _, result = slice_with(frep.cylinder(8, 3), f"infill_pattern={pattern}",
                           "infill_density=0.3")
    sparse = [p for _, p in paths(result, Feature.INTERNAL_INFILL) if p.length > 0]
    assert sparse
    assert_inside(result)


def test_gyroid_changes_with_height():
    area = box(0, 0, 20, 20)
    a = fill_pattern(area, "gyroid", 0.2, 0.45, 0, 0, 0.3, (0, 0))
    b = fill_pattern(area, "gyroid", 0.2, 0.45, 0, 1, 1.5, (0, 0))
    pa = np.vstack([p.points for p in a])
    pb = np.vstack([p.points for p in b])
    assert pa.shape != pb.shape or not np.allclose(pa, pb)


@pytest.mark.parametrize("overlap", [0.0, 0.25, 0.5])
def test_infill_overlaps_the_innermost_perimeter_by_the_fraction(overlap):
    r = 8.0
    prof, result = slice_with(frep.cylinder(r, 2), f"infill_overlap={overlap}",
                              "infill_pattern=rectilinear")
    cx, cy = bed_centre(prof)
    w, n = prof.print.extrusion_width, prof.print.perimeters
    s = bead_spacing(w, prof.print.layer_height)
    inner_edge = r - w / 2 - (n - 0.5) * s  # the inner edge of the innermost perimeter
    pts = points(list(paths(result, Feature.INTERNAL_INFILL)))
    reach = np.hypot(pts[:, 0] - cx, pts[:, 1] - cy).max()
    assert reach == pytest.approx(inner_edge + overlap * w, abs=0.03)


def test_lines_are_ordered_to_shorten_travel():
    area = box(0, 0, 30, 30)
    paths = fill_pattern(area, "rectilinear", 0.2, 0.45, 0.0, 0, 0.2, (0.0, 0.0))
    hops = [float(np.hypot(*(b.points[0] - a.points[-1]))) for a, b in zip(paths, paths[1:])]
    # Nearest-end order: each next line starts one spacing from where the last ended.
    assert max(hops) < 0.45 / 0.2 * 1.5
    assert all(p.feature is Feature.INTERNAL_INFILL for p in paths)


#: A ring that goes out and back (zero area), as a difference of nearly equal areas
#: left it on a sphere's layer 2; GEOS clipped a 45-degree line to it at full length.
SLIVER = [(108.88518140895917, 112.07056588547086), (109.09574079667313, 112.17071154177354),
          (109.12857603301997, 112.18245298845616), (109.09574079667317, 112.17071154177356),
          (108.8851814089591, 112.07056588547081), (108.82345175599536, 112.03354901713243)]


@pytest.mark.parametrize("pattern", ["rectilinear", "grid", "triangles", "honeycomb",
                                     "concentric", "gyroid"])
def test_zero_area_slivers_draw_no_lines(pattern):
    from shapely.geometry import MultiPolygon
    from shapely.geometry import Polygon as P

    from slicer.plan.infill import hatch_rows
    square = box(100.0, 100.0, 105.0, 105.0)
    sliver = P(SLIVER)
    assert sliver.area < 1e-12
    assert hatch_rows(sliver, 2.2, 45.0) == []
    area = MultiPolygon([square, sliver])
    for angle in (0.0, 45.0, 90.0, 135.0):
        for _, seg in hatch_rows(area, 2.2, angle):
            assert all(square.buffer(1e-6).covers(Point(*p)) for p in seg)
    paths = fill_pattern(area, pattern, 0.2, 0.44, 45.0, 2, 0.6, (0.0, 0.0))
    assert paths
    for path in paths:
        assert all(square.buffer(1e-3).covers(Point(*p)) for p in path.points)
