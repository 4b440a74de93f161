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
