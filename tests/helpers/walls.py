"""Wall thickness of a solid from a 3D Euclidean distance transform of its voxels.

The solid is sampled at voxel centres; each inside voxel's distance to the
nearest outside voxel (``scipy.ndimage.distance_transform_edt``) peaks on the
wall's mid-surface at half the wall plus half a voxel, so the ridge voxels
(local maxima over their 26 neighbours) give the local wall ``2 d - pitch``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy import ndimage

from frep.box import Box
from frep.shape import Shape


def voxels(shape: Shape, pitch: float, box: Box | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Inside mask (nx, ny, nz) of ``shape`` at voxel centres over ``box``, and the (3,) origin."""
    b = box or shape.bbox
    assert b is not None
    lo = np.asarray(b.lo) - pitch  # one empty voxel layer all round
    axes = [np.arange(a + pitch / 2, c + pitch, pitch) for a, c in zip(lo, b.hi, strict=True)]
    gx, gy, gz = np.meshgrid(*axes, indexing="ij")
    inside = shape.evaluate(np.c_[gx.ravel(), gy.ravel(), gz.ravel()]) >= 0
    return inside.reshape(gx.shape), np.array([ax[0] for ax in axes])


def wall_thicknesses(shape: Shape, pitch: float, box: Box | None = None,
                     keep: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """Local wall thickness (m,) in mm at the ridge voxels of ``shape``'s solid.

    ``keep`` takes the ridge voxels' centres (m, 3) and says which to count
    (e.g. away from cut ends, where the ridge runs out).
    """
    solid, origin = voxels(shape, pitch, box)
    dist = ndimage.distance_transform_edt(solid, sampling=pitch)
    ridge = solid & (dist >= ndimage.maximum_filter(dist, size=3)) & (dist > pitch)
    idx = np.argwhere(ridge)
    values = 2.0 * dist[ridge] - pitch / 4
    if keep is not None:
        mask = keep(origin + idx * pitch)
        values = values[mask]
    return values
