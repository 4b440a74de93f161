"""The straight extrusion moves of a layer's paths as whole arrays: ends, lengths, directions."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from slicer.plan.flow import bead_area
from slicer.plan.toolpaths import Path

__all__ = ["MIN_MOVE", "Segments", "extrusion_per_mm", "layer_segments", "path_flow",
           "walk_moves"]

#: Moves shorter than this (mm) are not written: the nozzle stays where it was.
MIN_MOVE = 1e-5


def extrusion_per_mm(width: float, height: float, filament_diameter: float) -> float:
    """Filament length per mm of an extruded line of ``width`` x ``height`` (mm).

    The line's cross-section is a rectangle with semicircular sides
    (``(w - h) h + pi h^2 / 4``, :func:`slicer.plan.flow.bead_area`, the model the
    planner spaces beads by), over the filament's cross-section.
    """
    return bead_area(width, height) / (math.pi * filament_diameter * filament_diameter / 4)


def path_flow(path: Path, height: float, filament_diameter: float) -> float:
    """Filament per mm of ``path``: its bead's cross-section (``area``, or the flat bead of
    its width and ``height``) over the filament's."""
    fil_area = math.pi * filament_diameter ** 2 / 4
    return path.area / fil_area if path.area > 0 else \
        extrusion_per_mm(path.width, height, filament_diameter)


def _flows(paths: Sequence[Path], height: float, filament_diameter: float) -> np.ndarray:
    """:func:`path_flow` of every path, (n,): the same operations on arrays."""
    width = np.array([p.width for p in paths], float)
    area = np.array([p.area for p in paths], float)
    d = filament_diameter
    flat = bead_area(width, height) / (math.pi * d * d / 4)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(area > 0, area / (math.pi * d ** 2 / 4), flat)


@dataclass(frozen=True)
class Segments:
    """Every path's moves, each path walked from its own first point, in one set of arrays.

    Path ``p`` owns rows ``bounds[p]:bounds[p + 1]``. ``xyf`` (n, 3) is each move's
    end point and filament (mm); ``length`` (n,) mm; ``u`` (n, 2) the unit direction.
    ``start`` and ``end`` are each path's first and last point (floats), ``clean``
    whether none of its moves is shorter than :data:`MIN_MOVE` (only then are the
    rows what the writer sends, when the nozzle is at ``start``), ``flow`` its
    filament per mm (:func:`path_flow`).
    """

    xyf: np.ndarray
    length: np.ndarray
    u: np.ndarray
    bounds: list[int]
    start: list[tuple[float, float]]
    end: list[tuple[float, float]]
    clean: list[bool]
    flow: list[float]


def layer_segments(paths: Sequence[Path], height: float, filament_diameter: float) -> Segments:
    """The moves of ``paths`` (a layer's, in print order) as one :class:`Segments`."""
    if not paths:
        return Segments(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 2)), [0], [], [], [], [])
    flow = _flows(paths, height, filament_diameter)
    sizes = np.array([len(p.points) for p in paths])
    closed = np.array([p.closed for p in paths])
    pts = np.concatenate([p.points for p in paths]).astype(float, copy=False)
    first = np.cumsum(sizes) - sizes
    moves = sizes - 1 + closed
    bounds = np.concatenate(([0], np.cumsum(moves)))
    # Move j of path p runs from point first + j to first + j + 1, the closing move
    # (j = size - 1) from the last point back to the first.
    owner = np.repeat(np.arange(len(paths)), moves)
    j = np.arange(bounds[-1]) - bounds[owner]
    prev = first[owner] + j
    target = np.where(j == sizes[owner] - 1, first[owner], prev + 1)
    d = pts[target] - pts[prev]
    length = np.fromiter(map(math.hypot, d[:, 0].tolist(), d[:, 1].tolist()), float, len(d))
    with np.errstate(divide="ignore", invalid="ignore"):
        u = d / length[:, None]
    xyf = np.zeros((len(d), 3))
    xyf[:, :2] = pts[target]
    xyf[:, 2] = length * flow[owner]
    tiny = np.concatenate(([0], np.cumsum(length < MIN_MOVE)))
    clean = (tiny[bounds[1:]] == tiny[bounds[:-1]]).tolist()
    last = np.where(closed, first, first + sizes - 1)
    return Segments(xyf, length, u, bounds.tolist(), list(map(tuple, pts[first].tolist())),
                    list(map(tuple, pts[last].tolist())), clean, flow.tolist())


def walk_moves(segs: Segments, p: int, x: float, y: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Path ``p``'s moves from the nozzle at (``x``, ``y``), one at a time: rows of
    ``xyf``, ``length`` and ``u`` for the moves sent (those of :data:`MIN_MOVE` or more
    from the last point sent)."""
    a, b = segs.bounds[p], segs.bounds[p + 1]
    k = segs.flow[p]
    rows, lengths, dirs = [], [], []
    for x1, y1, _ in segs.xyf[a:b].tolist():
        d = math.hypot(x1 - x, y1 - y)
        if d < MIN_MOVE:
            continue
        rows.append((x1, y1, d * k))
        lengths.append(d)
        dirs.append(((x1 - x) / d, (y1 - y) / d))
        x, y = x1, y1
    return (np.array(rows, float).reshape(-1, 3), np.array(lengths, float),
            np.array(dirs, float).reshape(-1, 2))
