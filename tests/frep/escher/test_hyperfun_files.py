"""The Escher gallery as HyperFun files: shipped, listed, loadable both ways, equal to Python."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from frep import gallery, hyperfun
from frep.escher.outlines import BIRD, LIZARD
from frep.operations import normalize
from frep.polygon import polygon_field
from frep.polygon_hf import hf_number, polygon_object
from slicer.cli.models import HyperFunOptions, load_model


@pytest.mark.parametrize("name", gallery.HYPERFUN)
def test_file_equals_the_python_model(name: str) -> None:
    python = gallery.get(name).build()
    hf = gallery.get(f"{name}.hf").build()
    assert hf.bbox == python.bbox
    box = python.bbox
    assert box is not None
    rng = np.random.default_rng(18)
    points = rng.uniform(np.array(box.lo) - 2.0, np.array(box.hi) + 2.0, (4000, 3))
    want = python.evaluate(points)
    got = hf.evaluate(points)
    assert np.isfinite(got).all() and (want >= 0).any() and (want < 0).any()
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    assert hyperfun.runtime_error_count(hf, points) == 0


@pytest.mark.parametrize("name", gallery.HYPERFUN)
def test_sliceable_by_gallery_name_and_by_path(name: str) -> None:
    box = gallery.get(name).build().bbox
    assert box is not None
    by_name, shown = load_model(f"gallery:{name}.hf")
    assert shown == f"gallery:{name}.hf"
    path = gallery.hyperfun_path(name)
    by_path, _ = load_model(str(path), HyperFunOptions(bbox=(*box.lo, *box.hi)))
    points = np.random.default_rng(1).uniform(box.lo, box.hi, (500, 3))
    np.testing.assert_array_equal(by_name.evaluate(points), by_path.evaluate(points))
    # The file says how to slice it by path, with the box.
    text = path.read_text(encoding="utf-8")
    assert f"gallery:{name}.hf" in text and f"{name}.hf --bbox=" in text
    assert "my_model(x[3], a[1])" in text


def test_listed_by_the_gallery_command() -> None:
    out = subprocess.run([sys.executable, "-m", "slicer", "gallery"], capture_output=True,
                         text=True, check=True).stdout
    for name in gallery.HYPERFUN:
        assert f"gallery:{name}.hf " in out


@pytest.mark.parametrize(("ring", "scale"), [(BIRD, None), (BIRD, 8.0), (LIZARD, None)])
def test_polygon_object_is_the_monotone_formula(ring: list[tuple[float, float]],
                                                scale: float | None) -> None:
    text = polygon_object("outline", ring, normalize=scale)
    assert text.count("* x[1]") == len(ring)  # one half-plane per edge, nothing else
    shape = hyperfun.loads(text)
    want = polygon_field(ring).shape()
    if scale is not None:
        want = normalize(want, scale)
    pts = np.c_[np.random.default_rng(2).uniform(-45, 45, (3000, 2)), np.zeros(3000)]
    np.testing.assert_allclose(shape.evaluate(pts), want.evaluate(pts), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(("value", "text"), [(0.5, "0.5"), (-2.0, "-2"), (1e-5, "0.00001"),
                                             (123.25, "123.25")])
def test_numbers_are_hyperfun_literals(value: float, text: str) -> None:
    assert hf_number(value) == text
