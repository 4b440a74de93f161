"""Where a model is: its z range and footprint, found by bisecting planes, and the bed checks."""

from __future__ import annotations

import numpy as np
from shapely.geometry import MultiPolygon, Polygon

from frep.box import Box
from frep.eval_array import evaluate_xyz
from frep.expr import Remap, Var
from frep.shape import Shape
from frep.values import inside as is_inside
from slicer.errors import SlicingError
from slicer.sample.adaptive import plane_occupied
from slicer.sample.plane import MARGIN, Sampler, SelfSectioning, lattice, sample_plane

__all__ = ["check_bbox", "check_fits", "check_size", "find_z_range", "footprint",
           "section_bounds"]

#: Samples per axis of the coarse look at a model larger than its bed.
COARSE = 48


def _occupied(shape: Shape, bbox: Box, z: float, pitch: float,
              sampler: Sampler = "adaptive") -> bool:
    if sampler == "adaptive":
        return plane_occupied(shape.tape, lattice(bbox, z, pitch))
    vals, _, _ = sample_plane(shape, bbox, z, pitch)
    return bool(np.any(vals >= 0))


def _bisect(shape: Shape, bbox: Box, empty: float, full: float, pitch: float,
            tol: float, sampler: Sampler) -> float:
    while abs(full - empty) > tol:
        mid = (empty + full) / 2
        if _occupied(shape, bbox, mid, pitch, sampler):
            full = mid
        else:
            empty = mid
    return full


def find_z_range(shape: Shape, bbox: Box, pitch: float, step: float,
                 tol: float = 1e-3, *, sampler: Sampler = "adaptive",
                 axis: str = "z") -> tuple[float, float]:
    """Lowest and highest z where the solid has samples, to within ``tol`` mm.

    Planes are scanned ``step`` apart from each end of the box, then the first
    occupied one is bisected against its empty neighbour. With the adaptive
    sampler an empty plane usually costs a few interval evaluations. ``axis`` names
    the shape's axis that is z here, in messages (see :func:`footprint`).
    """
    lo, hi = bbox.lo[2], bbox.hi[2]
    if isinstance(shape, SelfSectioning):
        return lo, hi  # the box of an exactly cut shape is exact
    below = lo - MARGIN * pitch
    above = hi + MARGIN * pitch

    def occ(z: float) -> bool:
        return _occupied(shape, bbox, z, pitch, sampler)

    if occ(below) or occ(above):
        raise SlicingError(f"the solid reaches its bounding box in {axis}: give the model a "
                           "larger bounding box (Shape.bounded)")
    zs = np.arange(lo, hi + step, step)
    zs = np.clip(zs, lo, hi)
    first = next((z for z in zs if occ(z)), None)
    if first is None:
        raise SlicingError("the model is empty: no point of its bounding box is inside")
    last = next(z for z in zs[::-1] if occ(z))
    zmin = _bisect(shape, bbox, max(below, first - step), first, pitch, tol, sampler)
    zmax = _bisect(shape, bbox, min(above, last + step), last, pitch, tol, sampler)
    return zmin, zmax


def check_bbox(shape: Shape) -> Box:
    if shape.bbox is None:
        raise SlicingError("the model is unbounded: give it a bounding box (Shape.bounded)")
    return shape.bbox


def check_size(shape: Shape, bbox: Box, bed: tuple[float, float, float]) -> None:
    """Refuse a model far larger than the bed before sampling it at full resolution."""
    if all(s <= b for s, b in zip(bbox.size, bed, strict=True)):
        return
    if isinstance(shape, SelfSectioning):  # exact box: no need to look closer
        for name, e, b in zip("xyz", bbox.size, bed, strict=True):
            if e > b:
                raise SlicingError(f"the model is {e:.0f} mm in {name}; the build "
                                   f"volume is {b:g} mm")
        return
    axes = [np.linspace(lo, hi, COARSE) for lo, hi in zip(bbox.lo, bbox.hi, strict=True)]
    g = np.meshgrid(*axes, indexing="ij")
    inside = is_inside(evaluate_xyz(shape.tape, g[0].ravel(), g[1].ravel(), g[2].ravel()))
    if not inside.any():
        return  # too coarse to see: the full-resolution checks decide
    cell = np.array(bbox.size) / (COARSE - 1)
    pts = np.column_stack([a.ravel()[inside] for a in g])
    extent = pts.max(axis=0) - pts.min(axis=0) - 2 * cell
    for name, e, b in zip("xyz", extent, bed, strict=True):
        if e > b:
            raise SlicingError(f"the model is at least {e:.0f} mm in {name}; the build "
                               f"volume is {b:g} mm")


def section_bounds(polys: list[Polygon]) -> tuple[float, float, float, float]:
    if not polys:
        raise SlicingError("the model has no printable section at this layer height and pitch")
    b = MultiPolygon(polys).bounds
    return (b[0], b[1], b[2], b[3])


def check_fits(b: tuple[float, float, float, float], bed: tuple[float, float, float]) -> None:
    if b[0] < 0 or b[1] < 0 or b[2] > bed[0] or b[3] > bed[1]:
        raise SlicingError(
            f"the model does not fit the bed: it spans x {b[0]:.1f}..{b[2]:.1f}, "
            f"y {b[1]:.1f}..{b[3]:.1f} mm on a {bed[0]:g} x {bed[1]:g} mm bed")


def _axis_view(shape: Shape, bbox: Box, axis: int) -> Shape:
    """``shape`` with its ``axis`` coordinate moved to z, so z-planes of the view are
    ``axis``-planes of the shape (the other two keep their order)."""
    rest = [a for a in range(3) if a != axis]
    coords: list[Var] = [Var(0), Var(0), Var(0)]
    coords[rest[0]], coords[rest[1]], coords[axis] = Var(0), Var(1), Var(2)
    order = [*rest, axis]
    return Shape(Remap(shape.field, *coords),
                 Box.of(tuple(bbox.lo[a] for a in order), tuple(bbox.hi[a] for a in order)))


def footprint(shape: Shape, pitch: float, step: float,
              sampler: Sampler = "adaptive") -> tuple[float, float, float, float]:
    """The solid's extent in x and y (model coordinates, mm): xmin, ymin, xmax, ymax.

    Found like the z range (:func:`~slicer.sample.layers.find_z_range`): planes
    ``step`` apart scanned from each side of the box, the first occupied one
    bisected to 1 µm. It bounds every layer's section, so a model can be placed
    and checked against the bed before its layers are sampled.
    """
    bbox = check_bbox(shape)
    if isinstance(shape, SelfSectioning):
        return (bbox.lo[0], bbox.lo[1], bbox.hi[0], bbox.hi[1])
    views = [_axis_view(shape, bbox, axis) for axis in (0, 1)]
    (x0, x1), (y0, y1) = (find_z_range(v, v.bbox, pitch, step, sampler=sampler, axis=name)
                          for v, name in zip(views, "xy", strict=True))
    return (x0, y0, x1, y1)
