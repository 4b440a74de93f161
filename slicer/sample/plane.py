"""One plane of a model: its sample lattice, dense samples, and shapes that cut themselves."""

from __future__ import annotations

import math
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from frep.box import Box
from frep.eval_array import evaluate_xyz
from frep.shape import Shape
from frep.values import finite_field
from slicer.sample.adaptive import GridSpec

__all__ = ["MARGIN", "Sampler", "SelfSectioning", "lattice", "sample_plane"]

#: ``"adaptive"``: interval quadtree, samples only near the surface (the default);
#: ``"dense"``: every lattice sample, scikit-image contours (the reference).
Sampler = Literal["adaptive", "dense"]


#: Samples kept outside the bounding box on each side, to see the solid close.
MARGIN = 2


#: Points evaluated per batch of grid rows, bounding memory on large plates.
ROW_POINTS = 1 << 18


@runtime_checkable
class SelfSectioning(Protocol):
    """A shape that cuts itself exactly (a mesh) instead of being sampled.

    Its ``bbox`` is its exact extent; ``section_at(z)`` gives the section at
    height ``z`` (model coordinates): ``polygons`` (outer rings CCW) and
    ``crossings`` (rings that cross: the shape self-intersects there);
    ``open_at(z)`` says whether the plane crosses a hole left open.
    """

    def section_at(self, z: float) -> Any:
        """The exact section at ``z``, with ``polygons`` and ``crossings``."""
        ...

    def open_at(self, z: float) -> bool:
        """Whether the plane at ``z`` crosses an opening of the surface."""
        ...


def _grid_axis(lo: float, hi: float, pitch: float) -> np.ndarray:
    # Aligned to multiples of the pitch, so results do not depend on the box's origin.
    start = math.floor(lo / pitch) - MARGIN
    stop = math.ceil(hi / pitch) + MARGIN
    return np.arange(start, stop + 1) * pitch


def lattice(bbox: Box, z: float, pitch: float) -> GridSpec:
    """The sample lattice of the plane ``z`` over ``bbox``'s footprint (see :func:`sample_plane`)."""
    xs = _grid_axis(bbox.lo[0], bbox.hi[0], pitch)
    ys = _grid_axis(bbox.lo[1], bbox.hi[1], pitch)
    i0 = math.floor(bbox.lo[0] / pitch) - MARGIN
    j0 = math.floor(bbox.lo[1] / pitch) - MARGIN
    return GridSpec(i0, j0, int(xs.size), int(ys.size), pitch, z)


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
    return finite_field(vals), float(xs[0]), float(ys[0])  # NaN and inf: outside
