"""Prusa SL1 / SL1S archives: config.ini, prusaslicer.ini, layer PNGs and thumbnails."""

from __future__ import annotations

import datetime as dt
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image
from skimage import measure

from frep.shape import Shape
from slicer import __version__
from slicer.parallel import Workers
from slicer.raster.archive import ZipWriter, png_bytes
from slicer.raster.bitmap import Grid, RasterStats
from slicer.raster.jobs import ImageJob, add_stats
from slicer.raster.placement import LayerPlan
from slicer.raster.stack import check_image_size, layer_images
from slicer.settings.raster import RasterProfile

__all__ = ["THUMBNAILS", "Sl1Result", "display_image", "job_name", "write_sl1"]

Progress = Callable[[int, int], None]

#: Thumbnail sizes PrusaSlicer writes for the SL1 and SL1S.
THUMBNAILS = ((400, 400), (800, 480))

#: Colour of the solid in thumbnails (resin orange).
RESIN = np.array([255, 140, 20], dtype=np.float64)

VERSION = f"frepslice-{__version__}"


@dataclass(frozen=True)
class Sl1Result:
    """What an SL1 archive holds, and the islands that start without support.

    ``islands`` maps a layer index to the number of regions on it that touch
    nothing on the layer below (mid-air starts, which need supports).
    """

    layers: int
    used_ml: float
    print_time_s: float
    islands: dict[int, int]
    stats: RasterStats


def display_image(bmp: np.ndarray, profile: RasterProfile) -> np.ndarray:
    """A layer bitmap (rows going up in y, columns in x) as the printer's PNG pixels.

    In portrait orientation printer x runs down the image (row 0 is the +x end) and y
    across it; ``mirror_x`` and ``mirror_y`` flip the landscape image first, so the
    SL1S (portrait, mirrored in x) shows the model's top view.

    Returns
    -------
    (H, W) uint8
        (pixels_x, pixels_y) in portrait, (pixels_y, pixels_x) in landscape.
    """
    d = profile.display
    img = bmp[::-1]  # landscape top view: row 0 is the +y edge
    if d.mirror_x:
        img = img[:, ::-1]
    if d.mirror_y:
        img = img[::-1, :]
    if d.orientation == "portrait":
        img = np.rot90(img, k=-1)
    return np.ascontiguousarray(img)


def job_name(name: str) -> str:
    """A jobDir from a model name: letters, digits, ``_`` and ``-`` only."""
    stem = Path(name.split(":", 1)[-1]).stem
    return re.sub(r"[^A-Za-z0-9_-]+", "_", stem).strip("_") or "model"


def _exposures(profile: RasterProfile, count: int) -> np.ndarray:
    """Per-layer exposure: the first layer's, fading linearly over ``fade_layers``."""
    m = profile.material
    t = np.full(count, m.exposure_time)
    t[0] = m.exposure_time_first
    n = min(m.fade_layers, count - 1)
    if n > 0:
        k = np.arange(1, n + 1)
        t[1:n + 1] = m.exposure_time_first + (m.exposure_time - m.exposure_time_first) \
            * k / (n + 1)
    return t


def _ini(values: dict[str, object]) -> str:
    def fmt(v: object) -> str:
        if isinstance(v, bool):
            return "1" if v else "0"
        if isinstance(v, float):
            return f"{v:.6f}".rstrip("0").rstrip(".")
        return str(v)

    return "".join(f"{k} = {fmt(v)}\n" for k, v in sorted(values.items()))


def _islands(prev: np.ndarray | None, cur: np.ndarray) -> int:
    """Regions of ``cur`` (bool) touching nothing in ``prev``; none on the first layer."""
    if prev is None or not cur.any():
        return 0
    rows = np.flatnonzero(cur.any(axis=1))
    cols = np.flatnonzero(cur.any(axis=0))
    win = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
    labels = measure.label(cur[win], connectivity=2)
    held = np.unique(labels[prev[win] & cur[win]])
    return int(labels.max()) - int(np.count_nonzero(held))


def _thumbnail(top: np.ndarray, count: int, size: tuple[int, int]) -> bytes:
    """A top view: the solid's highest layer shaded from dark (low) to bright (high)."""
    w, h = size
    view = top[::-1]
    lit = view > 0
    canvas = np.full((h, w, 3), 32, dtype=np.uint8)
    if lit.any():
        rows = np.flatnonzero(lit.any(axis=1))
        cols = np.flatnonzero(lit.any(axis=0))
        view = view[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
        shade = 0.35 + 0.65 * view / max(count, 1)
        rgb = np.where((view > 0)[..., None], shade[..., None] * RESIN, 32).astype(np.uint8)
        scale = min((w - 16) / rgb.shape[1], (h - 16) / rgb.shape[0])
        tw, th = max(1, round(rgb.shape[1] * scale)), max(1, round(rgb.shape[0] * scale))
        small = np.asarray(Image.fromarray(rgb).resize((tw, th), Image.Resampling.BILINEAR))
        y0, x0 = (h - th) // 2, (w - tw) // 2
        canvas[y0:y0 + th, x0:x0 + tw] = small
    return png_bytes(canvas)


def write_sl1(shape: Shape, plan: LayerPlan, out: Path, profile: RasterProfile, *,
              name: str = "model", antialias: bool = False,
              timestamp: dt.datetime | None = None,
              progress: Progress | None = None, workers: Workers = None) -> Sl1Result:
    """Write ``out``, an archive the Prusa SL1 / SL1S firmware prints.

    Layers fill the whole display, in the printer's orientation and mirroring, as
    8-bit grey ``<jobDir>NNNNN.png``. ``config.ini`` holds the keys the firmware and
    other readers use (``numFast`` = layer count, ``numSlow`` = 0); ``prusaslicer.ini``
    the display geometry. ``timestamp`` (default: now, UTC) is the only input besides
    the model and the profile that the bytes depend on (``workers``, an executor or a
    number of local processes that make the layers, do not change them).
    """
    d, p = profile.display, profile.layers.pixel_pitch
    grid = Grid(0.0, 0.0, p, d.pixels_x, d.pixels_y)
    check_image_size(grid, profile.machine.max_image_px)
    job = job_name(name)
    images = ImageJob(shape, plan.model_grid(grid), antialias, profile.layers.tile,
                      check_edges=False, display=profile)
    stats = RasterStats()
    top = np.zeros((grid.ny, grid.nx), dtype=np.uint16)
    islands: dict[int, int] = {}
    prev: np.ndarray | None = None
    lit_sum = 0
    with ZipWriter(out) as zw:
        for i, image in enumerate(layer_images(images, plan, progress, workers)):
            zw.add(f"{job}{i:05d}.png", image.png)
            lit_sum += image.lit
            add_stats(stats, image.stats)
            assert image.mask is not None
            cur = np.unpackbits(np.frombuffer(image.mask, dtype=np.uint8),
                                count=grid.nx * grid.ny).reshape(grid.ny, grid.nx).astype(bool)
            top[cur] = i + 1
            found = _islands(prev, cur)
            if found:
                islands[i] = found
            prev = cur
        n = plan.count
        used_ml = lit_sum / 255 * p * p * plan.layer_height / 1000
        print_time = float(_exposures(profile, n).sum() + n * profile.material.layer_overhead)
        stamp = (timestamp or dt.datetime.now(dt.UTC)).astimezone(dt.UTC)
        m = profile.material
        zw.add("config.ini", _ini({
            "action": "print", "jobDir": job, "expTime": m.exposure_time,
            "expTimeFirst": m.exposure_time_first, "expUserProfile": 0, "hollow": 0,
            "fileCreationTimestamp": f"{stamp:%Y-%m-%d at %H:%M:%S} UTC",
            "layerHeight": plan.layer_height, "materialName": m.name,
            "numFade": m.fade_layers, "numFast": n, "numSlow": 0,
            "printProfile": f"{plan.layer_height:g} frepslice", "printTime": print_time,
            "printerModel": d.printer_model, "printerProfile": d.printer_profile,
            "printerVariant": d.printer_variant, "prusaSlicerVersion": VERSION,
            "usedMaterial": round(used_ml, 6),
        }))
        zw.add("prusaslicer.ini", _ini({
            "display_width": d.pixels_x * p, "display_height": d.pixels_y * p,
            "display_pixels_x": d.pixels_x, "display_pixels_y": d.pixels_y,
            "display_orientation": d.orientation, "display_mirror_x": d.mirror_x,
            "display_mirror_y": d.mirror_y, "gamma_correction": 1.0 if antialias else 0.0,
            "printer_model": d.printer_model, "printer_variant": d.printer_variant,
            "printer_technology": "SLA", "layer_height": plan.layer_height,
            "max_print_height": profile.machine.max_z, "exposure_time": m.exposure_time,
            "initial_exposure_time": m.exposure_time_first, "faded_layers": m.fade_layers,
            "material_settings_id": m.name, "printer_settings_id": d.printer_profile,
        }))
        for size in THUMBNAILS:
            zw.add(f"thumbnail/thumbnail{size[0]}x{size[1]}.png", _thumbnail(top, n, size))
    return Sl1Result(n, used_ml, print_time, islands, stats)
