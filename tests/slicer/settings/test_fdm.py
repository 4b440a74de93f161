"""Profiles load into validated frozen settings; errors name the file and key."""

from __future__ import annotations

import dataclasses

import pytest

from slicer.settings.base import ProfileError, builtin_profiles
from slicer.settings.fdm import apply_overrides, load_profile, profile_from_dict


@pytest.mark.parametrize("name", ["prusa-mk3s", "ender3-v2"])
def test_builtin_profiles_load(name):
    p = load_profile(name)
    assert p.name == name
    assert p.machine.bed_x > 100 and p.print.resolution == 0.05
    assert "{" not in p.gcode.start or "temperature" in p.gcode.start
    assert name in builtin_profiles()


def test_settings_are_frozen():
    p = load_profile("prusa-mk3s")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.print.perimeters = 5  # type: ignore[misc]


@pytest.mark.parametrize(("data", "message"), [
    ({"print": {"perimeters": -1}}, "src [print] perimeters: must be at least 0"),
    ({"print": {"infill_density": 1.5}}, "src [print] infill_density: must be at most 1"),
    ({"speed": {"travel": 0}}, "src [speed] travel: must be at least 1"),
    ({"print": {"nope": 1}}, "src [print] nope: unknown key"),
    ({"colour": {}}, "src [colour]: unknown section"),
    ({"gcode": {"absolute_extrusion": 1}}, "expected true or false"),
    ({"machine": {"flavor": "sailfish"}}, "must be one of marlin, marlin2"),
    ({"gcode": {"start": "M104 S{temperature.nozle}"}}, "unknown placeholder"),
    ({"print": {"layer_height": 0.5}}, "layer_height: must not exceed the nozzle"),
])
def test_invalid_values_name_file_and_key(data, message):
    with pytest.raises(ProfileError, match=message.replace("[", r"\[").replace("]", r"\]")
                       .replace("{", r"\{").replace("}", r"\}")):
        profile_from_dict(data, "src")


def test_overrides_use_the_same_validation():
    p = load_profile("prusa-mk3s")
    q = apply_overrides(p, ["infill_density=0.5", "speed.travel=100", "perimeters=4"])
    assert (q.print.infill_density, q.speed.travel, q.print.perimeters) == (0.5, 100.0, 4)
    assert p.print.perimeters == 2  # the original is untouched
    with pytest.raises(ProfileError, match="--set nope: unknown key"):
        apply_overrides(p, ["nope=1"])
    with pytest.raises(ProfileError, match="first_layer"):
        apply_overrides(p, ["first_layer=-1"])
    with pytest.raises(ProfileError, match="expected KEY=VALUE"):
        apply_overrides(p, ["perimeters"])


def test_placeholders_expand_in_start_gcode():
    from slicer.gcode.program import _start

    p = apply_overrides(load_profile("prusa-mk3s"), ["nozzle_first_layer=222"])
    assert "M109 S222" in _start(p)
