"""The planner's order: islands visited nearest first."""

from __future__ import annotations

import frep
from tests.helpers.slicing import slice_with


def test_islands_are_visited_nearest_first():
    balls = [frep.sphere(2).translate(x, 0, 0) for x in (-12, -4, 4, 12)]
    model = balls[0] | balls[1] | balls[2] | balls[3]
    _, result = slice_with(model)
    for plan in result.toolpaths.layers[1:]:
        xs = [isl.outline.centroid.x for isl in plan.islands]
        assert xs == sorted(xs) or xs == sorted(xs, reverse=True)


def test_equal_layers_plan_as_if_each_were_planned_afresh(monkeypatch):
    # A drilled plate is a prism: its layers are equal, so skin overlays and walls are
    # taken from the layer below; without that shortcut every path is the same.
    import numpy as np

    from slicer.plan import planner
    from tests.helpers.slicing import layer_paths

    plate = (frep.cylinder(8.0, 3.0, (0.0, 0.0, 1.5)) - frep.cylinder(2.0, 9.0, (3.0, 0.0, 0.0))
             - frep.box((1.0, 20.0, 9.0), (-5.0, 0.0, 0.0)))
    _, fast = slice_with(plate, "perimeters=3", "top_layers=3", "bottom_layers=3")
    regions = [layer.regions for layer in fast.layers.layers]
    assert all(len(r) == 2 for r in regions)
    assert all(a.equals_exact(b, 0.0) for r in regions[2:] for a, b in zip(r, regions[1]))
    monkeypatch.setattr(planner, "_same", lambda a, b: False)
    _, slow = slice_with(plate, "perimeters=3", "top_layers=3", "bottom_layers=3")
    for a, b in zip(fast.toolpaths.layers, slow.toolpaths.layers, strict=True):
        pa, pb = layer_paths(a), layer_paths(b)
        assert [(p.feature, p.width) for p in pa] == [(p.feature, p.width) for p in pb]
        assert all(np.array_equal(p.points, q.points) for p, q in zip(pa, pb, strict=True))
        assert a.narrow == b.narrow
