"""Shaded images of a sliced function: the layers find the surface, the function places it.

Ray marching by intervals costs what the intervals' looseness costs (seconds on
deep polygon formulas). A slice has already found the solid's section at every
layer; drawn plane by plane into the camera's view they say, per ray, between
which two sampled planes the ray first enters the solid. A few evaluations of
the function along the ray then put the hit on the exact surface; the plane
through neighbouring hits gives the normal (the function's gradient where the
neighbours lie on another surface). Only the rays that meet the solid touch
the function, so the cost does not depend on intervals at all.
"""

from __future__ import annotations

import numpy as np

from frep.box import Box
from frep.shape import Shape
from slicer.preview.render import (
    MODEL_RGB,
    Camera,
    Render,
    camera_for,
    downsample,
    shade,
    surface_rgb,
)
from slicer.preview.surface import (
    Hits,
    depth_normals,
    surface_hits,
    surface_normals,
    window_hits,
)
from slicer.preview.terrace import Plane, first_planes
from slicer.sample.layers import LayerStack

__all__ = ["ray_origins", "render_stack", "stack_box", "stack_hits"]

#: Passes that try, on each ray, the depth a neighbour found nearer: the solid reaches a
#: little past the sections between planes (round the silhouette, thin edges that no
#: plane crosses), and each pass spreads such a find by one sample.
PASSES = 4
#: Neighbouring hits further apart in depth than this many ray spacings lie on different
#: surfaces (a step seen edge-on); closer, their chord is a tangent.
JUMP = 4.0


def stack_box(layers: LayerStack) -> Box:
    """The box a stack of layers fills, in the model's coordinates (mm)."""
    off = np.asarray(layers.placement.offset, dtype=float)
    x0, y0, x1, y1 = layers.bounds
    bottom = layers.layers[0].z - layers.layers[0].height
    return Box.of(np.array([x0, y0, bottom]) - off, np.array([x1, y1, layers.height]) - off)


def render_stack(shape: Shape, layers: LayerStack, width: int, height: int | None = None,
                 view: str = "iso", *, supersample: int = 2, margin: float = 0.08,
                 colour: bool = True, box: Box | None = None) -> Render:
    """Shade ``shape`` as :func:`~slicer.preview.render.render_shape` does without plate or
    shadows, finding its surface from ``layers``, the stack it was sliced into.

    Parameters
    ----------
    shape : Shape
        The model, in its own coordinates.
    layers : LayerStack
        Its layers on the bed (``bed = model + placement.offset``).
    width, height : int
        Image size in pixels (height defaults to width).
    view : {"iso", "front"}
        A view looking down (the layers are crossed from above).
    supersample : int
        Rays per pixel side.
    margin : float
        Fraction of the image left free on each side.
    colour : bool
        Paint the model's own colours where it has them.
    box : Box, optional
        What the camera frames; the stack's box (:func:`stack_box`) by default.

    Returns
    -------
    Render
        ``image`` is RGBA, ``width x height``, transparent round the model.
    """
    if width < 1 or (height is not None and height < 1):
        raise ValueError("image size must be at least 1 pixel")
    if not layers.layers:
        raise ValueError("the layer stack is empty")
    height = width if height is None else height
    s = max(1, int(supersample))
    cam = camera_for(stack_box(layers) if box is None else box, view, width, height, margin)
    d = np.asarray(cam.direction)
    hits = stack_hits(shape, layers, cam, s)
    fine = cam.pixel / s
    hs, ws = height * s, width * s
    ids = np.nonzero(hits.hit)[0]
    pts = ray_origins(cam, s, ids) + hits.t[ids][:, None] * d
    frame = (d, np.asarray(cam.right), np.asarray(cam.up))
    normals, ok = depth_normals(hits.t.reshape(hs, ws), ids, frame, fine, JUMP * fine)
    # Where no neighbour shares the surface (edges, thin parts): the field's gradient.
    lone = np.nonzero(~ok)[0]
    normals[lone] = surface_normals(shape.tape, pts[lone], hits.f[ids[lone]], frame,
                                    fine / 16)
    coloured = colour and bool(getattr(shape, "has_colour", False))
    base = surface_rgb(shape, pts, normals, fine) if coloured else MODEL_RGB
    rgba = np.zeros((hs * ws, 4))
    rgba[ids, :3] = shade(normals, d, np.ones(len(pts)), base)
    rgba[ids, 3] = 1.0
    img, cover = downsample(rgba.reshape(hs, ws, 4), hits.hit.reshape(hs, ws), s)
    return Render(img, cam, cover, coloured)


def ray_origins(cam: Camera, s: int, ids: np.ndarray) -> np.ndarray:
    """Origins (k, 3) of the rays ``ids`` (k,) of :meth:`Camera.rays` (row by row)."""
    ws = cam.width * s
    row, col = np.divmod(np.asarray(ids, dtype=np.int64), ws)
    u = ((col + 0.5) / s - cam.width / 2) * cam.pixel
    v = (cam.height / 2 - (row + 0.5) / s) * cam.pixel
    r, up, d = (np.asarray(a) for a in (cam.right, cam.up, cam.direction))
    return np.asarray(cam.centre) - 1e4 * d + u[:, None] * r + v[:, None] * up


def stack_hits(shape: Shape, layers: LayerStack, cam: Camera, s: int) -> Hits:
    """Where the rays of ``cam`` (``s`` a pixel side, :meth:`Camera.rays`) first meet the
    solid, found from its layers; one entry per ray, row by row."""
    d = np.asarray(cam.direction)
    if d[2] >= 0:
        raise ValueError("the camera does not look down on the layers")
    off = np.asarray(layers.placement.offset, dtype=float)
    planes = [Plane(layer.z - layer.height / 2, layer.regions) for layer in layers.layers]
    first = first_planes(planes, cam, s, off)
    # Plane heights in the model's coordinates, bounded by the stack's bottom and top.
    levels = np.array([layers.layers[0].z - layers.layers[0].height,
                       *(p.z for p in planes), layers.height]) - off[2]
    n = len(first)
    rays = np.nonzero(first)[0]
    fine = cam.pixel / s
    found = surface_hits(shape.tape, ray_origins(cam, s, rays), d, levels, first[rays],
                         fine * 1e-2)
    out = Hits(np.zeros(n, dtype=bool), np.full(n, np.inf), np.zeros(n))
    got = rays[found.hit]
    out.hit[got] = True
    out.t[got], out.f[got] = found.t[found.hit], found.f[found.hit]
    span = float(np.max(np.diff(levels))) / -d[2]  # the most a plane spacing is along a ray
    _spread(shape, cam, s, out, span)
    return out


def _spread(shape: Shape, cam: Camera, s: int, hits: Hits, span: float) -> None:
    """Look again on the rays whose hit lies deeper than their neighbours' say it should,
    near the depth they say; updates ``hits`` in place.

    Planes may miss the solid on a ray that crosses it only between two of them
    (round the silhouette, thin edges), and a bracket holding several crossings
    may give a later one; a neighbour that found the nearer one shows where.
    After the first pass only the neighbours of rays that changed are looked at.
    """
    d = np.asarray(cam.direction)
    fine = cam.pixel / s
    h, w = cam.height * s, cam.width * s
    tried = np.full(len(hits.t), np.inf)  # the depth each ray was last looked near
    rays: np.ndarray | None = None
    for _ in range(PASSES):
        ids, guess = _suspects(hits.t, (h, w), rays, fine)
        fresh = guess < tried[ids] - fine
        ids, guess = ids[fresh], guess[fresh]
        if not ids.size:
            return
        tried[ids] = guess
        t0 = guess - span
        t1 = np.minimum(guess + span, hits.t[ids])
        found = window_hits(shape.tape, ray_origins(cam, s, ids), d, t0, t1, fine / 2,
                            fine * 1e-2)
        better = found.hit & (found.t < hits.t[ids])
        k = ids[better]
        hits.hit[k] = True
        hits.t[k], hits.f[k] = found.t[better], found.f[better]
        rays = _around(k, h, w)


#: Neighbour offsets (row, column) in opposite pairs: along the rows, the columns and
#: both diagonals.
_PAIRS = ((0, 1), (1, 0), (1, 1), (1, -1))


def _around(ids: np.ndarray, h: int, w: int) -> np.ndarray:
    """The samples next to ``ids`` (flat indices in an h x w image), each once."""
    row, col = np.divmod(ids, w)
    out = [np.clip(row + dr, 0, h - 1) * w + np.clip(col + dc, 0, w - 1)
           for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]
    return np.unique(np.concatenate(out)) if out else ids


def _suspects(depth: np.ndarray, size: tuple[int, int], rays: np.ndarray | None,
              fine: float) -> tuple[np.ndarray, np.ndarray]:
    """Of ``rays`` (flat indices into ``depth``, an image of ``size``; None for all),
    those to look at again, each near its nearest neighbour's depth: misses beside
    a hit, and hits more than ``fine`` deeper than the mean of two opposite
    neighbours (where a smooth surface would be)."""
    h, w = size
    pad = np.pad(depth.reshape(size), 1, constant_values=np.inf)
    if rays is None:  # whole images: slices, not gathers
        here = depth.reshape(size)
        at = lambda dr, dc: pad[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]  # noqa: E731
    else:
        flat = pad.reshape(-1)
        row, col = np.divmod(rays, w)
        centre = (row + 1) * (w + 2) + col + 1
        here = flat[centre]
        at = lambda dr, dc: flat[centre + dr * (w + 2) + dc]  # noqa: E731
    near = np.full(here.shape, np.inf)
    mean = np.full(here.shape, np.inf)
    for dr, dc in _PAIRS:
        a, b = at(dr, dc), at(-dr, -dc)
        np.minimum(near, np.minimum(a, b), out=near)
        np.minimum(mean, (a + b) / 2, out=mean)
    miss = ~np.isfinite(here) & np.isfinite(near)
    with np.errstate(invalid="ignore"):  # inf - inf where both are misses
        deep = np.isfinite(here) & (here - mean > fine)
    pick = np.nonzero((miss | deep).reshape(-1))[0]
    chosen = pick if rays is None else rays[pick]
    return chosen, near.reshape(-1)[pick]
