"""Perimeters over air: the stretches of a wall whose bead centre has no layer below it."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from slicer.plan.toolpaths import Feature, Path

__all__ = ["split_overhangs"]

#: Walls that can hang over the layer below.
WALLS = (Feature.EXTERNAL_PERIMETER, Feature.PERIMETER)

#: Shorter runs (in line widths) join their neighbours: a speed change every few
#: tenths of a millimetre would only make the wall uneven.
MIN_RUN = 2.0


def split_overhangs(paths: Sequence[Path], below: BaseGeometry | None) -> list[Path]:
    """``paths`` with each wall's stretches over air marked ``OVERHANG_PERIMETER``.

    A stretch is over air where the bead's centre line lies outside ``below``
    (the layer underneath and its support): more than half the bead has nothing
    to rest on, PrusaSlicer's test for an overhanging perimeter. A wall that is
    partly over air becomes consecutive open paths, in order, starting at its
    seam, so it is still printed in one go. ``below`` None (the first layer)
    leaves the paths as they are.
    """
    if below is None:
        return list(paths)
    shapely.prepare(below)
    out: list[Path] = []
    for p in paths:
        out.extend(_split(p, below) if p.feature in WALLS else (p,))
    return out


def _split(path: Path, below: BaseGeometry) -> list[Path]:
    pts = path.points
    if path.closed:
        pts = np.vstack((pts, pts[:1]))
    if len(pts) < 2:
        return [path]
    pts = _densify(pts, path.width)
    mid = (pts[1:] + pts[:-1]) / 2
    air = ~shapely.contains_xy(below, mid[:, 0], mid[:, 1])
    if not air.any():
        return [path]
    seg = np.hypot(*(pts[1:] - pts[:-1]).T)
    air = _smooth(air, seg, MIN_RUN * path.width)
    if air.all():
        return [Path(Feature.OVERHANG_PERIMETER, path.points, path.closed, path.width, path.area)]
    if not air.any():
        return [path]
    cuts = np.flatnonzero(np.diff(air.astype(np.int8))) + 1  # first segment of each new run
    out = []
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(air)], strict=True):
        feature = Feature.OVERHANG_PERIMETER if air[a] else path.feature
        out.append(Path(feature, pts[a:b + 1], False, path.width, path.area))
    return out


def _densify(pts: np.ndarray, step: float) -> np.ndarray:
    """(n, 2) points with extra ones so no segment is longer than ``step``."""
    d = np.hypot(*(pts[1:] - pts[:-1]).T)
    k = np.maximum(1, np.ceil(d / step).astype(int))
    if (k == 1).all():
        return pts
    # Segment i's points at 0, 1/k_i, ..., (k_i - 1)/k_i of the way along it.
    first = np.repeat(np.cumsum(k) - k, k)
    t = (np.arange(int(k.sum())) - first) / np.repeat(k, k)
    start = np.repeat(pts[:-1], k, axis=0)
    delta = np.repeat(pts[1:] - pts[:-1], k, axis=0)
    return np.vstack((start + delta * t[:, None], pts[-1:]))


def _smooth(air: np.ndarray, seg: np.ndarray, min_len: float) -> np.ndarray:
    """Runs of ``air`` shorter than ``min_len`` (mm) take their neighbours' value.

    The shortest run is flipped first, and again until none is short, so a long
    overhang with a brief touch of support stays one overhang.
    """
    air = air.copy()
    while True:
        edges = np.flatnonzero(np.diff(air.astype(np.int8))) + 1
        starts, ends = np.r_[0, edges], np.r_[edges, len(air)]
        if len(starts) == 1:
            return air
        lengths = np.array([seg[a:b].sum() for a, b in zip(starts, ends, strict=True)])
        k = int(np.argmin(lengths))
        if lengths[k] >= min_len:
            return air
        air[starts[k]:ends[k]] = not air[starts[k]]
