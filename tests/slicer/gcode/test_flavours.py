"""Flavours (Marlin 1/2, Klipper, RepRapFirmware), firmware retraction, first layer, cooling."""

from __future__ import annotations

import pytest

import frep
from slicer.gcode.read import read_moves
from slicer.settings.base import builtin_profiles
from tests.helpers.gcode import assert_flow
from tests.helpers.slicing import slice_with

TWO = frep.sphere(3).translate(-5, 0, 0) | frep.sphere(3).translate(5, 0, 0)

EXPECT = {
    "marlin": ("M104 S200", "M140 S60", "M106 S255"),
    "marlin2": ("M104 S200", "M140 S60", "M106 S255"),
    "klipper": ("SET_HEATER_TEMPERATURE HEATER=extruder TARGET=200",
                "SET_HEATER_TEMPERATURE HEATER=heater_bed TARGET=60", "M106 S255",
                "SET_PRINT_STATS_INFO CURRENT_LAYER=2"),
    "reprapfirmware": ("M568 P0 S200 A2", "M140 S60", "M106 P0 S1.00"),
}


@pytest.mark.parametrize("flavor", sorted(EXPECT))
def test_flavour_commands(flavor):
    prof, result = slice_with(frep.sphere(4), f"flavor={flavor}", "nozzle=200",
                              "nozzle_first_layer=210", "bed=60", "bed_first_layer=65",
                              "min_layer_time=0")
    text = result.gcode.text()
    moves = read_moves(text)
    for cmd in EXPECT[flavor]:
        assert cmd in text, cmd
    m73 = [ln for ln in text.splitlines() if ln.startswith("M73 ")]
    with_r = flavor in ("marlin2", "reprapfirmware")  # Marlin 1 and Klipper read only P
    assert m73 and all((" R" in ln) == with_r for ln in m73)
    assert ";LAYER:1\n" in text and "; estimated printing time (normal mode) = " in text
    assert_flow(moves, prof)


@pytest.mark.parametrize("flavor", ["marlin2", "klipper", "reprapfirmware"])
def test_firmware_retraction(flavor):
    _, result = slice_with(TWO, f"flavor={flavor}", "retraction.firmware=true")
    layers = result.gcode.text().split("M73 P100")[0]
    cmds = [ln.split(";")[0].strip() for ln in layers.splitlines()]
    assert cmds.count("G10") == cmds.count("G11") >= result.gcode.stats.retractions - 1 > 10
    assert not any(m.de < 0 for m in read_moves(layers))  # no E retraction moves


@pytest.mark.parametrize("name", ["voron24-klipper", "rrf-cartesian"])
def test_builtin_flavour_profiles_start_macros(name):
    assert name in builtin_profiles()
    _, result = slice_with(frep.sphere(3), profile=name)
    start = result.gcode.start
    if name == "voron24-klipper":
        assert "PRINT_START BED=60 EXTRUDER=220" in start
        assert "SET_PRINT_STATS_INFO TOTAL_LAYER=30" in start
    else:
        assert "M568 P0 S215 A2" in start and "M116 P0" in start


def test_first_layer_width_speed_and_temperatures():
    prof, result = slice_with(frep.cylinder(6, 2), "first_layer_width=0.6",
                              "speed.first_layer=15", "nozzle_first_layer=220", "nozzle=205")
    moves = read_moves(result.gcode.text())
    first = [m for m in moves if m.layer == 0 and m.de > 0 and m.length > 0]
    assert all(m.width == pytest.approx(0.6) for m in first)
    assert all(m.f <= 15 * 60 + 1e-6 for m in first)
    assert all(m.width == pytest.approx(0.45) for m in moves if m.layer == 1 and m.de > 0)
    text = result.gcode.text()
    assert "M109 S220" in result.gcode.start
    assert "M104 S205" in text.split(";LAYER:1\n")[1].split(";LAYER:2\n")[0]
    assert_flow(moves, prof)


def test_fan_per_layer_and_short_layers_slowed_down():
    prof, result = slice_with(frep.cylinder(2, 3), "disable_fan_first_layers=2",
                              "fan_speed=0.6", "min_layer_time=20", "min_print_speed=5")
    moves = read_moves(result.gcode.text())
    text = result.gcode.text()
    assert "M107" in text.split(";LAYER:1\n")[1].split(";LAYER:2\n")[0] or \
        "M107" in text.split(";LAYER:1\n")[0]
    assert "M106 S153" in text.split(";LAYER:2\n")[1].split(";LAYER:3\n")[0]
    # A 4 mm disc takes seconds at full speed: its layers are slowed down to the floor.
    mid = [m for m in moves if m.layer == 8 and m.de > 0 and m.length > 0]
    assert max(m.f for m in mid) < prof.speed.perimeter * 60 / 2
    assert min(m.f for m in mid) >= 5 * 60 - 1e-6
    assert_flow(moves, prof)
