"""Bitmap stack output: one PNG per layer and a manifest, in a zip archive."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path

from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.parallel import Job, Workers, as_executor
from slicer.raster.archive import ZipWriter
from slicer.raster.bitmap import Grid, RasterStats
from slicer.raster.jobs import ImageJob, LayerImage, add_stats, image_layer
from slicer.raster.placement import LayerPlan
from slicer.sample import prisms

__all__ = ["StackResult", "check_image_size", "layer_images", "write_png_stack"]

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class StackResult:
    """What a bitmap stack holds: layer count, image size and the work done."""

    layers: int
    width: int
    height: int
    solid_mm3: float
    stats: RasterStats


def check_image_size(grid: Grid, max_px: int) -> None:
    """Refuse images larger than the machine takes (``max_px`` pixels on a side)."""
    if grid.nx > max_px or grid.ny > max_px:
        raise SlicingError(f"the layer image would be {grid.nx} x {grid.ny} px; the profile "
                           f"allows at most {max_px} px on a side ([machine] max_image_px)")


def layer_images(job: ImageJob, plan: LayerPlan, progress: Progress | None = None,
                 workers: Workers = None) -> Iterator[LayerImage]:
    """Each layer of ``plan`` encoded as ``job`` says, bottom up, made by ``workers``
    (an executor or a number of local processes) a bounded number ahead; the
    layers do not depend on who made them."""
    _ = job.shape.tape  # compile once, before forking
    zs = [float(z) for z in plan.z_model]
    # A prism's layers between its caps are one image: made once (no work counted again).
    flat = prisms.profile_layers(job.shape, zs)
    made = as_executor(workers).map(Job(image_layer, job), prisms.items(zs, flat))
    images = prisms.spread(made, flat, lambda im: replace(im, stats=(0,) * len(im.stats)))
    try:
        for i, image in enumerate(images):
            yield image
            if progress is not None:
                progress(i + 1, plan.count)
    finally:
        images.close()  # type: ignore[attr-defined]


def _r(v: float) -> float:
    return round(float(v), 6)


def write_png_stack(shape: Shape, plan: LayerPlan, out: Path, *, pitch: float,
                    antialias: bool = False, tile: int = 16, max_px: int = 16384,
                    meta: dict[str, object] | None = None,
                    progress: Progress | None = None,
                    workers: Workers = None) -> StackResult:
    """Write ``out`` (a zip): ``layers/NNNNN.png`` per layer and ``manifest.json``.

    Images cover the model's footprint on the bed with one empty pixel around it; row 0
    is the +y edge (a top view), column 0 the -x edge. 1-bit PNGs, or 8-bit grey with
    ``antialias``. The archive's bytes depend only on the model and the settings, not on
    ``workers`` (an executor or a number of local processes) that make the layers.
    """
    grid = plan.cover(pitch)
    check_image_size(grid, max_px)
    job = ImageJob(shape, plan.model_grid(grid), antialias, tile, check_edges=True,
                   bits=8 if antialias else 1)
    stats = RasterStats()
    layers = []
    total = 0.0
    with ZipWriter(out) as zw:
        for i, image in enumerate(layer_images(job, plan, progress, workers)):
            name = f"layers/{i:05d}.png"
            zw.add(name, image.png)
            add_stats(stats, image.stats)
            area = float(image.lit) / 255 * pitch * pitch
            total += area * plan.layer_height
            layers.append({"index": i, "file": name, "z_mm": _r(plan.z_top[i]),
                           "z_sampled_mm": _r(plan.z_model[i] + plan.offset[2]),
                           "area_mm2": _r(area)})
        manifest = {
            "format": "frepslice-bitmap-stack",
            "version": 1,
            **(meta or {}),
            "pixel_pitch_mm": _r(pitch),
            "layer_height_mm": _r(plan.layer_height),
            "origin_mm": [_r(grid.x0), _r(grid.y0)],
            "origin_is": "build-area coordinates of the lower-left corner of the image's "
                         "bottom-left pixel",
            "image_size_px": [grid.nx, grid.ny],
            "rows": "row 0 is the +y edge; columns increase with +x",
            "bit_depth": 8 if antialias else 1,
            "antialias": antialias,
            "model_offset_mm": [_r(v) for v in plan.offset],
            "layer_count": plan.count,
            "layers": layers,
        }
        zw.add("manifest.json", json.dumps(manifest, indent=1) + "\n")
    return StackResult(plan.count, grid.nx, grid.ny, total, stats)
