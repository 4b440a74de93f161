"""Powder-bed and resin profiles, and the slice command's errors for them."""

from __future__ import annotations

import pytest

from slicer.cli.main import main
from slicer.settings.base import ProfileError
from slicer.settings.raster import (
    apply_raster_overrides,
    load_raster_profile,
    profile_from_data,
)


def test_builtin_profiles():
    sls = load_raster_profile("sls-generic")
    assert sls.process == "sls" and sls.layers.layer_height == 0.1
    assert sls.scan.hatch_angle_step == 67.0 and sls.build_area == (340.0, 340.0, 420.0)
    sl1s = load_raster_profile("prusa-sl1s")
    assert sl1s.process == "msla" and sl1s.build_area == pytest.approx((128.0, 81.0, 150.0))
    assert (sl1s.display.pixels_x, sl1s.display.pixels_y) == (2560, 1620)
    assert sl1s.display.orientation == "portrait" and sl1s.display.mirror_x
    assert sl1s.material.exposure_time == 2.0 and sl1s.material.exposure_time_first == 25.0


@pytest.mark.parametrize(("data", "message"), [
    ({"process": "sla"}, "src process: must be one of fdm, sls, msla"),
    ({"process": "fdm"}, "not a powder-bed or resin process"),
    ({"process": "sls", "display": {}}, "src [display]: unknown section for process 'sls'"),
    ({"process": "sls", "scan": {"hatch": 1}}, "src [scan] hatch: unknown key"),
    ({"process": "sls", "scan": {"beam_diameter": 0}}, "beam_diameter: must be at least 0.01"),
    ({"process": "sls", "layers": {"pixel_pitch": 0.1}}, "at most half the hatch spacing"),
    ({"process": "msla", "machine": {"build_x": 100.0}}, "its display"),
    ({"process": "msla", "display": {"orientation": "sideways"}}, "portrait, landscape"),
    ({"process": "msla", "machine": {"max_image_px": 4096}, "display": {"pixels_x": 8000}},
     "larger than the machine allows"),
])
def test_bad_profiles_name_the_key(data, message):
    with pytest.raises(ProfileError) as err:
        profile_from_data(data, "src")
    assert message in str(err.value)


def test_overrides():
    p = apply_raster_overrides(load_raster_profile("sls-generic"),
                               ["hatch_spacing=0.2", "scan.stripe_width=5"])
    assert p.scan.hatch_spacing == 0.2 and p.scan.stripe_width == 5.0
    with pytest.raises(ProfileError, match="--set exposure_time: unknown key"):
        apply_raster_overrides(p, ["exposure_time=3"])
    with pytest.raises(ProfileError, match="unknown section for process 'sls'"):
        apply_raster_overrides(p, ["material.exposure_time=3"])


BAD = {
    "G-code from SLS": (["-p", "sls-generic", "-o", "out.gcode"], "cannot take G-code"),
    "image too large": (["-p", "sls-generic", "--set", "max_image_px=100", "-o", "out.zip"],
                        "the profile allows at most 100 px"),
    "larger than the display": (["-p", "prusa-sl1s", "--set", "layer_height=0.5",
                                 "-o", "out.sl1", "--model", "big.py"],
                                "does not fit the build area"),
    "binary for FDM": (["--binary", "-o", "out.gcode"], "--binary: profiles/prusa-mk3s.toml"),
    "zip for FDM": (["-o", "out.zip"], "is an FDM profile"),
    "antialiased CLI": (["-p", "sls-generic", "--antialias", "-o", "out.cli"],
                        "--antialias applies to layer images"),
    "binary SL1": (["-p", "prusa-sl1s", "--binary", "-o", "out.sl1"],
                   "--binary applies to CLI"),
    "SL1 from SLS": (["-p", "sls-generic", "-o", "out.sl1"], "write one of .cli, .zip"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_error(tmp_path, monkeypatch, capsys, case):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "big.py").write_text("import frep\nmodel = frep.box((150, 10, 1))\n")
    args, message = BAD[case]
    model = "gallery:sphere"
    if "--model" in args:
        k = args.index("--model")
        model, args = args[k + 1], args[:k] + args[k + 2:]
    assert main(["slice", model, *args]) == 1
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.py"]


@pytest.mark.parametrize(("profile", "name"), [("sls-generic", "csg.cli"),
                                               ("prusa-sl1s", "csg.sl1")])
def test_default_output_per_process(tmp_path, monkeypatch, capsys, profile, name):
    monkeypatch.chdir(tmp_path)
    assert main(["slice", "gallery:csg", "-p", profile, "--set", "layer_height=0.5"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "set [layers] layer_height = 0.5 (mm)"
    assert out[-1].startswith(f"{name}: 40 layers") and (tmp_path / name).is_file()
    assert [p.name for p in tmp_path.iterdir()] == [name]
