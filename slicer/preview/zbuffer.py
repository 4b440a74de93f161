"""Shaded images of a triangle mesh by a z-buffer in numpy, with the renders' camera and light."""

from __future__ import annotations

import numpy as np

from frep.box import Box
from slicer.preview.render import MODEL_RGB, Render, camera_for, downsample, shade

__all__ = ["render_mesh"]

#: Corners whose face turns more than this from the vertex's mean normal keep the
#: face's normal: edges of a cube stay sharp, a tessellated sphere shades smoothly.
CREASE_DEG = 40.0
#: Candidate samples (triangle, pixel) tested at once; bounds the memory of a pass.
_BATCH = 1 << 21


def render_mesh(vertices: np.ndarray, faces: np.ndarray, width: int, height: int | None = None,
                view: str = "iso", *, supersample: int = 2, margin: float = 0.08,
                closed: bool = False) -> Render:
    """Shade the triangles as :func:`~slicer.preview.render.render_shape` shades a
    function without plate or shadows: the same camera, light and colours,
    on a transparent background.

    Each sample takes the nearest triangle whose projection covers it; its normal
    is interpolated from the corners (smooth across edges under ``CREASE_DEG``),
    turned towards the viewer.

    Parameters
    ----------
    vertices : (n, 3) float
        Millimetres; the camera frames their bounds.
    faces : (m, 3) int
        Vertex indices of each triangle, counter-clockwise seen from outside
        (either winding is drawn; only the smoothing reads it).
    width, height : int
        Image size in pixels (height defaults to width).
    view : {"iso", "front", "top"}
    supersample : int
        Samples per pixel side, for smooth edges.
    margin : float
        Fraction of the image left free on each side.
    closed : bool
        The mesh is watertight and wound outward, so triangles facing away are
        hidden and are skipped (about half the work).

    Returns
    -------
    Render
        ``image`` is RGBA, ``width x height``; ``coverage`` (height, width) the
        fraction of each pixel's samples on the mesh.
    """
    if width < 1 or (height is not None and height < 1):
        raise ValueError("image size must be at least 1 pixel")
    height = width if height is None else height
    s = max(1, int(supersample))
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if not len(v) or not len(f):
        raise ValueError("the mesh has no triangles")
    cam = camera_for(Box.of(v.min(axis=0), v.max(axis=0)), view, width, height, margin)
    d = np.asarray(cam.direction)
    rel = v - np.asarray(cam.centre)
    # Sample units: sample (col, row) has its centre at (col + 0.5, row + 0.5).
    sx = (rel @ np.asarray(cam.right) / cam.pixel + width / 2) * s
    sy = (height / 2 - rel @ np.asarray(cam.up) / cam.pixel) * s
    hs, ws = height * s, width * s
    face, bary = _rasterise(sx, sy, rel @ d, f, ws, hs, closed)
    hit = face >= 0
    seen, which = np.unique(face[hit], return_inverse=True)
    corners = _corner_normals(v, f, seen)[which]  # (k, 3, 3)
    n = np.einsum("kc,kcj->kj", bary[hit], corners)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    n[n @ d > 0] *= -1  # the side facing the viewer, whatever the winding
    rgba = np.zeros((hs * ws, 4))
    rgba[hit, :3] = shade(n, d, np.ones(len(n)), MODEL_RGB)
    rgba[hit, 3] = 1.0
    img, cover = downsample(rgba.reshape(hs, ws, 4), hit.reshape(hs, ws), s)
    return Render(img, cam, cover)


def _corner_normals(v: np.ndarray, f: np.ndarray, which: np.ndarray) -> np.ndarray:
    """Unit normals (k, 3, 3) at the corners of faces ``which`` (k,): the vertex's mean
    normal, each face round it weighted by its angle there (so a cube's corner is
    the same however its squares are split), or the face's own across a crease."""
    unit = lambda a: a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-30)  # noqa: E731
    # Only the faces round the corners drawn contribute: a fraction of a large mesh.
    touched = np.zeros(len(v), dtype=bool)
    touched[f[which]] = True
    near = np.nonzero(touched[f[:, 0]] | touched[f[:, 1]] | touched[f[:, 2]])[0]
    fr = f[near]
    tri = v[fr]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # outward for CCW faces
    e = [unit(tri[:, (c + 1) % 3] - tri[:, c]) for c in range(3)]  # edge leaving corner c
    angle = np.stack([np.arccos(np.clip(-(e[c] * e[c - 1]).sum(axis=1), -1, 1))
                      for c in range(3)], axis=1)  # (r, 3)
    fu_near = unit(fn)
    vn = np.stack([np.bincount(fr.ravel(), (angle * fu_near[:, j:j + 1]).ravel(), len(v))
                   for j in range(3)], axis=1)
    fu = fu_near[np.searchsorted(near, which)]  # ``which`` is sorted and within ``near``
    cn = unit(vn[f[which]])
    smooth = (cn * fu[:, None, :]).sum(axis=2) > np.cos(np.radians(CREASE_DEG))
    return np.where(smooth[..., None], cn, fu[:, None, :])


def _rasterise(x: np.ndarray, y: np.ndarray, depth: np.ndarray, f: np.ndarray, w: int,
               h: int, cull: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The nearest triangle at each sample and its barycentric coordinates there.

    Parameters
    ----------
    x, y, depth : (n,) float
        Vertices in sample units (column, row) and their depth along the view.
    f : (m, 3) int
    w, h : int
        Samples per row and per column.
    cull : bool
        Skip the triangles facing away (clockwise on the screen, whose rows run down).

    Returns
    -------
    face : (h * w,) int
        Triangle index at each sample, row by row; -1 where none covers it.
    bary : (h * w, 3) float
        Weights of the triangle's corners at the sample centre.
    """
    tx, ty, tz = x[f], y[f], depth[f]
    area = ((tx[:, 1] - tx[:, 0]) * (ty[:, 2] - ty[:, 0])
            - (ty[:, 1] - ty[:, 0]) * (tx[:, 2] - tx[:, 0]))
    # Sample centres inside each triangle's bounding box, clipped to the image.
    # Elementwise over the three corners: reductions along a short axis are slow in numpy.
    lo = lambda a: np.minimum(np.minimum(a[:, 0], a[:, 1]), a[:, 2])  # noqa: E731
    hi = lambda a: np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])  # noqa: E731
    c0 = np.maximum(np.ceil(lo(tx) - 0.5), 0).astype(np.int64)
    c1 = np.minimum(np.floor(hi(tx) - 0.5), w - 1).astype(np.int64)
    r0 = np.maximum(np.ceil(lo(ty) - 0.5), 0).astype(np.int64)
    r1 = np.minimum(np.floor(hi(ty) - 0.5), h - 1).astype(np.int64)
    nx, ny = np.maximum(c1 - c0 + 1, 0), np.maximum(r1 - r0 + 1, 0)
    drawn = (area < -1e-12) if cull else (np.abs(area) > 1e-12)  # edge-on: nothing covered
    count = np.where(drawn, nx * ny, 0)
    zbuf = np.full(h * w, np.inf)
    face = np.full(h * w, -1, dtype=np.int64)
    bary = np.zeros((h * w, 3))
    tris = np.nonzero(count)[0]
    ends = np.cumsum(count[tris])
    start = 0
    while start < len(tris):
        # Whole triangles per pass, about _BATCH candidates (one triangle may exceed it).
        base = ends[start - 1] if start else 0
        stop = max(int(np.searchsorted(ends, base + _BATCH, side="right")), start + 1)
        t = np.repeat(tris[start:stop], count[tris[start:stop]])
        first = np.repeat(ends[start:stop] - count[tris[start:stop]] - base,
                          count[tris[start:stop]])
        k = np.arange(len(t)) - first
        col = c0[t] + k % nx[t]
        row = r0[t] + k // nx[t]
        px, py = col + 0.5, row + 0.5
        ax, ay, bx, by, cx, cy = (tx[t, 0], ty[t, 0], tx[t, 1], ty[t, 1], tx[t, 2], ty[t, 2])
        w0 = ((bx - px) * (cy - py) - (by - py) * (cx - px)) / area[t]
        w1 = ((cx - px) * (ay - py) - (cy - py) * (ax - px)) / area[t]
        w2 = 1.0 - w0 - w1
        eps = -1e-9  # samples on a shared edge belong to both triangles
        ok = (w0 >= eps) & (w1 >= eps) & (w2 >= eps)
        t, w0, w1, w2 = t[ok], w0[ok], w1[ok], w2[ok]
        pix = (row * w + col)[ok]
        z = w0 * tz[t, 0] + w1 * tz[t, 1] + w2 * tz[t, 2]
        order = np.lexsort((z, pix))
        pix, z = pix[order], z[order]
        nearest = np.ones(len(pix), dtype=bool)
        nearest[1:] = pix[1:] != pix[:-1]
        sel = order[nearest]
        pix, z = pix[nearest], z[nearest]
        better = z < zbuf[pix]
        sel, pix = sel[better], pix[better]
        zbuf[pix] = z[better]
        face[pix] = t[sel]
        bary[pix] = np.stack([w0[sel], w1[sel], w2[sel]], axis=1)
        start = stop
    return face, bary
