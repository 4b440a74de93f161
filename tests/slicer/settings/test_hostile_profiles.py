"""Hostile profiles and --set values: one located error each, and a real range per setting."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import pytest

from slicer.settings import fdm, raster
from slicer.settings.base import MAX_PROFILE_BYTES, ProfileError, unit_of
from slicer.settings.fdm import apply_overrides, load_profile, profile_from_dict
from slicer.settings.raster import load_raster_profile

#: Every settings dataclass of every process, in a fixed order (parallel workers collect alike).
SECTIONS = [*fdm._SECTIONS.values(),
            *dict.fromkeys(c for s in raster._SECTIONS.values() for c in s.values())]


def _numeric(cls: type) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(cls) if str(f.type) in ("int", "float")]


@pytest.mark.parametrize("cls", SECTIONS, ids=lambda c: c.__name__)
def test_every_number_has_a_closed_physical_range(cls: type) -> None:
    """Not just "> 0": 1e-300 mm/s would be accepted and print a 300-digit number of days."""
    for f in _numeric(cls):
        lo, hi = f.metadata["min"], f.metadata["max"]
        assert lo is not None and hi is not None, f"{cls.__name__}.{f.name} needs lo and hi"
        assert f.metadata["above"] is None, f"{cls.__name__}.{f.name}: use lo (and zero=True)"
        assert math.isfinite(lo) and math.isfinite(hi) and lo < hi
        assert lo <= f.default <= hi or (f.metadata["zero"] and f.default == 0)
        if unit_of(cls, f.name) in ("mm/s", "mm/s^2") and f.name != "max_jerk":
            assert lo >= 0.5, f"{cls.__name__}.{f.name}: a feed rate needs a real minimum"


@pytest.mark.parametrize(("data", "message"), [
    ({"speed": {"perimeter": 1e-300}},
     "src [speed] perimeter: must be at least 1 (expected 1 to 1000 mm/s; got 1e-300)"),
    ({"machine": {"max_acceleration": 1e-9}},
     "src [machine] max_acceleration: must be at least 10"),
    ({"machine": {"travel_acceleration": 1e-300}},
     "travel_acceleration: must be 0 or at least 10 (expected 0, or 10 to 100000 mm/s^2;"),
    ({"cooling": {"min_print_speed": 1e-300}}, "[cooling] min_print_speed: must be at least 1"),
    ({"retraction": {"speed": 1e-300}}, "[retraction] speed: must be at least 1"),
    ({"filament": {"density": 1e-300}}, "[filament] density: must be at least 0.1"),
    ({"machine": {"bed_x": 1e-300}}, "[machine] bed_x: must be at least 10"),
    ({"print": {"infill_density": 1e-300}}, "[print] infill_density: must be 0 or at least 0.01"),
    ({"print": {"external_perimeter_width": 1e-300}}, "must be 0 or at least 0.05"),
    ({"print": {"first_layer_width": 0.1}}, "first_layer_width: must be 0 (extrusion_width) or "
                                            "at least 0.6 x the nozzle diameter"),
    ({"print": {"perimeters": 10 ** 400}},
     "[print] perimeters: must be at most 50 (expected 0 to 50; got an integer of 401 digits)"),
    ({"print": {"layer_height": 10 ** 400}}, "[print] layer_height: must be at most 2"),
    ({"print": {"layer_height": -(10 ** 400)}}, "[print] layer_height: must be at least 0.01"),
    ({"machine": {"name": "x\nG28 Z-50"}}, "[machine] name: expected one line of text"),
    ({"print": {"x" * 500: 1}}, "src [print] " + "x" * 40 + "...: unknown key"),
])
def test_out_of_range_values_say_the_range(data: dict, message: str) -> None:
    with pytest.raises(ProfileError) as err:
        profile_from_dict(data, "src")
    assert message in str(err.value)
    assert len(str(err.value)) < 800  # the list of known keys included


def test_zero_keeps_its_meaning() -> None:
    p = profile_from_dict({"machine": {"travel_acceleration": 0},
                           "print": {"infill_density": 0, "external_perimeter_width": 0}}, "src")
    assert p.machine.travel_acceleration == 0 and p.print.infill_density == 0


def test_start_gcode_keeps_its_lines() -> None:
    p = profile_from_dict({"gcode": {"start": "G28\nG1 Z5\n"}}, "src")
    assert p.gcode.start == "G28\nG1 Z5\n"


@pytest.mark.parametrize(("raw", "message"), [
    (b"[print]\nlayer_height = 0.2\n# caf\xe9\n", "p.toml:3:6: not UTF-8 text (byte 0xe9)"),
    (b"[print]\nperimeters = " + b"9" * 5000 + b"\n",
     "p.toml:2:14: a number of more than 4300 digits"),
    (b"[print]\nlayer_height = 0.2 0.3\n", "p.toml: Expected newline or end of document"),
])
def test_unreadable_profile_files(tmp_path: Path, raw: bytes, message: str) -> None:
    path = tmp_path / "p.toml"
    path.write_bytes(raw)
    with pytest.raises(ProfileError) as err:
        load_profile(str(path))
    assert str(err.value).endswith(message) or message in str(err.value)
    assert str(path) in str(err.value)


def test_oversized_profile_file(tmp_path: Path) -> None:
    path = tmp_path / "p.toml"
    path.write_bytes(b"# " + b"x" * MAX_PROFILE_BYTES + b"\n")
    with pytest.raises(ProfileError, match="larger than 1 MiB"):
        load_raster_profile(str(path))


@pytest.mark.parametrize(("item", "message"), [
    ("layer_height=0.2\nperimeters=3", "--set layer_height=0.2\\nperimeters=3: one value per "
                                       "--set"),
    ("perimeters=" + "9" * 5000, "a number of more than 4300 digits"),
    ("layer_height=" + "9" * 400, "--set [print] layer_height: must be at most 2"),
    ("speed.perimeter=1e-300", "--set [speed] perimeter: must be at least 1"),
    ("machine.name=a\nb", "--set [machine] name: expected one line of text"),
    ("perimeters=nan", "--set [print] perimeters: expected an integer (got nan)"),
    ("layer_height=inf", "--set [print] layer_height: expected a number (got inf)"),
])
def test_hostile_overrides(item: str, message: str) -> None:
    with pytest.raises(ProfileError) as err:
        apply_overrides(load_profile("prusa-mk3s"), [item])
    assert message in str(err.value)
    assert len(str(err.value)) < 300


@pytest.mark.parametrize(("args", "profile", "message"), [
    (["--set", "layer_height=0.2\nperimeters=3"], None, "one value per --set"),
    ([], b"[speed]\nperimeter = 1e-300\n",
     "p.toml [speed] perimeter: must be at least 1 (expected 1 to 1000 mm/s; got 1e-300)"),
    ([], b"[print]\nlayer_height = 0.2\n\xff\n", "p.toml:3:1: not UTF-8 text"),
    ([], b"[print]\nlayer_height = " + b"9" * 400 + b"\n", "layer_height: must be at most 2"),
])
def test_cli_reports_hostile_profiles_in_one_line(tmp_path: Path, args: list[str],
                                                  profile: bytes | None, message: str) -> None:
    if profile is not None:
        (tmp_path / "p.toml").write_bytes(profile)
        args = [*args, "-p", "p.toml"]
    proc = subprocess.run([sys.executable, "-m", "slicer", "slice", "gallery:sphere", "-o",
                           "out.gcode", *args], cwd=tmp_path, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and message in proc.stderr, proc.stderr
    assert not (tmp_path / "out.gcode").exists()
