"""FDM support: present exactly under overhangs, never on or in the model, gaps kept."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import frep
from slicer.plan.toolpaths import Feature
from tests.helpers.models import tee
from tests.helpers.slicing import assert_inside, bed_centre, paths, points, slice_with

SUPPORT = (Feature.SUPPORT, Feature.SUPPORT_INTERFACE)


def _support(result):
    """(layer, x, y) of every point of the support paths, (n, 3)."""
    found = [(i, p) for i, p in paths(result, *SUPPORT) if p.length > 0]
    layers = np.concatenate([np.full(len(p.points), i) for i, p in found] + [np.zeros(0)])
    return np.column_stack((layers, points(found) if found else np.zeros((0, 2))))


def _clearance(result, prof):
    """Every support line keeps the xy gap to the model on its own layer."""
    w = prof.print.extrusion_width
    for i, p in paths(result, *SUPPORT):
        model = shapely.union_all(list(result.layers.layers[i].regions))
        d = shapely.distance(model, shapely.points(p.points))
        assert d.min() >= prof.print.support_xy_gap + w / 2 - 0.02, (i, p.feature)


def test_vertical_cylinder_gets_none():
    _, result = slice_with(frep.cylinder(5, 10), "support_material=everywhere")
    assert not list(paths(result, *SUPPORT))
    assert not any(plan.support for plan in result.toolpaths.layers)


@pytest.mark.parametrize("mode", ["build-plate", "everywhere"])
def test_tee_is_supported_under_its_arms_only(mode):
    prof, result = slice_with(tee(), f"support_material={mode}")
    cx, cy = bed_centre(prof)
    sup = _support(result)
    assert len(sup)
    h = prof.print.layer_height
    gap = round(prof.print.support_z_gap / h)
    top = round(6 / h) - 1 - gap  # the last support layer: z gap below the arms at z = 6
    assert sup[:, 0].max() == top
    assert set(sup[:, 0].astype(int)) == set(range(0, top + 1))
    dx, dy = np.abs(sup[:, 1] - cx), np.abs(sup[:, 2] - cy)
    assert np.all((2 < dx) & (dx <= 10.01) & (dy <= 2.01))  # under the arms only
    # Both arms are carried, along their whole length.
    xs = sup[sup[:, 0] == 10, 1] - cx
    assert xs.min() < -8.5 and xs.max() > 8.5 and np.abs(xs).min() < 3.5
    interface = {i for i, p in paths(result, Feature.SUPPORT_INTERFACE) if p.length > 0}
    assert interface == set(range(top - 1, top + 1))
    _clearance(result, prof)
    assert_inside(result)


def test_sphere_underside_is_supported_where_it_overhangs():
    r = 10.0
    prof, result = slice_with(frep.sphere(r), "support_material=everywhere")
    cx, cy = bed_centre(prof)
    h = prof.print.layer_height
    sup = _support(result)
    assert len(sup)
    for layer, x, y in sup:
        z = (layer + 0.5) * h - r
        assert z < 0  # nothing above the equator
        rho = math.hypot(x - cx, y - cy)
        # Outside the ball at this height, and under a part that overhangs by more
        # than 45 degrees: at most as far out as the ball's radius at 45 degrees.
        assert rho > math.sqrt(max(r * r - z * z, 0)) - 0.01
        assert rho < r * math.sin(math.radians(45)) + prof.print.extrusion_width
    # Under the steep part (below 45 degrees from the bottom) every layer has support,
    # but for the last few, where the band left between model and gap is too narrow.
    steep = int((r - r * math.cos(math.radians(45))) / h)
    assert set(range(1, steep - 5)) <= set(sup[:, 0].astype(int))
    _clearance(result, prof)


def test_build_plate_only_does_not_stand_on_the_model():
    # A shelf over a low block: "everywhere" supports the shelf from the block too.
    block = frep.box((6, 6, 2), (-5, 0, 1))
    post = frep.box((3, 6, 8), (7, 0, 4))
    shelf = frep.box((20, 6, 1), (0, 0, 8.5))
    model = block | post | shelf
    counts = {}
    for mode in ("build-plate", "everywhere"):
        prof, result = slice_with(model, f"support_material={mode}")
        cx, _ = bed_centre(prof)
        sup = _support(result)
        counts[mode] = int(np.sum((sup[:, 0] > 12) & (np.abs(sup[:, 1] - cx + 5) < 2.5)))
        _clearance(result, prof)
    assert counts["build-plate"] == 0 and counts["everywhere"] > 0


def _columns(shape=None, bed=(250.0, 210.0, 210.0)):
    from slicer.plan.planner import _union
    from slicer.plan.support import support_columns
    from slicer.sample.layers import slice_layers
    from slicer.settings.fdm import apply_overrides, load_profile
    prof = apply_overrides(load_profile("prusa-mk3s"), ["support_material=everywhere"])
    stack = slice_layers(frep.sphere(6.0) if shape is None else shape, layer_height=0.2,
                         pitch=0.1, bed=bed)
    regions = [_union(layer.regions) for layer in stack.layers]
    return support_columns(regions, 0.2, prof.print)


def test_columns_have_no_holes_narrower_than_a_line():
    """The overhangs of a tilted ellipsoid's layers meet in a staircase whose steps
    left slivers of air inside the columns (14 such holes before columns were
    closed): no line prints them, and they slowed every offset of the column."""
    from shapely.geometry import Polygon

    from frep.contours import polygons_of
    # (On a 200 mm bed: the samples fall where the holes were.)
    columns = _columns(frep.ellipsoid((8, 4, 3)).rotate_z(30).rotate_x(35).translate(0, 0, 6),
                       bed=(200.0, 200.0, 200.0))
    w = columns.proc.extrusion_width
    assert sum(not a.is_empty for a in columns.areas) > 10
    for k, area in enumerate(columns.areas):
        assert area.is_valid, k
        for poly in polygons_of(area):
            for hole in poly.interiors:
                assert not Polygon(hole).buffer(-w / 2).is_empty, (k, Polygon(hole).area)


def test_support_made_in_other_processes_equals_the_serial_one():
    import multiprocessing as mp

    from slicer.plan.support import iter_support
    columns = _columns()
    serial = list(iter_support(columns, workers=1))
    forked = list(iter_support(columns, workers=2))
    assert len(serial) == len(forked) == len(columns.areas)
    assert any(not s.body.is_empty for s in serial)
    # Outlines are simplified before they are offset: what comes out is still valid.
    assert all(s.body.is_valid and s.interface.is_valid for s in serial)
    for a, b in zip(serial, forked, strict=True):
        assert a.body.equals_exact(b.body, 0.0) and a.interface.equals_exact(b.interface, 0.0)
    # A reader that stops early stops the processes.
    early = iter_support(columns, workers=2)
    next(early)
    early.close()
    assert not [p for p in mp.active_children() if p.is_alive()]
