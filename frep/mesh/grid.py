"""A mesh's signed distance on a sparse grid: exact at the corners of cells near the surface."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

__all__ = ["SurfaceGrid"]

#: Cells per largest extent when no resolution is given.
CELLS = 128

#: Largest dense grid (cells) of the far-field estimate; coarser cells beyond it.
MAX_CELLS = 1 << 25

#: Surface samples per cell along a triangle's edges.
SAMPLES_PER_CELL = 1

#: Nearest surface samples whose triangles are candidates for the closest one.
CANDIDATES = 8

#: Interval bounds use this Lipschitz constant (trilinear interpolation of a
#: distance is at most sqrt(3)-Lipschitz) plus two cells of slack for the
#: seams between the band, the far field and the outside.
LIPSCHITZ = 2.0


@dataclass(frozen=True, eq=False)
class SurfaceGrid:
    """Signed distance (positive inside) of a closed mesh, interpolated from a sparse grid.

    Cells within about one cell of the surface (the band) store exact signed
    distances at their corners (closest point among candidate triangles found
    through a k-d tree of surface samples), interpolated trilinearly. Elsewhere
    the value is the distance to the band (a Euclidean distance transform of
    the band, signed by flood fill), and outside the grid minus the distance to
    the mesh's box.
    """

    origin: np.ndarray  # (3,) float64, corner of cell (0, 0, 0)
    h: float
    n: tuple[int, int, int]
    lo: np.ndarray  # (3,) mesh bounds
    hi: np.ndarray
    band_keys: np.ndarray  # (b,) int64 sorted cell keys of the band
    corner_keys: np.ndarray  # (c,) int64 sorted corner keys
    corner_values: np.ndarray  # (c,) float64 signed distance at those corners
    far: np.ndarray  # (n0, n1, n2) float32 estimate off the band

    @classmethod
    def build(cls, vertices: np.ndarray, faces: np.ndarray,
              resolution: float | None = None) -> SurfaceGrid:
        """Grid for the mesh ``(vertices (V, 3), faces (F, 3))`` with cells of ``resolution`` mm."""
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        ext = hi - lo
        h = float(resolution) if resolution else float(ext.max()) / CELLS
        pad = 3 * h
        n = np.ceil((ext + 2 * pad) / h).astype(np.int64) + 1
        if int(np.prod(n)) > MAX_CELLS:  # too fine for a dense far field: coarsen
            h *= (int(np.prod(n)) / MAX_CELLS) ** (1 / 3)
            pad = 3 * h
            n = np.ceil((ext + 2 * pad) / h).astype(np.int64) + 1
        origin = lo - pad
        tris = vertices[faces]
        exact = _Exact(tris, h)
        dims = (int(n[0]), int(n[1]), int(n[2]))
        cells = np.floor((exact.samples - origin) / h).astype(np.int64)
        cells = np.unique(_key(np.clip(cells, 0, n - 1), dims))
        band = np.unique((_unkey(cells, dims)[:, None, :] + _NEIGHBOURS[None]).reshape(-1, 3)
                         .clip(0, n - 1) @ _strides(dims))
        ijk = _unkey(band, dims)
        corners = np.unique((ijk[:, None, :] + _CORNERS[None]).reshape(-1, 3) @ _strides(dims))
        values = exact.signed(origin + _unkey(corners, dims) * h)
        ck = (ijk[:, None, :] + _CORNERS[None]) @ _strides(dims)
        centre = values[np.searchsorted(corners, ck)].mean(axis=1)
        far = _far_field(band, centre, dims, h, origin, exact)
        return cls(origin, h, dims, lo, hi, band, corners, values, far)

    def evaluate(self, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Signed distance estimates at (n,) coordinate arrays; (n,) float64."""
        x, y, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float),
                                      np.asarray(z, float))
        p = np.stack((x.ravel(), y.ravel(), z.ravel()), axis=1)
        # Outside the grid: the value at the nearest point of the grid, less the
        # distance to it (the distance is 1-Lipschitz, so this stays an estimate).
        top = self.origin + (np.array(self.n) - 1) * self.h * (1 - 1e-12)
        q = np.clip(p, self.origin, top)
        off = np.linalg.norm(p - q, axis=1)
        out = self._inside(q) - off
        out[~np.all(np.isfinite(p), axis=1)] = np.nan
        return out.reshape(x.shape)

    def _inside(self, p: np.ndarray) -> np.ndarray:
        """Values at (n, 3) points inside the grid."""
        g = (p - self.origin) / self.h
        with np.errstate(invalid="ignore"):
            ijk = np.clip(np.nan_to_num(np.floor(g)), 0, np.array(self.n) - 2).astype(np.int64)
        keys = ijk @ _strides(self.n)
        pos = np.searchsorted(self.band_keys, keys).clip(0, max(len(self.band_keys) - 1, 0))
        in_band = self.band_keys[pos] == keys if len(self.band_keys) else np.zeros(len(keys), bool)
        vals = self.far[ijk[:, 0], ijk[:, 1], ijk[:, 2]].astype(np.float64)
        if in_band.any():
            b = ijk[in_band]
            t = g[in_band] - b
            acc = np.zeros(len(b))
            for off in _CORNERS:
                ck = (b + off) @ _strides(self.n)
                v = self.corner_values[np.searchsorted(self.corner_keys, ck)]
                w = np.prod(np.where(off == 1, t, 1 - t), axis=1)
                acc += w * v
            vals[in_band] = acc
        return vals

    def bounds(self, xb: Any, yb: Any, zb: Any) -> tuple[np.ndarray, np.ndarray]:
        """Interval bounds over boxes ``(lo, hi)`` per axis (arrays): value at the centre +- L r."""
        lo = [np.asarray(b[0], float) for b in (xb, yb, zb)]
        hi = [np.asarray(b[1], float) for b in (xb, yb, zb)]
        with np.errstate(invalid="ignore"):
            c = [(a + b) / 2 for a, b in zip(lo, hi, strict=True)]
            r = np.sqrt(sum(((b - a) / 2) ** 2 for a, b in zip(lo, hi, strict=True)))
        v = self.evaluate(*c)
        slack = LIPSCHITZ * r + 2 * self.h
        low, high = v - slack, v + slack
        bad = ~np.isfinite(low) | ~np.isfinite(high)
        return np.where(bad, -np.inf, low), np.where(bad, np.inf, high)


_CORNERS = np.array([[i, j, k] for k in (0, 1) for j in (0, 1) for i in (0, 1)], dtype=np.int64)
_NEIGHBOURS = np.array([[i, j, k] for k in (-1, 0, 1) for j in (-1, 0, 1) for i in (-1, 0, 1)],
                       dtype=np.int64)


def _strides(dims: tuple[int, int, int]) -> np.ndarray:
    return np.array([1, dims[0], dims[0] * dims[1]], dtype=np.int64)


def _key(ijk: np.ndarray, dims: tuple[int, int, int]) -> np.ndarray:
    return ijk @ _strides(dims)


def _unkey(keys: np.ndarray, dims: tuple[int, int, int]) -> np.ndarray:
    i = keys % dims[0]
    j = (keys // dims[0]) % dims[1]
    k = keys // (dims[0] * dims[1])
    return np.stack((i, j, k), axis=1)


def _far_field(band: np.ndarray, band_centre: np.ndarray, dims: tuple[int, int, int], h: float,
               origin: np.ndarray, exact: _Exact) -> np.ndarray:
    """Distance to the band off it, signed per flood-filled region of the cells off the band."""
    mask = np.zeros(dims, dtype=bool)
    ijk = _unkey(band, dims)
    mask[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = True
    dist, near = ndimage.distance_transform_edt(~mask, return_indices=True)
    # Off the band: the distance to the nearest band cell's centre plus that
    # centre's own distance to the surface (its corners' mean), an upper bound.
    centre = np.zeros(dims, dtype=np.float32)
    centre[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = np.abs(band_centre)
    reach = dist * h + centre[near[0], near[1], near[2]]
    dist = dist.astype(np.float32)
    labels, count = ndimage.label(~mask)
    sign = np.full(count + 1, -1.0, dtype=np.float32)
    border = set(np.unique(np.concatenate([labels[0].ravel(), labels[-1].ravel(),
                                       labels[:, 0].ravel(), labels[:, -1].ravel(),
                                       labels[:, :, 0].ravel(), labels[:, :, -1].ravel()])).tolist())
    for lab, sl in enumerate(ndimage.find_objects(labels), start=1):
        if sl is None or lab in border:
            continue  # connected to the grid's edge: outside
        # A few cells of the region next to the band vote with their exact sign.
        here = labels[sl] == lab
        cells = np.argwhere(here & (dist[sl] <= 1.5))[:16]
        if len(cells) == 0:
            cells = np.argwhere(here)[:16]
        cells = cells + np.array([s.start for s in sl])
        votes = exact.signed(origin + (cells + 0.5) * h)
        sign[lab] = 1.0 if np.sum(np.sign(votes)) > 0 else -1.0
    return (sign[labels] * reach).astype(np.float32)


class _Exact:
    """Exact signed distance to the closest of a few candidate triangles."""

    def __init__(self, tris: np.ndarray, h: float) -> None:
        self.tris = tris
        n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        norm = np.linalg.norm(n, axis=1, keepdims=True)
        self.normals = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
        edge = np.max(np.linalg.norm(tris - np.roll(tris, 1, axis=1), axis=2), axis=1)
        m = np.clip(np.ceil(edge * SAMPLES_PER_CELL / h), 1, 256).astype(np.int64)
        pts, ids = [], []
        for mm in np.unique(m):  # one vectorised batch per subdivision level
            sel = np.flatnonzero(m == mm)
            bary = _barycentric(int(mm))
            pts.append(np.einsum("pk,fkd->fpd", bary, tris[sel]).reshape(-1, 3))
            ids.append(np.repeat(sel, len(bary)))
        self.samples = np.concatenate(pts)
        self.owner = np.concatenate(ids)
        self.tree = cKDTree(self.samples)

    def signed(self, points: np.ndarray, chunk: int = 1 << 16) -> np.ndarray:
        """(n,) signed distances, positive inside, for (n, 3) points."""
        from trimesh.triangles import closest_point

        out = np.empty(len(points))
        k = min(CANDIDATES, len(self.samples))
        for s in range(0, len(points), chunk):
            p = points[s:s + chunk]
            _, idx = self.tree.query(p, k=k)
            cand = np.sort(self.owner[idx.reshape(len(p), k)], axis=1)
            # Neighbouring samples mostly share a triangle: measure each pair once.
            fresh = np.ones(cand.shape, dtype=bool)
            fresh[:, 1:] = cand[:, 1:] != cand[:, :-1]
            rows, cols = np.nonzero(fresh)
            c = closest_point(self.tris[cand[rows, cols]], p[rows])
            d = np.zeros((len(p), k, 3))
            d[rows, cols] = p[rows] - c
            dist = np.full((len(p), k), np.inf)
            dist[rows, cols] = np.linalg.norm(d[rows, cols], axis=1)
            dmin = dist.min(axis=1)
            dot = np.einsum("nkd,nkd->nk", d, self.normals[cand])
            # Of the (near-)closest triangles, trust the one that faces the point
            # most squarely: at edges and corners the others can disagree.
            near = dist <= dmin[:, None] * (1 + 1e-9) + 1e-12
            score = np.where(near, np.abs(dot) / np.maximum(dist, 1e-300), -1.0)
            best = np.argmax(score, axis=1)
            sgn = -np.sign(dot[np.arange(len(p)), best])
            out[s:s + chunk] = np.where(sgn == 0, 1.0, sgn) * dmin
        return out


def _barycentric(m: int) -> np.ndarray:
    """Barycentric lattice of step 1/m (vertices included), plus the centroid; (P, 3)."""
    i, j = np.meshgrid(np.arange(m + 1), np.arange(m + 1), indexing="ij")
    keep = i + j <= m
    a, b = i[keep] / m, j[keep] / m
    lat = np.column_stack((1 - a - b, a, b))
    return np.vstack((lat, [[1 / 3, 1 / 3, 1 / 3]]))

