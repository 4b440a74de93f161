"""docs/figures.py draws the paper's figures the README shows; every README image exists."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _figures_module():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("figures", ROOT / "docs" / "figures.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_readme_image_exists() -> None:
    links = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", README)
    assert any("paper-" in link for link in links)
    for link in links:
        assert (ROOT / link).is_file(), link


def test_the_drawn_figures_are_reproduced(tmp_path: Path) -> None:
    figures = _figures_module()
    assert set(figures.FIGURES) == {"1c", "2c", "2d", "2e", "3b", "4"}
    for name in ("2c", "2d"):  # the two drawn without ray casting (cheap)
        figures.FIGURES[name](tmp_path)
    for made in tmp_path.iterdir():
        shipped = ROOT / "docs" / "images" / made.name
        assert f"docs/images/{made.name}" in README
        a = np.asarray(Image.open(made).convert("L"), float)
        b = np.asarray(Image.open(shipped).convert("L"), float)
        assert a.shape == b.shape and np.abs(a - b).mean() < 1.0
    # The height field is bright on the lizard and dark off it.
    grey = np.asarray(Image.open(tmp_path / "paper-2d-height-field.png"))
    assert grey.max() == 255 and grey.min() == 40
