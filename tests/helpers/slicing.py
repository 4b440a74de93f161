"""Slicing a model for a test, and checks of the G-code it gives."""

from __future__ import annotations

import pytest
from shapely.geometry import Point

from slicer.gcode import extrusion_per_mm
from slicer.gcode.read import Move, read_moves
from slicer.pipeline import slice_model
from slicer.settings.fdm import apply_overrides, load_profile


def expected_flow(m: Move, profile) -> float:
    """Filament per mm for move ``m`` by the flow model (bridges: a round bead)."""
    d = profile.filament.diameter
    if m.feature == "Bridge infill":
        noz = profile.machine.nozzle_diameter
        return profile.print.bridge_flow * noz * noz / (d * d)
    return extrusion_per_mm(m.width, m.height, d)


def assert_flow(moves: list[Move], profile) -> set[str]:
    """Every extrusion within 2% of the flow model; returns the features seen."""
    seen = set()
    for m in moves:
        if m.de > 0 and m.length > 0.05 and m.layer >= 0:
            assert m.de / m.length == pytest.approx(expected_flow(m, profile), rel=0.02), m
            seen.add(m.feature)
    return seen


def assert_inside(result, moves: list[Move], tol: float = 0.02,
                  exempt: tuple[str, ...] = ("Skirt/Brim", "Support material",
                                             "Support material interface")) -> None:
    """Nothing extruded outside the layer's regions (except skirt, brim and support)."""
    regions = {p.index: p.islands for p in result.toolpaths.layers}
    areas = {i: result.layers.layers[i].regions for i in regions}
    from shapely.ops import unary_union
    merged = {i: unary_union(a).buffer(tol) for i, a in areas.items()}
    for m in moves:
        if m.de > 0 and m.layer >= 0 and m.feature not in exempt:
            assert merged[m.layer].covers(Point(m.x, m.y)), m


def slice_with(shape, *sets: str, profile: str = "prusa-mk3s"):
    prof = apply_overrides(load_profile(profile), ["skirt_loops=0", *sets])
    result = slice_model(shape, prof)
    return prof, result, read_moves(result.gcode.text())
