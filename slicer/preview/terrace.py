"""The sampled layer each camera ray meets first: a layer stack drawn plane by plane."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from slicer.preview.render import Camera

__all__ = ["Plane", "first_planes"]


@dataclass(frozen=True)
class Plane:
    """One layer's regions where they were sampled: the section of the solid at ``z``."""

    z: float
    regions: tuple[Polygon, ...]


def first_planes(planes: Sequence[Plane], cam: Camera, s: int,
                 offset: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """For each ray of ``cam`` (``s`` a pixel side), the topmost plane whose regions it
    crosses.

    The camera must look down (``direction`` z < 0) and ``planes`` come in
    rising ``z``: a ray goes down, so the topmost plane it crosses inside a
    region is the first one, and the solid's surface lies between it and the
    plane above (where the ray is outside). ``offset`` (3,) is where the
    camera's origin lies in the planes' coordinates (a layer stack's placement).
    A ray counts as crossing a region where the sample centre is inside it
    (even-odd over the rings), exactly as a point test would say.

    Returns
    -------
    (h*s * w*s,) int
        Plane index + 1 per ray, row by row; 0 where the ray crosses no region.
    """
    ws, hs = cam.width * s, cam.height * s
    label = np.zeros(hs * ws, dtype=np.int32)
    edges = _edges(planes, cam, s, offset)
    if edges is None:
        return label.astype(np.int64)
    row, x, lab = _crossings(*edges, hs)
    if not len(row):
        return label.astype(np.int64)
    # Crossings sorted along each row of each plane pair up into spans (even-odd rule):
    # each closed ring crosses a row an even number of times.
    order = np.lexsort((x, row, lab))
    row, x, lab = row[order][0::2], x[order].reshape(-1, 2), lab[order][0::2]
    c0 = np.maximum(np.ceil(x[:, 0] - 0.5), 0).astype(np.int64)
    c1 = np.minimum(np.floor(x[:, 1] - 0.5), ws - 1).astype(np.int64)
    keep = c1 >= c0
    row, c0, lab = row[keep], c0[keep], lab[keep]
    count = (c1[keep] - c0 + 1).astype(np.int32)
    # Every sample of every span: its index, counted from the span's first sample.
    start = (row * ws + c0 - (np.cumsum(count) - count)).astype(np.int32)
    pix = np.repeat(start, count) + np.arange(int(count.sum()), dtype=np.int32)
    np.maximum.at(label, pix, np.repeat((lab + 1).astype(np.int32), count))
    return label.astype(np.int64)


def _edges(planes: Sequence[Plane], cam: Camera, s: int, offset: Sequence[float],
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Every ring edge of every plane in sample units: x0, y0, x1, y1 and plane index."""
    r, u = np.asarray(cam.right), np.asarray(cam.up)
    c = np.asarray(cam.centre) + np.asarray(offset, dtype=float)
    k = s / cam.pixel
    polys = [p for plane in planes for p in plane.regions]
    if not polys:
        return None
    which = np.repeat(np.arange(len(planes)), [len(p.regions) for p in planes])
    rings = shapely.get_rings(np.asarray(polys, dtype=object), return_index=True)
    coords, ring_of = shapely.get_coordinates(rings[0], return_index=True)
    plane_of = which[rings[1][ring_of]]
    z = np.array([p.z for p in planes])[plane_of]
    # Sample (col, row) has its centre at (col + 1/2, row + 1/2); rows run down the image.
    rel_x, rel_y, rel_z = coords[:, 0] - c[0], coords[:, 1] - c[1], z - c[2]
    sx = k * (rel_x * r[0] + rel_y * r[1] + rel_z * r[2]) + cam.width * s / 2
    sy = cam.height * s / 2 - k * (rel_x * u[0] + rel_y * u[1] + rel_z * u[2])
    # Consecutive points of one ring make an edge (rings are closed: last == first).
    same = ring_of[1:] == ring_of[:-1]
    return sx[:-1][same], sy[:-1][same], sx[1:][same], sy[1:][same], plane_of[:-1][same]


def _crossings(x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray,
               plane: np.ndarray, rows: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where edges cross sample-row centres ``row + 1/2`` (half-open in y, so a vertex on
    a row counts once): the row, the x there and the plane, one entry per crossing."""
    lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
    r0 = np.maximum(np.ceil(lo - 0.5), 0).astype(np.int64)
    r1 = np.minimum(np.ceil(hi - 0.5) - 1, rows - 1).astype(np.int64)
    count = np.maximum(r1 - r0 + 1, 0)
    e = np.repeat(np.arange(len(x0)), count)
    row = r0[e] + np.arange(len(e)) - np.repeat(np.cumsum(count) - count, count)
    yc = row + 0.5
    x = x0[e] + (yc - y0[e]) * (x1[e] - x0[e]) / (y1[e] - y0[e])
    return row, x, plane[e]
