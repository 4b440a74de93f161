"""First use without traps: partial profiles heat, files are readable, floating parts and
--set keys are reported."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import frep
from slicer.errors import SlicingError
from slicer.gcode.program import start_block
from slicer.pipeline import slice_model
from slicer.sample.layers import slice_layers
from slicer.settings.base import ProfileError
from slicer.settings.fdm import Profile, apply_overrides, load_profile, override_lines


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "slicer", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def first_heat_and_wait(gcode: str) -> list[str]:
    """Temperature commands before the first extrusion, in order."""
    out = []
    for line in gcode.splitlines():
        word = line.split(";")[0].split()[:1]
        if word and word[0] in ("M104", "M109", "M140", "M190", "M568", "M116"):
            out.append(word[0])
        if line.startswith("G1") and " E" in line and "E-" not in line:
            break
    return out


def test_a_partial_profile_inherits_the_default_printer(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[print]\nlayer_height = 0.3\n")
    mine, mk3s = load_profile(str(path)), load_profile("prusa-mk3s")
    assert mine.print.layer_height == 0.3
    assert mine.machine == mk3s.machine and mine.gcode.start == mk3s.gcode.start
    assert mine.temperature == mk3s.temperature


def test_inherits_names_the_base(tmp_path):
    path = tmp_path / "ender.toml"
    path.write_text('inherits = "ender3-v2"\n[temperature]\nnozzle = 200\n')
    p, ender = load_profile(str(path)), load_profile("ender3-v2")
    assert p.machine == ender.machine and p.temperature.nozzle == 200
    assert p.temperature.bed == ender.temperature.bed


def test_inherits_loops_and_bad_names_are_clear_errors(tmp_path):
    loop = tmp_path / "loop.toml"
    loop.write_text(f'inherits = "{loop}"\n')
    with pytest.raises(ProfileError, match="inherits: more than 8 levels"):
        load_profile(str(loop))
    bad = tmp_path / "bad.toml"
    bad.write_text('inherits = "no-such-printer"\n')
    with pytest.raises(ProfileError, match="unknown profile 'no-such-printer'"):
        load_profile(str(bad))


@pytest.mark.parametrize("flavor", ["marlin", "klipper", "reprapfirmware"])
def test_a_start_gcode_that_only_homes_still_heats_and_waits_first(flavor):
    p = apply_overrides(Profile(), [f"flavor={flavor}"])
    cmds = first_heat_and_wait(start_block(p))
    if flavor == "reprapfirmware":
        assert cmds == ["M140", "M190", "M568", "M116"]
    else:
        assert cmds == ["M140", "M190", "M104", "M109"]


@pytest.mark.parametrize("name", ["prusa-mk3s", "ender3-v2", "voron24-klipper", "rrf-cartesian"])
def test_profiles_that_heat_themselves_get_nothing_more(name):
    p = load_profile(name)
    assert start_block(p).startswith(p.gcode.start.split("{")[0].rstrip()[:20])


def test_autoemit_can_be_turned_off():
    p = apply_overrides(Profile(), ["autoemit_temperatures=false"])
    assert first_heat_and_wait(start_block(p)) == []


def test_a_floating_part_is_warned_about_with_its_layer():
    shape = frep.box((20, 20, 10), (0, 0, 5)) | frep.sphere(4, (0, 0, 20))
    result = slice_model(shape, load_profile("prusa-mk3s"))
    # The ball's bottom is at z = 16: the first layer whose sample plane (mid-height) cuts it.
    first = next(p.index for p in result.toolpaths.layers if p.floating)
    plan = result.toolpaths.layers[first]
    assert 15.9 < plan.z - plan.height / 2 < 16.3
    assert sum(p.floating for p in result.toolpaths.layers) == 1
    (warning,) = result.warnings
    assert f"1 island starts in mid-air, with nothing below, on layer {first}:" in warning
    assert "support_material=everywhere" in warning


def test_support_carries_the_floating_part_so_no_warning():
    shape = frep.box((20, 20, 10), (0, 0, 5)) | frep.sphere(4, (0, 0, 20))
    profile = apply_overrides(load_profile("prusa-mk3s"), ["support_material=everywhere"])
    assert slice_model(shape, profile).warnings == ()


def test_a_model_on_the_bed_has_no_floating_islands():
    result = slice_model(frep.sphere(5), load_profile("prusa-mk3s"))
    assert result.warnings == () and not any(p.floating for p in result.toolpaths.layers)


def test_keep_position_refuses_a_first_layer_in_mid_air():
    with pytest.raises(SlicingError, match=r"starts at z = 3\.000 mm.*first layer would be empty"):
        slice_layers(frep.sphere(4, (0, 0, 7)), layer_height=0.2, pitch=0.05,
                     bed=(250, 210, 210), keep_position=True)


def test_override_lines_say_which_setting_a_bare_key_hit():
    sets = ["infill=50", "speed=30", "layer_height=0.3", "arc_fitting=true",
            "temperature.nozzle=200", "solid_pattern=rectilinear"]
    p = apply_overrides(load_profile("prusa-mk3s"), sets)
    assert override_lines(p, sets) == [
        "[speed] infill = 50 (mm/s)",
        "[retraction] speed = 30 (mm/s)",
        "[print] layer_height = 0.3 (mm)",
        "[gcode] arc_fitting = true",
        "[temperature] nozzle = 200 (degrees Celsius)",
        '[print] solid_pattern = "rectilinear"',
    ]


def test_slice_echoes_sets_and_writes_a_file_others_can_read(tmp_path):
    old = os.umask(0o022)
    try:
        r = run("slice", "gallery:sphere", "-o", "s.gcode", "--set", "infill=50", cwd=tmp_path)
    finally:
        os.umask(old)
    assert r.returncode == 0, r.stderr
    assert "set [speed] infill = 50 (mm/s)" in r.stdout.splitlines()
    assert stat.S_IMODE((tmp_path / "s.gcode").stat().st_mode) == 0o644


SPHERE_HF = """my_model(x[3], a[{n}])
{{
  array c[3];
  c = [0, 0, 0];
  my_model = hfSphere(x, c, {r});
}}
"""


def test_a_unit_scale_model_is_warned_about_with_the_fix(tmp_path):
    (tmp_path / "tiny.hf").write_text(SPHERE_HF.format(n=1, r="0.8"))
    r = run("slice", "tiny.hf", "-o", "t.gcode", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert ("warning: the model is only 1.6 x 1.6 x 1.6 mm; if it was made in other units, "
            "scale it (--units 10") in r.stderr


def test_a_model_needing_its_parameters_says_param(tmp_path):
    (tmp_path / "p.hf").write_text(SPHERE_HF.format(n=2, r="a[1]"))
    r = run("slice", "p.hf", "-o", "p.gcode", cwd=tmp_path)
    assert r.returncode == 1 and "the model is empty" in r.stderr
    assert "declares 2 parameter(s) a[1..2]" in r.stderr and "--param a1,a2" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert run("slice", "p.hf", "--param", "5", "-o", "p.gcode", cwd=tmp_path).returncode == 0


def test_a_clipped_hyperfun_model_is_told_about_bbox(tmp_path):
    (tmp_path / "big.hf").write_text(SPHERE_HF.format(n=1, r="12"))
    r = run("slice", "big.hf", "-o", "b.gcode", cwd=tmp_path)
    assert r.returncode == 1 and "--bbox=x0,y0,z0,x1,y1,z1" in r.stderr
    assert "Shape.bounded" not in r.stderr
    ok = run("slice", "big.hf", "--bbox=-13,-13,-13,13,13,13", "-o", "b.gcode", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr


def test_small_command_line_traps(tmp_path):
    r = run("--version", cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.startswith("frepslice 0.")
    r = run("preview", "gallery:sphere", "-o", "l.jpg", "--layers", "3", cwd=tmp_path)
    assert r.returncode == 1 and "previews are PNG images" in r.stderr
    assert not (tmp_path / "l.jpg").exists()
    r = run("render", "gallery:sphere", "-o", "r.png", "--size", "10x", cwd=tmp_path)
    assert r.returncode == 1 and "expected W or WxH in pixels" in r.stderr
    assert "invalid literal" not in r.stderr


def test_translate_takes_a_vector_or_numbers():
    a = frep.sphere(1).translate((1, 2, 3))
    b = frep.sphere(1).translate(1, 2, 3)
    assert a.bbox == b.bbox
    with pytest.raises(TypeError, match="translate takes numbers in mm"):
        frep.sphere(1).translate("a")
