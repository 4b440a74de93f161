"""Where a model sits in the build area, its layers, and the pixel grid that covers it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frep.box import Box
from frep.eval_interval import interval_sign, prepare
from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.raster.bitmap import Grid
from slicer.sample.extent import find_z_range

__all__ = ["LayerPlan", "footprint", "plan_layers"]

#: Cells per side of the finest footprint quadtree level.
FOOTPRINT_CELLS = 512


@dataclass(frozen=True)
class LayerPlan:
    """The layers of a placed model: ``bed = model + offset``.

    ``z_top[i]`` is the top of layer ``i`` on the bed; the model is sampled at
    ``z_model[i]`` (its mid-height, model coordinates). ``bounds`` is the model's
    footprint on the bed (xmin, ymin, xmax, ymax), conservative by a fraction of a mm.
    """

    offset: tuple[float, float, float]
    layer_height: float
    z_top: tuple[float, ...]
    z_model: tuple[float, ...]
    bounds: tuple[float, float, float, float]

    @property
    def count(self) -> int:
        """Number of layers."""
        return len(self.z_top)

    def model_grid(self, grid: Grid) -> Grid:
        """``grid`` (bed coordinates) moved into model coordinates."""
        return Grid(grid.x0 - self.offset[0], grid.y0 - self.offset[1], grid.pitch,
                    grid.nx, grid.ny)

    def cover(self, pitch: float, margin: int = 1) -> Grid:
        """The smallest grid of multiples of ``pitch`` on the bed holding the footprint,
        with ``margin`` empty pixels around it."""
        xmin, ymin, xmax, ymax = self.bounds
        i0 = math.floor(xmin / pitch + 1e-9) - margin
        j0 = math.floor(ymin / pitch + 1e-9) - margin
        i1 = math.ceil(xmax / pitch - 1e-9) + margin
        j1 = math.ceil(ymax / pitch - 1e-9) + margin
        return Grid(i0 * pitch, j0 * pitch, pitch, i1 - i0, j1 - j0)


def footprint(shape: Shape, zlo: float, zhi: float) -> tuple[float, float, float, float]:
    """A box holding the model's projection on the xy plane between ``zlo`` and ``zhi``.

    A quadtree over the bounding box drops columns the interval evaluator proves empty;
    the kept cells' bounds enclose the solid. Returns (xmin, ymin, xmax, ymax), model
    coordinates.
    """
    bbox = shape.bbox
    assert bbox is not None
    prog = prepare(shape.tape)
    lo = np.array(bbox.lo[:2])
    size = float(max(bbox.size[0], bbox.size[1], 1e-9))
    cells = np.array([[lo[0], lo[1], size]])
    finest = size / FOOTPRINT_CELLS
    while True:
        x, y, s = cells[:, 0], cells[:, 1], cells[:, 2]
        sign = interval_sign(prog, x, x + s, y, y + s, zlo, zhi)
        cells = cells[sign != -1]
        if not len(cells) or cells[0, 2] <= finest:
            break
        h = cells[:, 2:3] / 2
        cells = np.concatenate([np.column_stack((cells[:, 0:1] + dx * h, cells[:, 1:2] + dy * h, h))
                                for dx in (0, 1) for dy in (0, 1)])
    if not len(cells):
        raise SlicingError("the model is empty: no point of its bounding box is inside")
    xmin = max(bbox.lo[0], float(cells[:, 0].min()))
    ymin = max(bbox.lo[1], float(cells[:, 1].min()))
    xmax = min(bbox.hi[0], float((cells[:, 0] + cells[:, 2]).max()))
    ymax = min(bbox.hi[1], float((cells[:, 1] + cells[:, 2]).max()))
    return xmin, ymin, xmax, ymax


def plan_layers(shape: Shape, *, layer_height: float, pitch: float,
                build: tuple[float, float, float], keep_position: bool = False) -> LayerPlan:
    """Place ``shape`` in the build volume and list its layers.

    The model is centred in x and y and dropped to z = 0, as the FDM pipeline places
    it; ``keep_position`` keeps its coordinates (it must then lie above z = 0).

    Raises
    ------
    SlicingError
        For an unbounded or empty model, or one that does not fit the build volume.
    """
    if shape.bbox is None:
        raise SlicingError("the model is unbounded: give it a bounding box (Shape.bounded)")
    bbox: Box = shape.bbox
    zmin, zmax = find_z_range(shape, bbox, pitch, step=layer_height)
    if keep_position:
        if zmin < -1e-6:
            raise SlicingError(f"the model extends below the build plate (lowest point "
                               f"z = {zmin:.3f} mm); drop --keep-position to place it")
        base = 0.0
    else:
        base = zmin
    height = zmax - base
    if height > build[2] + 1e-9:
        raise SlicingError(f"the model is {height:.2f} mm tall; the build volume is "
                           f"{build[2]:g} mm high")
    count = max(1, math.ceil(height / layer_height - 1e-6))
    xmin, ymin, xmax, ymax = footprint(shape, zmin, zmax)
    if keep_position:
        offset = (0.0, 0.0, -base)
    else:
        offset = (build[0] / 2 - (xmin + xmax) / 2, build[1] / 2 - (ymin + ymax) / 2, -base)
    bounds = (xmin + offset[0], ymin + offset[1], xmax + offset[0], ymax + offset[1])
    if bounds[0] < -1e-9 or bounds[1] < -1e-9 or bounds[2] > build[0] + 1e-9 \
            or bounds[3] > build[1] + 1e-9:
        raise SlicingError(
            f"the model does not fit the build area: it spans x {bounds[0]:.1f}..{bounds[2]:.1f}, "
            f"y {bounds[1]:.1f}..{bounds[3]:.1f} mm in a {build[0]:g} x {build[1]:g} mm area")
    z_model = tuple(base + (i + 0.5) * layer_height for i in range(count))
    z_top = tuple(round((i + 1) * layer_height, 9) for i in range(count))
    return LayerPlan(offset, layer_height, z_top, z_model, bounds)
