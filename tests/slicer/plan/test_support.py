"""FDM support: present exactly under overhangs, never on or in the model, gaps kept."""

from __future__ import annotations

import math

import pytest
from shapely.geometry import Point
from shapely.ops import unary_union

import frep
from tests.helpers.slicing import assert_flow, assert_inside, slice_with


def _support(moves):
    return [m for m in moves if m.de > 0 and m.feature
            and m.feature.startswith("Support material")]


def _clearance(result, moves, prof):
    """Every support line keeps the xy gap to the model on its own layer."""
    regions = {i: unary_union(layer.regions) for i, layer in enumerate(result.layers.layers)}
    w = prof.print.extrusion_width
    for m in _support(moves):
        d = regions[m.layer].distance(Point(m.x, m.y))
        assert d >= prof.print.support_xy_gap + w / 2 - 0.02, m


def test_vertical_cylinder_gets_none():
    _, _, moves = slice_with(frep.cylinder(5, 10), "support_material=everywhere")
    assert not _support(moves)


def _tee():
    return frep.box((4, 4, 6), (0, 0, 3)) | frep.box((20, 4, 2), (0, 0, 7))


@pytest.mark.parametrize("mode", ["build-plate", "everywhere"])
def test_tee_is_supported_under_its_arms_only(mode):
    prof, result, moves = slice_with(_tee(), f"support_material={mode}")
    cx, cy = prof.machine.bed_x / 2, prof.machine.bed_y / 2
    sup = _support(moves)
    assert sup
    h = prof.print.layer_height
    gap = round(prof.print.support_z_gap / h)
    top = round(6 / h) - 1 - gap  # the last support layer: z gap below the arms at z = 6
    assert max(m.layer for m in sup) == top
    assert {m.layer for m in sup} == set(range(0, top + 1))
    for m in sup:
        assert 2 < abs(m.x - cx) <= 10.01 and abs(m.y - cy) <= 2.01  # under the arms only
    # Both arms are carried, along their whole length.
    xs = [m.x - cx for m in sup if m.layer == 10]
    assert min(xs) < -8.5 and max(xs) > 8.5 and min(abs(x) for x in xs) < 3.5
    interface = [m for m in sup if m.feature == "Support material interface"]
    assert {m.layer for m in interface} == set(range(top - 1, top + 1))
    _clearance(result, moves, prof)
    assert_flow(moves, prof)
    assert_inside(result, moves)


def test_sphere_underside_is_supported_where_it_overhangs():
    r = 10.0
    prof, result, moves = slice_with(frep.sphere(r), "support_material=everywhere")
    cx, cy = prof.machine.bed_x / 2, prof.machine.bed_y / 2
    h = prof.print.layer_height
    sup = _support(moves)
    assert sup
    for m in sup:
        z = (m.layer + 0.5) * h - r
        assert z < 0  # nothing above the equator
        rho = math.hypot(m.x - cx, m.y - cy)
        # Outside the ball at this height, and under a part that overhangs by more
        # than 45 degrees: at most as far out as the ball's radius at 45 degrees.
        assert rho > math.sqrt(max(r * r - z * z, 0)) - 0.01
        assert rho < r * math.sin(math.radians(45)) + prof.print.extrusion_width
    # Under the steep part (below 45 degrees from the bottom) every layer has support,
    # but for the last few, where the band left between model and gap is too narrow.
    steep = int((r - r * math.cos(math.radians(45))) / h)
    assert set(range(1, steep - 5)) <= {m.layer for m in sup}
    _clearance(result, moves, prof)
    assert_flow(moves, prof)


def test_build_plate_only_does_not_stand_on_the_model():
    # A shelf over a low block: "everywhere" supports the shelf from the block too.
    block = frep.box((6, 6, 2), (-5, 0, 1))
    post = frep.box((3, 6, 8), (7, 0, 4))
    shelf = frep.box((20, 6, 1), (0, 0, 8.5))
    model = block | post | shelf
    counts = {}
    for mode in ("build-plate", "everywhere"):
        prof, result, moves = slice_with(model, f"support_material={mode}")
        cx = prof.machine.bed_x / 2
        above_block = [m for m in _support(moves) if m.layer > 12 and abs(m.x - cx + 5) < 2.5]
        counts[mode] = len(above_block)
        _clearance(result, moves, prof)
    assert counts["build-plate"] == 0 and counts["everywhere"] > 0


def _columns():
    from slicer.plan.planner import _union
    from slicer.plan.support import support_columns
    from slicer.sample.layers import slice_layers
    from slicer.settings.fdm import apply_overrides, load_profile
    prof = apply_overrides(load_profile("prusa-mk3s"), ["support_material=everywhere"])
    stack = slice_layers(frep.sphere(6.0), layer_height=0.2, pitch=0.1,
                         bed=(250.0, 210.0, 210.0))
    regions = [_union(layer.regions) for layer in stack.layers]
    return support_columns(regions, 0.2, prof.print)


def test_support_made_in_other_processes_equals_the_serial_one():
    import multiprocessing as mp

    from slicer.plan.support import iter_support
    columns = _columns()
    serial = list(iter_support(columns, workers=1))
    forked = list(iter_support(columns, workers=2))
    assert len(serial) == len(forked) == len(columns.areas)
    assert any(not s.body.is_empty for s in serial)
    for a, b in zip(serial, forked, strict=True):
        assert a.body.equals_exact(b.body, 0.0) and a.interface.equals_exact(b.interface, 0.0)
    # A reader that stops early stops the processes.
    early = iter_support(columns, workers=2)
    next(early)
    early.close()
    assert not [p for p in mp.active_children() if p.is_alive()]
