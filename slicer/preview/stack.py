"""Shaded images of a sliced function: the layers find the surface, the function places it.

Ray marching by intervals costs what the intervals' looseness costs (seconds on
deep polygon formulas). A slice has already found the solid's section at every
layer; drawn plane by plane into the camera's view they say, per ray, between
which two sampled planes the ray first enters the solid. A few evaluations of
the function along the ray then put the hit on the exact surface, and its
gradient gives the normal, so only the rays that meet the solid touch the
function and the cost does not depend on intervals at all.
"""

from __future__ import annotations

import numpy as np

from frep.box import Box
from frep.shape import Shape
from slicer.preview.render import MODEL_RGB, Camera, Render, camera_for, downsample, shade, surface_rgb
from slicer.preview.surface import surface_hits, surface_normals, window_hits
from slicer.preview.terrace import Plane, first_planes
from slicer.sample.layers import LayerStack

__all__ = ["render_stack", "stack_box", "stack_hits"]

#: Passes that try, on each ray, the depth a neighbour found nearer: the solid reaches a
#: little past the sections between planes (round the silhouette, thin edges that no
#: plane crosses), and each pass spreads such a find by one sample.
PASSES = 4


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
    origins = cam.rays(s).reshape(-1, 3)
    depth, value = stack_hits(shape, layers, cam, s)
    fine = cam.pixel / s
    hs, ws = height * s, width * s
    hit = np.isfinite(depth)
    pts = origins[hit] + depth[hit][:, None] * d
    normals = surface_normals(shape.tape, pts, value[hit], d, fine / 16)
    coloured = colour and bool(getattr(shape, "has_colour", False))
    base = surface_rgb(shape, pts, normals, fine) if coloured else MODEL_RGB
    rgba = np.zeros((len(origins), 4))
    rgba[hit, :3] = shade(normals, d, np.ones(len(pts)), base)
    rgba[hit, 3] = 1.0
    img, cover = downsample(rgba.reshape(hs, ws, 4), hit.reshape(hs, ws), s)
    return Render(img, cam, cover, coloured)


def stack_hits(shape: Shape, layers: LayerStack, cam: Camera, s: int) -> tuple[np.ndarray,
                                                                               np.ndarray]:
    """Where the rays of ``cam`` (``s`` a pixel side, :meth:`Camera.rays`) first meet the
    solid, found from its layers.

    Returns
    -------
    depth : (h*s * w*s,) float
        Ray parameter of each hit, row by row; inf where the ray misses.
    value : (h*s * w*s,) float
        The field there (about 0).
    """
    d = np.asarray(cam.direction)
    if d[2] >= 0:
        raise ValueError("the camera does not look down on the layers")
    off = np.asarray(layers.placement.offset, dtype=float)
    planes = [Plane(layer.z - layer.height / 2, layer.regions) for layer in layers.layers]
    first = first_planes(planes, cam, s, off)
    # Plane heights in the model's coordinates, bounded by the stack's bottom and top.
    levels = np.array([layers.layers[0].z - layers.layers[0].height,
                       *(p.z for p in planes), layers.height]) - off[2]
    origins = cam.rays(s).reshape(-1, 3)
    rays = np.nonzero(first)[0]
    fine = cam.pixel / s
    got, t, f = surface_hits(shape.tape, origins[rays], d, levels, first[rays], fine * 1e-3)
    depth, value = np.full(len(origins), np.inf), np.zeros(len(origins))
    depth[rays[got]], value[rays[got]] = t[got], f[got]
    span = float(np.max(np.diff(levels))) / -d[2]  # the most a plane spacing is along a ray
    _spread(shape, origins, d, depth, value, (cam.height * s, cam.width * s), span, fine)
    return depth, value


def _spread(shape: Shape, origins: np.ndarray, d: np.ndarray, depth: np.ndarray,
            value: np.ndarray, size: tuple[int, int], span: float, fine: float) -> None:
    """Look again on the rays whose hit lies deeper than their neighbours' say it should,
    near the depth they say; updates ``depth`` (hit parameters, inf for none) and
    ``value`` (the field there) in place.

    Planes may miss the solid on a ray that crosses it only between two of them
    (round the silhouette, thin edges), and a bracket holding several crossings
    may give a later one; a neighbour that found the nearer one shows where.
    """
    tried = np.full(len(depth), np.inf)  # the depth each ray was last looked near
    for _ in range(PASSES):
        ids, guess = _suspects(depth.reshape(size), fine)
        fresh = guess < tried[ids] - fine
        ids, guess = ids[fresh], guess[fresh]
        if not ids.size:
            return
        tried[ids] = guess
        t0 = guess - span
        t1 = np.minimum(guess + span, depth[ids])
        found, t, f = window_hits(shape.tape, origins[ids], d, t0, t1, fine / 2, fine * 1e-3)
        better = found & (t < depth[ids])
        depth[ids[better]], value[ids[better]] = t[better], f[better]


def _suspects(depth: np.ndarray,
              fine: float) -> tuple[np.ndarray, np.ndarray]:
    """Rays to look at again, each near its nearest neighbour's depth: misses
    beside a hit, and hits more than ``fine`` deeper than the mean of two opposite
    neighbours (where a smooth surface would be)."""
    h, w = depth.shape
    pad = np.pad(depth, 1, constant_values=np.inf)
    at = lambda dr, dc: pad[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]  # noqa: E731
    near = np.full(depth.shape, np.inf)
    mean = np.full(depth.shape, np.inf)
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a, b = at(dr, dc), at(-dr, -dc)
        np.minimum(near, np.minimum(a, b), out=near)
        np.minimum(mean, (a + b) / 2, out=mean)
    miss = ~np.isfinite(depth) & np.isfinite(near)
    deep = np.isfinite(depth) & (depth - mean > fine)
    ids = np.nonzero((miss | deep).reshape(-1))[0]
    return ids, near.reshape(-1)[ids]
