"""A layer's G-code: every feature's filament by the flow model, feed rates and fans."""

from __future__ import annotations

import pytest

import frep
from slicer.gcode.read import read_moves
from slicer.plan.toolpaths import Feature
from tests.helpers.gcode import assert_flow
from tests.helpers.models import bridge_deck, tee
from tests.helpers.slicing import slice_with

F = Feature

#: Prints whose toolpaths the planning tests check, with the features each must show:
#: (model, settings, features). Every one of them must feed filament by the flow model.
PRINTS = {
    "walls 0.45": (lambda: frep.box((20, 20, 2)), ["external_perimeter_width=0.45",
                                                   "perimeters=3"],
                   {F.EXTERNAL_PERIMETER, F.PERIMETER, F.SOLID_INFILL}),
    "walls 0.6": (lambda: frep.box((20, 20, 2)), ["external_perimeter_width=0.6",
                                                  "perimeters=3"],
                  {F.EXTERNAL_PERIMETER, F.PERIMETER}),
    "fin 0.35": (lambda: frep.box((0.35, 20, 2)), [], {F.GAP_FILL}),
    "fin 0.6": (lambda: frep.box((0.6, 20, 2)), [], {F.GAP_FILL}),
    "fin 0.8": (lambda: frep.box((0.8, 20, 2)), [], {F.GAP_FILL}),
    "gap fill": (lambda: frep.box((1.6, 20, 1)), [], {F.GAP_FILL, F.EXTERNAL_PERIMETER}),
    "brim": (lambda: frep.cylinder(5, 2), ["brim_width=3"], {F.SKIRT}),
    "support from the plate": (tee, ["support_material=build-plate"],
                               {F.SUPPORT, F.SUPPORT_INTERFACE}),
    "support everywhere": (tee, ["support_material=everywhere"],
                           {F.SUPPORT, F.SUPPORT_INTERFACE}),
    "sphere on support": (lambda: frep.sphere(10), ["support_material=everywhere"],
                          {F.SUPPORT, F.OVERHANG_PERIMETER}),
    "top and bottom": (lambda: frep.box((20, 20, 4)), ["top_layers=3", "bottom_layers=2"],
                       {F.SOLID_INFILL, F.TOP_SOLID_INFILL, F.INTERNAL_INFILL}),
    "monotonic skin": (lambda: frep.box((20, 20, 1)), ["solid_pattern=monotonic"],
                       {F.SOLID_INFILL}),
    "rectilinear skin": (lambda: frep.box((20, 20, 1)), ["solid_pattern=rectilinear"],
                         {F.SOLID_INFILL}),
    "bridge": (bridge_deck, ["fan_speed=0.5", "bridge_fan_speed=1.0"],
               {F.BRIDGE_INFILL, F.OVERHANG_PERIMETER}),
    "concentric skins": (lambda: frep.sphere(10), ["overhangs=false"],
                         {F.SOLID_INFILL, F.TOP_SOLID_INFILL}),
    **{f"{pattern} infill": (lambda: frep.cylinder(8, 3), [f"infill_pattern={pattern}",
                                                          "infill_density=0.3"],
                             {F.INTERNAL_INFILL})
       for pattern in ("rectilinear", "grid", "triangles", "honeycomb", "concentric",
                       "gyroid")},
}


def test_the_prints_show_every_feature():
    assert set().union(*(features for _, _, features in PRINTS.values())) == set(Feature)


@pytest.mark.parametrize("name", sorted(PRINTS))
def test_filament_follows_the_flow_model(name):
    model, sets, features = PRINTS[name]
    prof, result = slice_with(model(), *sets)
    seen = assert_flow(read_moves(result.gcode.text()), prof)
    assert {f.value for f in features} <= seen


def test_bridges_print_at_bridge_speed_with_the_bridge_fan():
    prof, result = slice_with(bridge_deck(), "fan_speed=0.5", "bridge_fan_speed=1.0")
    moves = read_moves(result.gcode.text())
    bridge = [m for m in moves if m.feature == "Bridge infill" and m.de > 0]
    assert bridge
    for m in bridge:
        assert m.f == pytest.approx(prof.speed.bridge * 60)
        assert m.width == pytest.approx(prof.machine.nozzle_diameter, abs=1e-3)
    for m in moves:
        if m.de > 0 and m.length > 0 and m.layer >= 1:
            over_air = m.feature in ("Bridge infill", "Overhang perimeter")
            assert m.fan == (1.0 if over_air else pytest.approx(128 / 255)), m


def test_overhang_walls_print_at_bridge_speed_with_the_bridge_fan():
    prof, result = slice_with(frep.sphere(10.0), "first_layer_height=0.2", "fan_speed=0.5",
                              "bridge_fan_speed=1.0", "min_layer_time=0")
    hanging = [m for m in read_moves(result.gcode.text())
               if m.feature == "Overhang perimeter" and m.de > 0 and m.length > 0]
    assert hanging
    for m in hanging:
        assert m.fan == 1.0
        assert m.f == pytest.approx(prof.speed.bridge * 60)
