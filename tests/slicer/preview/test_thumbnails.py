"""G-code thumbnails: blocks that decode to PNGs of the sizes asked, in PrusaSlicer's form."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

import frep
from slicer.gcode.read import read_extrusions
from slicer.preview.thumbnails import read_thumbnails, thumbnail_block
from slicer.settings.fdm import parse_sizes

SIZES = [(16, 16), (220, 124), (48, 96)]


@pytest.fixture(scope="module")
def block() -> str:
    return thumbnail_block(frep.box((20.0, 20.0, 20.0)) - frep.sphere(13.0), SIZES)


def test_blocks_decode_to_pngs_of_the_sizes_asked(block):
    thumbs = read_thumbnails(block)
    assert [(w, h) for w, h, _ in thumbs] == SIZES
    for w, h, data in thumbs:
        with Image.open(io.BytesIO(data)) as img:
            assert img.format == "PNG" and img.size == (w, h)
            alpha = np.asarray(img.convert("RGBA"))[..., 3]
        # The model fills the frame (small margins) on a transparent background.
        ys, xs = np.nonzero(alpha > 0)
        assert alpha[0, 0] == 0 and xs.size > 0
        span = max((xs.max() - xs.min() + 1) / w, (ys.max() - ys.min() + 1) / h)
        assert span > 0.85


def test_block_layout_is_prusaslicers(block):
    lines = block.splitlines()
    begins = [i for i, l in enumerate(lines) if l.startswith("; thumbnail begin ")]
    assert len(begins) == len(SIZES)
    for i, (w, h) in zip(begins, SIZES, strict=True):
        assert lines[i - 1] == ";"
        tag, length = lines[i].split()[3:5]
        assert tag == f"{w}x{h}"
        end = lines.index("; thumbnail end", i)
        body = lines[i + 1:end]
        assert all(l.startswith("; ") and len(l) <= 2 + 78 for l in body)
        assert sum(len(l) - 2 for l in body) == int(length)
        assert lines[end + 1] == ";"
    assert all(l.startswith(";") for l in lines)  # comments only: no printer ever moves


def test_gcode_with_thumbnails_reads_the_same(block):
    gcode = ";LAYER_CHANGE\n;Z:0.2\nG1 Z0.2\nG1 X0 Y0\nG1 X10 Y0 E1\n"
    plain, with_thumbs = read_extrusions(gcode), read_extrusions(block + gcode)
    assert len(plain) == len(with_thumbs) == 1
    assert np.array_equal(plain[0].segments, with_thumbs[0].segments)


def test_no_sizes_no_block():
    assert thumbnail_block(frep.sphere(5.0), []) == ""


@pytest.mark.parametrize(("text", "expected"), [
    ("16x16,220x124", [(16, 16), (220, 124)]),
    (" 160x120 ", [(160, 120)]),
    ("", []),
    ("300X200,", [(300, 200)]),
])
def test_parse_sizes(text, expected):
    assert parse_sizes(text) == expected


@pytest.mark.parametrize("bad", ["16", "16x", "0x10", "16x16x16", "2000x10", "ax b"])
def test_bad_sizes(bad):
    with pytest.raises(ValueError, match="thumbnail size"):
        parse_sizes(bad)


def test_damaged_blocks_are_errors(block):
    one = block.split("; thumbnail end")[0] + "; thumbnail end\n"
    with pytest.raises(ValueError, match="no end line"):
        read_thumbnails(one.replace("; thumbnail end", ""))
    head = one.splitlines()[1]
    length = int(head.split()[-1])
    with pytest.raises(ValueError, match="base64 characters"):
        read_thumbnails(one.replace(head, head.replace(str(length), str(length + 4))))


def test_sliced_gcode_carries_the_profile_thumbnails_first():
    import io

    from PIL import Image

    import frep
    from slicer.pipeline import slice_model
    from slicer.preview.thumbnails import read_thumbnails
    from slicer.settings.fdm import apply_overrides, load_profile

    profile = apply_overrides(load_profile("prusa-mk3s"), ["thumbnails=16x16,64x48"])
    text = slice_model(frep.sphere(5), profile).gcode.text()
    assert text.startswith(";\n; thumbnail begin 16x16 ")
    found = read_thumbnails(text)
    assert [(w, h) for w, h, _ in found] == [(16, 16), (64, 48)]
    for w, h, png in found:
        assert Image.open(io.BytesIO(png)).size == (w, h)


def test_bad_thumbnail_sizes_name_the_key():
    import pytest

    from slicer.settings.base import ProfileError
    from slicer.settings.fdm import apply_overrides, load_profile

    with pytest.raises(ProfileError, match=r"\[gcode\] thumbnails: thumbnail size 'big'"):
        apply_overrides(load_profile("prusa-mk3s"), ['thumbnails="big"'])
