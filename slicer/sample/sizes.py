"""Coarse sizes of every layer before any is sliced: area and outline from a few planes.

A printer that is sent a model while it is still being sliced needs the time
left (M73) before the layers above are known. Their sizes, from a coarse look
at the field, say how the remaining work divides among them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from frep.box import Box
from frep.shape import Shape
from frep.values import inside
from slicer.sample.plane import sample_plane

__all__ = ["layer_sizes"]


def layer_sizes(shape: Shape, bbox: Box, zs: Sequence[float], *, planes: int = 48,
                cells: int = 48) -> np.ndarray:
    """Area (mm^2) and outline length (mm) of ``shape``'s section at each of ``zs``.

    At most ``planes`` of the heights are sampled, evenly spread, on a grid of
    ``cells`` samples across the box's longer side; the others are interpolated.
    The outline counts the grid edges between inside and outside samples, times
    ``pi / 4`` (a staircase is ``4 / pi`` times longer than the curve it follows,
    on average over directions).

    Returns
    -------
    (n, 2) float
        Per height: area, outline length.
    """
    n = len(zs)
    if n == 0:
        return np.zeros((0, 2))
    pitch = max(bbox.hi[0] - bbox.lo[0], bbox.hi[1] - bbox.lo[1], 1e-3) / cells
    picks = np.unique(np.linspace(0, n - 1, min(n, planes)).round().astype(int))
    found = np.zeros((picks.size, 2))
    for row, k in enumerate(picks):
        vals, _, _ = sample_plane(shape, bbox, float(zs[k]), pitch)
        ins = inside(vals)
        edges = np.count_nonzero(ins[:, 1:] != ins[:, :-1]) + \
            np.count_nonzero(ins[1:] != ins[:-1])
        found[row] = (np.count_nonzero(ins) * pitch * pitch, edges * pitch * math.pi / 4)
    every = np.arange(n)
    return np.column_stack([np.interp(every, picks, found[:, 0]),
                            np.interp(every, picks, found[:, 1])])
