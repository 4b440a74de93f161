"""Shaded images of a model's surface on the build plate, by interval ray marching."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw

from frep.box import Box
from frep.eval_array import evaluate_xyz
from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.preview.layers import MAX_PREVIEW_SIZE
from slicer.preview.raymarch import first_hits, ray_box, tight_box
from slicer.preview.views import VIEWS
from slicer.sample.extent import find_z_range, footprint

__all__ = ["VIEWS", "Camera", "Render", "camera_for", "downsample", "parse_size", "placed",
           "render_shape", "shade", "surface_rgb"]

MODEL_RGB = np.array([236.0, 112.0, 36.0]) / 255  # a filament orange
PLATE_RGB = np.array([206.0, 208.0, 212.0]) / 255
GRID_RGB = np.array([150.0, 152.0, 158.0]) / 255
BACKGROUND_RGB = np.array([250.0, 250.0, 252.0]) / 255
#: Direction towards the light: above, behind the viewer's left shoulder.
LIGHT = np.array([-0.35, -0.55, 0.76])
PLATE_THICKNESS = 3.0
_BEAM = 8  # pixels a side of a beam walked before its rays


@dataclass(frozen=True)
class Camera:
    """An orthographic camera: pixel (col, row) centres map to rays along ``direction``.

    ``centre`` (3,) is the point at the image centre, ``right``/``up`` (3,) unit
    vectors of the image plane, ``pixel`` the pixel size in mm.
    """

    direction: tuple[float, float, float]
    right: tuple[float, float, float]
    up: tuple[float, float, float]
    centre: tuple[float, float, float]
    pixel: float
    width: int
    height: int

    def project(self, points: np.ndarray) -> np.ndarray:
        """Image coordinates (col, row) of (n, 3) points, in pixels; (n, 2)."""
        p = np.asarray(points, dtype=float) - np.asarray(self.centre)
        u = p @ np.asarray(self.right) / self.pixel
        v = p @ np.asarray(self.up) / self.pixel
        return np.stack([u + self.width / 2, self.height / 2 - v], axis=1)

    def rays(self, supersample: int = 1, back: float = 1e4) -> np.ndarray:
        """Ray origins (h*s, w*s, 3), ``back`` mm behind the image plane."""
        s = supersample
        cols = (np.arange(self.width * s) + 0.5) / s - self.width / 2
        rows = self.height / 2 - (np.arange(self.height * s) + 0.5) / s
        u, v = np.meshgrid(cols * self.pixel, rows * self.pixel)
        r, up, d = (np.asarray(a) for a in (self.right, self.up, self.direction))
        return (np.asarray(self.centre) + u[..., None] * r + v[..., None] * up
                - back * d)


def _basis(view: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r} (choose from {', '.join(VIEWS)})")
    d = np.asarray(VIEWS[view], dtype=float)
    d /= np.linalg.norm(d)
    ref = np.array([0.0, 1.0, 0.0]) if abs(d[2]) > 0.999 else np.array([0.0, 0.0, 1.0])
    right = np.cross(d, ref)
    right /= np.linalg.norm(right)
    return d, right, np.cross(right, d)


def camera_for(box: Box, view: str, width: int, height: int, margin: float = 0.08) -> Camera:
    """A camera framing ``box`` with ``margin`` (fraction of the image) on each side."""
    d, right, up = _basis(view)
    corners = box.corners()
    u, v = corners @ right, corners @ up
    usable = 1 - 2 * margin
    pixel = max((u.max() - u.min()) / (width * usable), (v.max() - v.min()) / (height * usable),
                1e-6)
    c = np.asarray(box.center)
    # Centre the image on the box's projection, not its centre's (they differ off-axis).
    c = c + ((u.max() + u.min()) / 2 - c @ right) * right + ((v.max() + v.min()) / 2 - c @ up) * up
    return Camera(tuple(d), tuple(right), tuple(up), tuple(c), float(pixel), width, height)  # type: ignore[arg-type]


def solid_extent(shape: Shape) -> tuple[Box, float]:
    """The solid's own extent, found as the slicer finds it (occupied planes bisected to
    1 µm), and the sampling pitch (mm) used; SlicingError if the model is empty.

    The interval box (:func:`~slicer.preview.raymarch.tight_box`) bounds the
    solid but may exceed it by a cell; this is what a caption should measure.
    """
    try:
        rough = tight_box(shape)
    except ValueError as exc:  # unbounded, or proven empty: what slicing it says too
        raise SlicingError(str(exc)) from None
    pitch = max(float(max(rough.size)) / 512, 0.02)
    z0, z1 = find_z_range(shape, rough, pitch, step=4 * pitch)
    x0, y0, x1, y1 = footprint(shape.bounded(rough), pitch, 4 * pitch)
    return Box.of((x0, y0, z0), (x1, y1, z1)), pitch


def placed(shape: Shape, bed: tuple[float, float]) -> tuple[Shape, Box, Box]:
    """The shape centred on the bed and standing on z = 0, as the slicer places it.

    Returns the moved shape, a box round it for the rays (the extent padded by
    a sampling pitch, so sub-pitch features are not clipped) and its extent.
    """
    extent, pitch = solid_extent(shape)
    dx = bed[0] / 2 - (extent.lo[0] + extent.hi[0]) / 2
    dy = bed[1] / 2 - (extent.lo[1] + extent.hi[1]) / 2
    dz = -extent.lo[2]
    moved = shape.translate(dx, dy, dz)
    lo, hi = np.add(extent.lo, (dx, dy, dz)), np.add(extent.hi, (dx, dy, dz))
    return moved, Box.of(lo - pitch, hi + pitch), Box.of(lo, hi)


@dataclass(frozen=True)
class Render:
    """A rendered image with what it shows: RGBA pixels, the camera and the model mask.

    ``coverage`` (h, w) float is the fraction of each pixel's samples that hit the model;
    ``coloured`` says whether the surface shows the model's own colours.
    """

    image: Image.Image
    camera: Camera
    coverage: np.ndarray
    coloured: bool = False


def render_shape(shape: Shape, width: int = 400, height: int | None = None, view: str = "iso",
                 *, bed: tuple[float, float] | None = (250.0, 210.0), keep_position: bool = False,
                 plate: bool = True, shadows: bool = True, supersample: int = 2,
                 margin: float = 0.08, colour: bool = True, frame: Box | None = None) -> Render:
    """Shade the surface of ``shape`` as seen from ``view``.

    Parameters
    ----------
    shape : Shape
        A bounded solid, in millimetres.
    width, height : int
        Image size in pixels (height defaults to width).
    view : {"iso", "front", "top"}
    bed : (2,) float, optional
        Build plate size, mm. The model is centred on it at z = 0 unless
        ``keep_position``; None draws no plate and leaves the model where it is.
    plate : bool
        Draw the build plate (a grid at the spacing written in the corner); without
        it the background is transparent.
    supersample : int
        Rays per pixel side, for smooth edges.
    colour : bool
        Paint the surface in the model's own colours where it has them (a HyperFun
        model that writes ``s[1..3]``: RGB in 0..1, as ``hfp -ct``), else filament orange.
    frame : Box, optional
        What the camera frames when ``bed`` is None, instead of the solid's interval box.

    Returns
    -------
    Render
        ``image`` is RGBA, ``width x height``.
    """
    if width < 1 or (height is not None and height < 1):
        raise ValueError("image size must be at least 1 pixel")
    height = width if height is None else height
    s = max(1, int(supersample))
    if bed is not None and not keep_position:
        model, box, extent = placed(shape, bed)
    elif bed is not None:
        model = shape
        extent, pitch = solid_extent(shape)
        box = Box.of(np.subtract(extent.lo, pitch), np.add(extent.hi, pitch))
    else:  # thumbnails: no caption, the interval box frames it
        model, box = shape, tight_box(shape)
        extent = box
    cam = camera_for(box if frame is None or bed is not None else frame, view, width, height,
                     margin)
    d = np.asarray(cam.direction)
    origins = cam.rays(s).reshape(-1, 3)
    hs, ws = height * s, width * s
    fine = cam.pixel / s
    owner = _owners(cam, s)
    hit, t = first_hits(model, origins, d, box, fine, _group(owner, origins))
    pts = origins + np.where(hit, t, 0.0)[:, None] * d
    rgb = np.broadcast_to(BACKGROUND_RGB, (len(origins), 3)).copy()
    alpha = np.zeros(len(origins))
    normals = _normals(model, pts[hit], d, fine)
    lit = np.ones(hit.sum())
    if shadows:
        lit = 1 - 0.55 * _shadowed(model, box, pts[hit] + normals * 2 * fine, fine, owner[hit])
    coloured = colour and bool(getattr(model, "has_colour", False))
    base = surface_rgb(model, pts[hit], normals, fine) if coloured else MODEL_RGB
    rgb[hit] = shade(normals, d, lit, base)
    alpha[hit] = 1
    if plate and bed is not None:
        on_plate, prgb = _plate(origins[~hit], d, bed, box, fine, model if shadows else None,
                                owner[~hit])
        sub = np.nonzero(~hit)[0]
        rgb[sub[on_plate]] = prgb[on_plate]
        alpha[:] = 1
    rgba = np.concatenate([rgb, alpha[:, None]], axis=1).reshape(hs, ws, 4)
    img, cover = downsample(rgba, hit.reshape(hs, ws), s)
    if plate and bed is not None and min(width, height) >= 120:
        _label(img, extent, cam)
    return Render(img, cam, cover, coloured)


def downsample(rgba: np.ndarray, hit: np.ndarray, s: int) -> tuple[Image.Image, np.ndarray]:
    """An image from ``s x s`` samples a pixel, and each pixel's coverage.

    Parameters
    ----------
    rgba : (h*s, w*s, 4) float
        Samples, colours and alpha in 0..1.
    hit : (h*s, w*s) bool
        Samples that show the model.

    Returns
    -------
    image : PIL.Image.Image
        RGBA, ``w x h``; colours are averaged weighted by alpha, so edges against a
        transparent background stay clean.
    coverage : (h, w) float
        Fraction of each pixel's samples that hit the model.
    """
    cover = hit.astype(float)
    if s > 1:
        # Sums of s * s strided views: several times faster than a mean over two axes.
        mean = lambda a: sum(a[i::s, j::s] for i in range(s) for j in range(s)) / (s * s)  # noqa: E731
        premul = rgba.copy()
        premul[..., :3] *= rgba[..., 3:]
        premul, cover = mean(premul), mean(cover)
        a = premul[..., 3:]
        rgba = np.concatenate([premul[..., :3] / np.maximum(a, 1e-9), a], axis=-1)
    img = Image.fromarray(np.clip(rgba * 255 + 0.5, 0, 255).astype(np.uint8), "RGBA")
    return img, cover


def surface_rgb(shape: Shape, pts: np.ndarray, normals: np.ndarray, h: float) -> np.ndarray:
    """The model's own colours (n, 3) at surface points, orange where it gives none.

    Sampled a little inside, as colours are usually set where ``f >= 0``.
    """
    if not len(pts):
        return np.zeros((0, 3))
    rgb = shape.evaluate_colour(pts - normals * (h / 2))  # type: ignore[attr-defined]
    return np.where(np.isnan(rgb), MODEL_RGB, rgb)


def _owners(cam: Camera, s: int) -> np.ndarray:
    """Each ray's beam: squares of ``_BEAM`` pixels, row by row; (h*s * w*s,) int."""
    hs, ws = cam.height * s, cam.width * s
    side = _BEAM * s
    rows, cols = np.divmod(np.arange(hs * ws), ws)
    return (rows // side) * -(-ws // side) + cols // side


def _group(owner: np.ndarray, origins: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Beams for :func:`first_hits`: owners renumbered densely, and each beam's origin box."""
    _, dense = np.unique(owner, return_inverse=True)
    g = int(dense.max()) + 1 if dense.size else 0
    lo = np.full((g, 3), np.inf)
    hi = np.full((g, 3), -np.inf)
    for k in range(3):
        np.minimum.at(lo[:, k], dense, origins[:, k])
        np.maximum.at(hi[:, k], dense, origins[:, k])
    return dense, lo, hi


def _normals(shape: Shape, pts: np.ndarray, d: np.ndarray, h: float) -> np.ndarray:
    """Outward unit normals, -grad f / |grad f| by central differences; (n, 3)."""
    if not len(pts):
        return np.zeros((0, 3))
    g = np.empty_like(pts)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h / 2
        a, b = pts + e, pts - e
        g[:, k] = (evaluate_xyz(shape.tape, *a.T) - evaluate_xyz(shape.tape, *b.T)) / h
    return facing_unit(-g, d)


def facing_unit(n: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The normals ``n`` (k, 3) made unit and turned to face a viewer looking along ``d``
    (3,); where ``n`` vanishes or is not finite, ``-d``."""
    norm = np.linalg.norm(n, axis=1)
    bad = ~np.isfinite(norm) | (norm < 1e-12)
    n = np.where(bad[:, None], -d, n / np.where(bad, 1.0, norm)[:, None])
    # A normal facing away is a sampling artefact at a crease: face the viewer.
    flip = n @ d > 0
    n[flip] = -n[flip]
    return n


def shade(n: np.ndarray, d: np.ndarray, lit: np.ndarray,
           base: np.ndarray = MODEL_RGB) -> np.ndarray:
    """Lit colours (n, 3) of surface points with normals ``n``; ``base`` (3,) or (n, 3)."""
    light = LIGHT / np.linalg.norm(LIGHT)
    diffuse = np.clip(n @ light, 0, 1) * lit
    fill = np.clip(n @ -d, 0, 1)  # a weak light from the camera keeps shadowed sides readable
    half = light - d
    half /= np.linalg.norm(half)
    spec = np.clip(n @ half, 0, 1) ** 40 * lit
    c = base * (0.22 + 0.62 * diffuse + 0.22 * fill)[:, None] + 0.25 * spec[:, None]
    return np.clip(c, 0, 1)


def _shadowed(shape: Shape, box: Box, pts: np.ndarray, fine: float,
              owner: np.ndarray) -> np.ndarray:
    """1 where the way from ``pts`` (n, 3) to the light crosses the solid, else 0."""
    if not len(pts):
        return np.zeros(0)
    light = LIGHT / np.linalg.norm(LIGHT)
    # March from far along the light back towards the points: a hit before the
    # point is a blocker.
    far = 4 * max(box.size) + 10
    origins = pts + far * light
    # Neighbouring pixels' shadow rays are walked as beams first, like primary rays.
    hit, t = first_hits(shape, origins, -light, box, fine * 4, _group(owner, origins))
    return (hit & (t < far - fine)).astype(float)


def _plate(origins: np.ndarray, d: np.ndarray, bed: tuple[float, float], box: Box, fine: float,
           shadow_of: Shape | None, owner: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The build plate slab under z = 0: which rays meet it and their colours."""
    slab = Box.of((0.0, 0.0, -PLATE_THICKNESS), (bed[0], bed[1], 0.0))
    t0, t1 = ray_box(origins, d, slab)
    on = t0 <= t1
    p = origins + np.where(on, t0, 0.0)[:, None] * d
    grid = _grid(box)
    half = 0.6 * fine * 2  # lines about a pixel wide at 2x supersampling
    near = lambda v: np.abs(v - np.round(v / grid) * grid) < half  # noqa: E731
    top = np.abs(p[:, 2]) < 1e-6
    front = ~top & (np.abs(p[:, 1]) < 1e-6)
    side = ~top & ~front
    line = (top & (near(p[:, 0]) | near(p[:, 1]))) | (front & near(p[:, 0])) \
        | (side & near(p[:, 1]))
    rgb = np.where(line[:, None], GRID_RGB, PLATE_RGB)
    # Faces of the slab other than the top are darker, as they face away from the light.
    rgb = np.where(top[:, None], rgb, rgb * 0.8)
    if shadow_of is not None:
        shade = np.zeros(len(p))
        cand = np.nonzero(on & top)[0]
        if cand.size:
            shade[cand] = _shadowed(shadow_of, box, p[cand] + np.array([0, 0, 1e-3]), fine,
                                    owner[cand])
        rgb = rgb * (1 - 0.35 * shade)[:, None]
    return on, rgb


def _grid(box: Box) -> float:
    """Grid spacing, mm: about eight lines across the model's largest side."""
    return _nice(max(box.size) / 8)


def _nice(target: float) -> float:
    for exp in range(-1, 4):
        for base in (1, 2, 5):
            v = base * 10.0 ** exp
            if v >= target:
                return v
    return 10.0 ** 4


def _label(img: Image.Image, box: Box, cam: Camera) -> None:
    grid = _grid(box)
    size = box.size
    text = f"grid {grid:g} mm   model {size[0]:.1f} x {size[1]:.1f} x {size[2]:.1f} mm"
    ImageDraw.Draw(img).text((6, img.height - 14), text, fill=(60, 60, 70, 255))


def parse_size(text: str) -> tuple[int, int]:
    """``W`` or ``WxH`` in pixels; ValueError if malformed."""
    w, sep, h = text.lower().partition("x")
    if not (w.strip().isdigit() and (h.strip().isdigit() or not sep)):
        raise ValueError(f"image size {text!r}: expected W or WxH in pixels, e.g. 400 or 640x480")
    width, height = int(w), int(h) if sep else int(w)
    if not (1 <= width <= MAX_PREVIEW_SIZE and 1 <= height <= MAX_PREVIEW_SIZE):
        raise ValueError(f"image size {text!r} out of range 1..{MAX_PREVIEW_SIZE}")
    return width, height
