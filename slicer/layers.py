"""Stage 1: sample the model per layer at the machine's pitch into layer regions."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon

from frep.box import Box
from frep.eval_array import evaluate_xyz
from frep.shape import Shape
from slicer.contours import grid_contours, rings_to_polygons
from slicer.errors import SlicingError
from slicer.perimeters import polygons_of

__all__ = ["Layer", "LayerStack", "Placement", "find_z_range", "section", "slice_layers"]

Progress = Callable[[int, int], None]

#: Samples kept outside the bounding box on each side, to see the solid close.
MARGIN = 2

#: Points evaluated per batch of grid rows, bounding memory on large plates.
ROW_POINTS = 1 << 18

#: Largest deviation (mm) allowed when thinning contour vertices.
SIMPLIFY = 0.005

#: Samples per axis of the coarse look at a model larger than its bed.
COARSE = 48


@dataclass(frozen=True)
class Layer:
    """One layer's solid regions, in bed coordinates (mm).

    ``z`` is the top of the layer (the nozzle height), ``height`` its thickness;
    the model was sampled at ``z - height / 2``.
    """

    index: int
    z: float
    height: float
    regions: tuple[Polygon, ...]


@dataclass(frozen=True)
class Placement:
    """How model coordinates map to bed coordinates: ``bed = model + offset``."""

    offset: tuple[float, float, float]


@dataclass(frozen=True)
class LayerStack:
    """All layers of a model, bottom up, and where it sits on the bed."""

    layers: tuple[Layer, ...]
    placement: Placement
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax on the bed

    @property
    def height(self) -> float:
        """Height of the top layer, mm."""
        return self.layers[-1].z if self.layers else 0.0


def _grid_axis(lo: float, hi: float, pitch: float) -> np.ndarray:
    # Aligned to multiples of the pitch, so results do not depend on the box's origin.
    start = math.floor(lo / pitch) - MARGIN
    stop = math.ceil(hi / pitch) + MARGIN
    return np.arange(start, stop + 1) * pitch


def sample_plane(shape: Shape, bbox: Box, z: float, pitch: float) -> tuple[np.ndarray, float, float]:
    """Sample the field on the plane ``z`` over ``bbox``'s footprint.

    Returns
    -------
    values : (ny, nx) float64
    x0, y0 : float
        Coordinates of ``values[0, 0]``.
    """
    xs = _grid_axis(bbox.lo[0], bbox.hi[0], pitch)
    ys = _grid_axis(bbox.lo[1], bbox.hi[1], pitch)
    vals = np.zeros((ys.size, xs.size))
    rows = max(1, ROW_POINTS // xs.size)
    for j in range(0, ys.size, rows):
        gx, gy = np.meshgrid(xs, ys[j:j + rows])
        out = evaluate_xyz(shape.tape, gx.ravel(), gy.ravel(), np.full(gx.size, z))
        vals[j:j + rows] = out.reshape(gx.shape)
    vals[~np.isfinite(vals)] = -1.0  # undefined points count as outside
    return vals, float(xs[0]), float(ys[0])


def _check_border(vals: np.ndarray, z: float) -> None:
    border = np.concatenate((vals[0], vals[-1], vals[:, 0], vals[:, -1]))
    if np.any(border >= 0):
        raise SlicingError(
            f"the solid reaches its bounding box at z = {z:.3f} mm: give the model a "
            "larger bounding box (Shape.bounded)")


def section(shape: Shape, bbox: Box, z: float, pitch: float) -> list[Polygon]:
    """The model's section at height ``z`` (model coordinates) as oriented polygons."""
    vals, x0, y0 = sample_plane(shape, bbox, z, pitch)
    _check_border(vals, z)
    polys = rings_to_polygons(grid_contours(vals, x0, y0, pitch))
    # Drop the vertices that marching squares leaves every half pitch on
    # smooth curves; the tolerance is far below what a nozzle resolves.
    tol = min(SIMPLIFY, pitch / 4)
    return [q for p in polys for q in polygons_of(p.simplify(tol)) if q.area > 0]


def _occupied(shape: Shape, bbox: Box, z: float, pitch: float) -> bool:
    vals, _, _ = sample_plane(shape, bbox, z, pitch)
    return bool(np.any(vals >= 0))


def _bisect(shape: Shape, bbox: Box, empty: float, full: float, pitch: float,
            tol: float) -> float:
    while abs(full - empty) > tol:
        mid = (empty + full) / 2
        if _occupied(shape, bbox, mid, pitch):
            full = mid
        else:
            empty = mid
    return full


def find_z_range(shape: Shape, bbox: Box, pitch: float, step: float,
                 tol: float = 1e-3) -> tuple[float, float]:
    """Lowest and highest z where the solid has samples, to within ``tol`` mm.

    Planes are scanned ``step`` apart from each end of the box, then the first
    occupied one is bisected against its empty neighbour.
    """
    lo, hi = bbox.lo[2], bbox.hi[2]
    below = lo - MARGIN * pitch
    above = hi + MARGIN * pitch
    if _occupied(shape, bbox, below, pitch) or _occupied(shape, bbox, above, pitch):
        raise SlicingError("the solid reaches its bounding box in z: give the model a "
                           "larger bounding box (Shape.bounded)")
    zs = np.arange(lo, hi + step, step)
    zs = np.clip(zs, lo, hi)
    first = next((z for z in zs if _occupied(shape, bbox, z, pitch)), None)
    if first is None:
        raise SlicingError("the model is empty: no point of its bounding box is inside")
    last = next(z for z in zs[::-1] if _occupied(shape, bbox, z, pitch))
    zmin = _bisect(shape, bbox, max(below, first - step), first, pitch, tol)
    zmax = _bisect(shape, bbox, min(above, last + step), last, pitch, tol)
    return zmin, zmax


def _check_bbox(shape: Shape) -> Box:
    if shape.bbox is None:
        raise SlicingError("the model is unbounded: give it a bounding box (Shape.bounded)")
    return shape.bbox


def slice_layers(shape: Shape, *, layer_height: float, pitch: float,
                 bed: tuple[float, float, float], keep_position: bool = False,
                 progress: Progress | None = None) -> LayerStack:
    """Sample ``shape`` layer by layer into a :class:`LayerStack` on the bed.

    Parameters
    ----------
    shape : Shape
        The model, with a bounding box.
    layer_height, pitch : float
        Layer thickness and in-plane sampling pitch, mm.
    bed : (3,) float
        Build volume ``(x, y, z)`` in mm, origin at the bed's front-left corner.
    keep_position : bool
        Keep the model's coordinates instead of centring it on the bed and
        dropping it to z = 0.
    progress : callable(done, total), optional
        Called after each layer.
    """
    bbox = _check_bbox(shape)
    _early_size_check(shape, bbox, bed)
    zmin, zmax = find_z_range(shape, bbox, pitch, step=layer_height)
    if keep_position:
        if zmin < -1e-6:
            raise SlicingError(f"the model extends below the bed (lowest point z = {zmin:.3f} mm)"
                               "; drop --keep-position to place it on the bed")
        base = 0.0
    else:
        base = zmin
    height = zmax - base
    if height > bed[2] + 1e-9:
        raise SlicingError(f"the model is {height:.2f} mm tall; the build volume is "
                           f"{bed[2]:g} mm high")
    count = max(1, math.ceil(height / layer_height - 1e-6))
    raw: list[list[Polygon]] = []
    for i in range(count):
        raw.append(section(shape, bbox, base + (i + 0.5) * layer_height, pitch))
        if progress is not None:
            progress(i + 1, count)
    offset = _placement(raw, bed, keep_position, base)
    layers = tuple(
        Layer(i, (i + 1) * layer_height, layer_height,
              tuple(affinity.translate(p, offset[0], offset[1]) for p in polys))
        for i, polys in enumerate(raw)
    )
    bounds = _bounds([p for layer in layers for p in layer.regions])
    _check_fits(bounds, bed)
    return LayerStack(layers, Placement(offset), bounds)


def _early_size_check(shape: Shape, bbox: Box, bed: tuple[float, float, float]) -> None:
    """Refuse a model far larger than the bed before sampling it at full resolution."""
    if all(s <= b for s, b in zip(bbox.size, bed, strict=True)):
        return
    axes = [np.linspace(lo, hi, COARSE) for lo, hi in zip(bbox.lo, bbox.hi, strict=True)]
    g = np.meshgrid(*axes, indexing="ij")
    vals = evaluate_xyz(shape.tape, g[0].ravel(), g[1].ravel(), g[2].ravel())
    inside = vals >= 0
    if not inside.any():
        return  # too coarse to see: the full-resolution checks decide
    cell = np.array(bbox.size) / (COARSE - 1)
    pts = np.column_stack([a.ravel()[inside] for a in g])
    extent = pts.max(axis=0) - pts.min(axis=0) - 2 * cell
    for name, e, b in zip("xyz", extent, bed, strict=True):
        if e > b:
            raise SlicingError(f"the model is at least {e:.0f} mm in {name}; the build "
                               f"volume is {b:g} mm")


def _bounds(polys: list[Polygon]) -> tuple[float, float, float, float]:
    if not polys:
        raise SlicingError("the model has no printable section at this layer height and pitch")
    b = MultiPolygon(polys).bounds
    return (b[0], b[1], b[2], b[3])


def _placement(raw: list[list[Polygon]], bed: tuple[float, float, float], keep: bool,
               base: float) -> tuple[float, float, float]:
    if keep:
        return (0.0, 0.0, -base)
    b = _bounds([p for polys in raw for p in polys])
    return (bed[0] / 2 - (b[0] + b[2]) / 2, bed[1] / 2 - (b[1] + b[3]) / 2, -base)


def _check_fits(b: tuple[float, float, float, float], bed: tuple[float, float, float]) -> None:
    if b[0] < 0 or b[1] < 0 or b[2] > bed[0] or b[3] > bed[1]:
        raise SlicingError(
            f"the model does not fit the bed: it spans x {b[0]:.1f}..{b[2]:.1f}, "
            f"y {b[1]:.1f}..{b[3]:.1f} mm on a {bed[0]:g} x {bed[1]:g} mm bed")
