"""Reproduce the seed paper's figures from the gallery's models, as PNGs in docs/images/.

Pasko, Adzhiev, Sourin, Savchenko et al., Escher-inspired modelling with FRep:
Fig. 1c (Day and Night's row of ten shapes), Fig. 2c-e (Reptiles: the lizard
polygon, its height field, the relief), Fig. 3b (the Sphere Spirals solid) and
Fig. 4 (two views of Rind). Run by hand (it takes minutes: every image but the
two drawn ones is ray-cast by the slicer's renderer)::

    python docs/figures.py            # all figures
    python docs/figures.py 2c 2d      # some of them
"""

from __future__ import annotations

import argparse
import resource
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from frep.escher import day_and_night, reptile_relief, rind, sphere_spirals
from frep.escher.outlines import LIZARD
from frep.relief import height_field
from frep.shape import Shape
from slicer.preview.render import render_shape

OUT = Path(__file__).resolve().parent / "images"
ORANGE = (222, 110, 40)


def _render(shape: Shape, path: Path, view: str, width: int, height: int | None = None,
            plate: bool = True) -> None:
    bed = (250.0, 210.0) if plate else None
    image = render_shape(shape, width, height, view, bed=bed, plate=plate).image
    image.save(path)


def _outline_pixels(ring: np.ndarray, size: tuple[int, int], pad: float) -> tuple:
    lo, hi = ring.min(axis=0) - pad, ring.max(axis=0) + pad
    s = min(size[0] / (hi[0] - lo[0]), size[1] / (hi[1] - lo[1]))

    def px(p: np.ndarray) -> tuple[float, float]:
        return float((p[0] - lo[0]) * s), float(size[1] - (p[1] - lo[1]) * s)

    return px, lo, s


def fig_1c(out: Path) -> None:
    """The ten shapes from bird to square, in one row as in the paper (top view)."""
    _render(day_and_night(steps=10, columns=10), out / "paper-1c-day-and-night.png", "top",
            1500, 190, plate=False)


def fig_2c(out: Path) -> None:
    """The lizard polygon: its edges and vertices."""
    ring = np.asarray(LIZARD)
    size = (640, 400)
    px, _, _ = _outline_pixels(ring, size, 4.0)
    img = Image.new("RGB", size, "white")
    draw = ImageDraw.Draw(img)
    pts = [px(p) for p in ring]
    draw.polygon(pts, fill=(250, 226, 205), outline=ORANGE, width=2)
    for x, y in pts:
        draw.ellipse((x - 3, y - 3, x + 3, y + 3), fill=(60, 60, 60))
    img.save(out / "paper-2c-lizard-polygon.png")


def fig_2d(out: Path) -> None:
    """The height field D = min(3, max(0, F)) of the lizard's function, as grey levels."""
    ring = np.asarray(LIZARD)
    size = (640, 400)
    _, lo, s = _outline_pixels(ring, size, 4.0)
    xs = lo[0] + (np.arange(size[0]) + 0.5) / s
    ys = lo[1] + (size[1] - np.arange(size[1]) - 0.5) / s
    gx, gy = np.meshgrid(xs, ys)
    d = Shape(height_field(LIZARD, scale=1.0, clamp=3.0).field).evaluate(
        np.c_[gx.ravel(), gy.ravel(), np.zeros(gx.size)]).reshape(gx.shape)
    grey = (40 + 215 * d / 3.0).astype(np.uint8)
    Image.fromarray(grey, "L").save(out / "paper-2d-height-field.png")


def fig_2e(out: Path) -> None:
    """The relief: the height field added to the block's function."""
    _render(reptile_relief(), out / "paper-2e-relief.png", "iso", 640, 400)


def fig_3b(out: Path) -> None:
    """The Sphere Spirals solid."""
    _render(sphere_spirals(), out / "paper-3b-sphere-spirals.png", "iso", 400)


def fig_4(out: Path) -> None:
    """Rind from the front and from above at an angle."""
    shape = rind()
    _render(shape, out / "paper-4-rind-front.png", "front", 400)
    _render(shape, out / "paper-4-rind-iso.png", "iso", 400)


FIGURES: dict[str, Callable[[Path], None]] = {"1c": fig_1c, "2c": fig_2c, "2d": fig_2d,
                                          "2e": fig_2e, "3b": fig_3b, "4": fig_4}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("figures", nargs="*", default=list(FIGURES), choices=list(FIGURES))
    args = ap.parse_args()
    OUT.mkdir(exist_ok=True)
    for name in args.figures:
        start = resource.getrusage(resource.RUSAGE_SELF).ru_utime
        wall = time.monotonic()
        FIGURES[name](OUT)
        cpu = resource.getrusage(resource.RUSAGE_SELF).ru_utime - start
        print(f"Fig. {name}: {cpu:.1f} s CPU, {time.monotonic() - wall:.1f} s")


if __name__ == "__main__":
    main()
