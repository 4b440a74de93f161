"""Raster layers made by an executor: one layer's image or scan vectors from its context."""

from __future__ import annotations

from dataclasses import astuple, dataclass
from functools import cached_property
from typing import Any

import numpy as np
from shapely import affinity
from shapely.geometry import Polygon

from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.raster.archive import png_bytes
from slicer.raster.bitmap import Grid, Rasterizer, RasterStats
from slicer.raster.hatch import LayerScan, scan_layer
from slicer.sample.prisms import profile_shape
from slicer.sample.section import section
from slicer.settings.raster import Scan

__all__ = ["CliJob", "ImageJob", "LayerImage", "add_stats", "cli_layer", "image_layer"]


@dataclass(frozen=True)
class LayerImage:
    """One layer as the writer needs it: the PNG, the lit total, the solid mask, the work.

    ``lit`` is the sum of the pixel values (255 a full pixel); ``mask`` the
    pixels >= 128 packed 8 to a byte (:func:`numpy.packbits`, row-major over the
    bitmap's (ny, nx)), kept only when asked; ``stats`` the rasteriser's counts
    for this layer (:class:`~slicer.raster.bitmap.RasterStats` fields).
    """

    png: bytes
    lit: int
    mask: bytes | None
    stats: tuple[int, ...]


@dataclass(frozen=True)
class ImageJob:
    """What every layer image of a run shares.

    ``grid`` is in model coordinates; ``bits`` (1 or 8) the PNG depth of a stack
    (rows flipped to a top view); ``display``, when given, turns the bitmap into
    the printer's image instead (:func:`~slicer.raster.sl1.display_image` of a
    resin profile) and keeps the mask.
    """

    shape: Shape
    grid: Grid
    antialias: bool
    tile: int
    check_edges: bool
    bits: int = 1
    display: Any = None

    @cached_property
    def raster(self) -> Rasterizer:
        """The rasteriser, made once per process and reused for its layers."""
        return Rasterizer(self.shape, antialias=self.antialias, tile=self.tile)

    @cached_property
    def profile_raster(self) -> Rasterizer:
        """The rasteriser of a prism's profile (:mod:`slicer.sample.prisms`)."""
        return Rasterizer(profile_shape(self.shape), antialias=self.antialias, tile=self.tile)

    def __getstate__(self) -> dict[str, Any]:
        # The rasterisers are rebuilt where the job runs, not sent.
        return {k: v for k, v in self.__dict__.items() if k not in ("raster", "profile_raster")}


def image_layer(job: ImageJob, item: tuple[float, bool]) -> LayerImage:
    """The layer at model height ``z``, encoded for the writer; ``item`` is ``(z,
    profile)``, ``profile`` when a prism's profile gives the layer."""
    z, profile = item
    raster = job.profile_raster if profile else job.raster
    before = astuple(raster.stats)
    bmp = raster.layer(job.grid, z)
    # Only the centre's sign is exact: antialiased greys below 128 are estimates.
    if job.check_edges and max(bmp[0].max(), bmp[-1].max(), bmp[:, 0].max(),
                               bmp[:, -1].max()) >= 128:
        raise SlicingError(f"the solid reaches the edge of its layer image at z = "
                           f"{z:.3f} mm: give the model a larger bounding box "
                           "(Shape.bounded)")
    stats = tuple(b - a for a, b in zip(before, astuple(raster.stats), strict=True))
    lit = int(bmp.sum(dtype=np.int64))
    if job.display is None:
        return LayerImage(png_bytes(bmp[::-1], bits=job.bits), lit, None, stats)
    from slicer.raster.sl1 import display_image  # here: that module imports this one

    mask = np.packbits(bmp >= 128).tobytes()
    return LayerImage(png_bytes(display_image(bmp, job.display)), lit, mask, stats)


def add_stats(total: RasterStats, stats: tuple[int, ...]) -> None:
    """Add one layer's counts to ``total``."""
    for name, value in zip(RasterStats.__dataclass_fields__, stats, strict=True):
        setattr(total, name, getattr(total, name) + value)


@dataclass(frozen=True)
class CliJob:
    """What every layer of a CLI file shares: the model, where it sits, how it is scanned.

    ``profile``: a prism's section (model coordinates), cut once for the layers that
    have it (:mod:`slicer.sample.prisms`).
    """

    shape: Shape
    pitch: float
    offset: tuple[float, float, float]
    scan: Scan
    profile: tuple[Polygon, ...] = ()


def cli_layer(job: CliJob, item: tuple[int, float, bool]) -> LayerScan:
    """Layer ``i``'s contours and hatches from its section at model height ``z``, or
    from the prism's section where ``flat``."""
    i, z, flat = item
    bbox = job.shape.bbox
    assert bbox is not None
    cut = job.profile if flat else section(job.shape, bbox, z, job.pitch)
    regions = [affinity.translate(p, job.offset[0], job.offset[1]) for p in cut]
    s = job.scan
    return scan_layer(regions, i, beam_diameter=s.beam_diameter,
                      contour_offset=s.contour_offset, spacing=s.hatch_spacing,
                      angle=s.hatch_angle, angle_step=s.hatch_angle_step,
                      stripe=s.stripe_width)
