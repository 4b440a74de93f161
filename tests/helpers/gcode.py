"""Checks of written G-code: the filament each move feeds against the flow model."""

from __future__ import annotations

import pytest

from slicer.gcode import extrusion_per_mm
from slicer.gcode.read import Move
from slicer.settings.fdm import Profile


def expected_flow(m: Move, profile: Profile) -> float:
    """Filament per mm for move ``m`` by the flow model (bridges: a round bead)."""
    d = profile.filament.diameter
    if m.feature == "Bridge infill":
        noz = profile.machine.nozzle_diameter
        return profile.print.bridge_flow * noz * noz / (d * d)
    assert m.width is not None and m.height is not None, m
    return extrusion_per_mm(m.width, m.height, d)


def assert_flow(moves: list[Move], profile: Profile) -> set[str | None]:
    """Every extrusion of the layers within 2% of the flow model; returns the features seen."""
    seen = set()
    for m in moves:
        if m.de > 0 and m.length > 0.05 and m.layer >= 0:
            assert m.de / m.length == pytest.approx(expected_flow(m, profile), rel=0.02), m
            seen.add(m.feature)
    return seen
