"""SL1 archives: the layout and keys the Prusa firmware reads, orientation, mid-air islands."""

from __future__ import annotations

import configparser
import datetime as dt
import io
import re
import zipfile

import numpy as np
import pytest
from PIL import Image

import frep
from slicer.cli.main import main
from slicer.raster import apply_raster_overrides, load_raster_profile, slice_raster

STAMP = dt.datetime(2024, 1, 31, 12, 0, 0, tzinfo=dt.UTC)


def _ini(text: str) -> dict[str, str]:
    parser = configparser.ConfigParser(interpolation=None)
    parser.optionxform = str  # type: ignore[assignment, method-assign]
    parser.read_string("[top]\n" + text)
    return dict(parser["top"])


def _sl1(tmp_path, model, *sets, name="part.py", out="part.sl1", antialias=False):
    prof = apply_raster_overrides(load_raster_profile("prusa-sl1s"), list(sets))
    path = tmp_path / out
    result = slice_raster(model, prof, path, name=name, antialias=antialias, timestamp=STAMP)
    return path, result


def _asymmetric():
    """A 10 x 4 mm bar along x with a 3 x 3 mm block at its +x, +y corner."""
    bar = frep.box((10, 4, 1), center=(0, 0, 0.5))
    return bar | frep.box((3, 3, 1), center=(4, 3.5, 0.5))


def test_archive_layout_and_config_keys(tmp_path):
    path, result = _sl1(tmp_path, _asymmetric(), "layer_height=0.1", antialias=True)
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        config = _ini(z.read("config.ini").decode())
        slicer_ini = _ini(z.read("prusaslicer.ini").decode())
        layers = sorted(n for n in names if n.endswith(".png") and n.startswith("part"))
        images = [Image.open(io.BytesIO(z.read(n))) for n in layers]
        thumbs = {n: Image.open(io.BytesIO(z.read(n))).size for n in names
                  if n.startswith("thumbnail/")}
    assert layers == [f"part{i:05d}.png" for i in range(10)]
    assert set(names) == {*layers, "config.ini", "prusaslicer.ini",
                          "thumbnail/thumbnail400x400.png", "thumbnail/thumbnail800x480.png"}
    assert thumbs == {"thumbnail/thumbnail400x400.png": (400, 400),
                      "thumbnail/thumbnail800x480.png": (800, 480)}
    assert all(im.mode == "L" and im.size == (1620, 2560) for im in images)
    assert config["jobDir"] == "part" and config["printerModel"] == "SL1S"
    assert config["action"] == "print"
    assert int(config["numFast"]) == len(layers) == result.layers and config["numSlow"] == "0"
    assert float(config["layerHeight"]) == 0.1
    assert float(config["expTime"]) == 2 and float(config["expTimeFirst"]) == 25
    assert 0 <= int(config["numFade"]) <= 200
    assert config["fileCreationTimestamp"] == "2024-01-31 at 12:00:00 UTC"
    lit = sum(np.asarray(im, dtype=float).sum() for im in images) / 255
    volume = (10 * 4 + 3 * 3) * 1  # the bar and the block beside it, mm^3
    assert float(config["usedMaterial"]) == pytest.approx(lit * 0.05**2 * 0.1 / 1000, rel=1e-4)
    assert float(config["usedMaterial"]) == pytest.approx(volume / 1000, rel=0.01)
    assert float(config["printTime"]) > 10 * 2
    for key, value in {"display_pixels_x": "2560", "display_pixels_y": "1620",
                       "display_width": "128", "display_height": "81",
                       "display_orientation": "portrait", "display_mirror_x": "1",
                       "display_mirror_y": "0", "printer_model": "SL1S",
                       "gamma_correction": "1"}.items():
        assert slicer_ini[key] == value, key
    assert re.fullmatch(r"[A-Za-z0-9_-]+", config["jobDir"])


def test_orientation_row_zero_is_plus_x_and_columns_follow_plus_y(tmp_path):
    path, _ = _sl1(tmp_path, _asymmetric(), "layer_height=0.5")
    with zipfile.ZipFile(path) as z:
        img = np.asarray(Image.open(io.BytesIO(z.read("part00000.png")))) >= 128
    rows = np.flatnonzero(img.any(axis=1))
    cols = np.flatnonzero(img.any(axis=0))
    # x (10.5 mm of footprint) runs down the 2560-pixel height, y (7 mm) across.
    assert rows[-1] - rows[0] + 1 == pytest.approx(10.5 / 0.05, abs=2)
    assert cols[-1] - cols[0] + 1 == pytest.approx(7 / 0.05, abs=2)
    crop = img[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
    h, w = crop.shape
    # The block sits at +x, +y: near row 0 and at the high columns; -x, +y is empty.
    assert crop[: h // 5, -w // 5:].all()
    assert not crop[-h // 5:, -w // 5:].any()
    # Centred on the 128 x 81 mm display.
    centre_x = 128 - (rows[0] + rows[-1] + 1) / 2 * 0.05
    centre_y = (cols[0] + cols[-1] + 1) / 2 * 0.05
    assert (centre_x, centre_y) == pytest.approx((64, 40.5), abs=0.1)


def test_islands_in_mid_air_are_reported(tmp_path, capsys):
    model = frep.box((6, 6, 2), center=(0, 0, 1)) | frep.sphere(2, center=(10, 0, 6))
    _, result = _sl1(tmp_path, model, "layer_height=0.2")
    assert list(result.islands) == [20]  # the ball's underside, z = 4 mm
    assert result.islands[20] == 1
    prog = tmp_path / "m.py"
    prog.write_text("import frep\nmodel = frep.box((6, 6, 2), center=(0, 0, 1)) | "
                    "frep.sphere(2, center=(10, 0, 6))\n")
    code = main(["slice", str(prog), "-p", "prusa-sl1s", "--set", "layer_height=0.2",
                 "-o", str(tmp_path / "m.sl1")])
    err = capsys.readouterr().err
    assert code == 0 and "1 islands start in mid-air" in err and "layers 20" in err


def test_same_timestamp_gives_the_same_bytes(tmp_path):
    a, _ = _sl1(tmp_path, _asymmetric(), "layer_height=0.5", out="a.sl1")
    b, _ = _sl1(tmp_path, _asymmetric(), "layer_height=0.5", out="b.sl1")
    assert a.read_bytes() == b.read_bytes()
