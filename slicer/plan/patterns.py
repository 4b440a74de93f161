"""Sparse infill patterns beyond parallel lines: honeycomb, concentric, gyroid."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry
from skimage import measure

from frep.contours import polygons_of
from frep.eval_array import evaluate_xyz
from frep.expr import BinOp, Expr, UnOp, X, Y, Z, binary, unary
from frep.shape import Shape
from slicer.plan.lines import segments_of

__all__ = ["GYROID_SPACING", "concentric", "graded_gyroid", "gyroid", "gyroid_field", "honeycomb",
           "order_loops"]

#: Gyroid period per (width / density), measured: lines of width w cover about a
#: fraction ``density`` of a section when the period is ``GYROID_SPACING * w / density``.
GYROID_SPACING = 2.45


def honeycomb(area: BaseGeometry, width: float, density: float) -> list[np.ndarray]:
    """Regular hexagons on a grid fixed to the bed, clipped to ``area``.

    Hexagons of side ``a`` carry ``2 / (sqrt(3) a)`` mm of line per mm^2, so
    ``a = 2 width / (sqrt(3) density)``.
    """
    a = 2.0 * width / (math.sqrt(3.0) * density)
    x0, y0, x1, y1 = area.bounds
    dx, dy = math.sqrt(3.0) * a, 1.5 * a
    i0, i1 = math.floor(x0 / dx) - 1, math.ceil(x1 / dx) + 1
    j0, j1 = math.floor(y0 / dy) - 1, math.ceil(y1 / dy) + 1
    ang = np.radians(30.0 + 60.0 * np.arange(7))
    ring = a * np.column_stack([np.cos(ang), np.sin(ang)])  # (7, 2), closed
    edges = set()
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            c = np.array([dx * (i + 0.5 * (j % 2)), dy * j])
            pts = np.round(c + ring, 6)
            for p, q in zip(pts[:-1], pts[1:], strict=True):
                edges.add(tuple(sorted((tuple(p), tuple(q)))))
    merged = shapely.line_merge(shapely.MultiLineString([list(e) for e in edges]))
    return segments_of(shapely.intersection(merged, area))


def concentric(area: BaseGeometry, spacing: float) -> list[np.ndarray]:
    """Loops ``spacing`` apart, inward from the area's edge; (n, 2) open rings."""

    out = []
    cur = area.buffer(-spacing / 2)
    while not cur.is_empty:
        for poly in polygons_of(cur):
            for ring in (poly.exterior, *poly.interiors):
                pts = np.asarray(ring.coords)[:-1, :2]
                if len(pts) >= 3:
                    out.append(pts)
        cur = cur.buffer(-spacing)
    return out


def order_loops(loops: list[np.ndarray], start: tuple[float, float]) -> list[np.ndarray]:
    """Loops nearest-first, each rolled to start at its vertex nearest the nozzle."""
    left = list(loops)
    pos = np.asarray(start, dtype=float)
    out = []
    while left:
        d = [float(np.min(np.hypot(*(lp - pos).T))) for lp in left]
        lp = left.pop(int(np.argmin(d)))
        k = int(np.argmin(np.hypot(*(lp - pos).T)))
        lp = np.roll(lp, -k, axis=0)
        out.append(lp)
        pos = lp[0]
    return out


def _sin(e: Expr) -> Expr:
    return unary(UnOp.SIN, e)


def _cos(e: Expr) -> Expr:
    return unary(UnOp.COS, e)


def gyroid_field(period: float) -> Shape:
    """``sin x cos y + sin y cos z + sin z cos x`` at ``2 pi / period`` per mm (unbounded).

    The level set 0 is the gyroid surface itself (``frep.periodic.gyroid`` is the
    sheet around it, whose function loses the side).
    """
    k = 2.0 * math.pi / period
    x, y, z = (binary(BinOp.MUL, k, v) for v in (X, Y, Z))
    terms = [binary(BinOp.MUL, _sin(x), _cos(y)), binary(BinOp.MUL, _sin(y), _cos(z)),
             binary(BinOp.MUL, _sin(z), _cos(x))]
    return Shape(binary(BinOp.ADD, binary(BinOp.ADD, terms[0], terms[1]), terms[2]), None)


_FIELDS: dict[float, Shape] = {}


def gyroid(area: BaseGeometry, width: float, density: float, z: float) -> list[np.ndarray]:
    """The gyroid's section at height ``z``, contoured on a grid and clipped to ``area``.

    The field is sampled like a model (compiled once per period, evaluated on a
    lattice fixed to the bed so that layers stack) at a twentieth of the period.
    """
    period = GYROID_SPACING * width / density
    shape = _FIELDS.get(period)
    if shape is None:
        shape = _FIELDS.setdefault(period, gyroid_field(period))
    pitch = period / 20.0
    xs, ys, gx, gy = _lattice(area.bounds, pitch)
    vals = evaluate_xyz(shape.tape, gx.ravel(), gy.ravel(), np.full(gx.size, z)).reshape(gx.shape)
    return _zero_lines(vals, xs, ys, pitch, area)


def _gyroid_values(x: np.ndarray, y: np.ndarray, z: float, period: float) -> np.ndarray:
    k = 2.0 * math.pi / period
    return (np.sin(k * x) * np.cos(k * y) + np.sin(k * y) * math.cos(k * z)
            + math.sin(k * z) * np.cos(k * x))


def graded_gyroid(area: BaseGeometry, width: float, density: Callable[[np.ndarray], np.ndarray],
                  z: float, step: float = 0.05) -> list[np.ndarray]:
    """A gyroid whose period follows ``density`` (of (n, 2) points, 0..1) continuously.

    Where the density is ``d`` the field is the gyroid of period
    ``GYROID_SPACING * width / d``; between the periods of densities ``step``
    apart it blends the two linearly, so the curves run on unbroken as the
    density changes. Sampled at a twentieth of the shortest period in ``area``.
    """
    x0, y0, x1, y1 = area.bounds
    # The density is read on a coarse lattice and interpolated: it changes over
    # millimetres, the curves are sampled at a twentieth of a period.
    coarse = 0.5
    cxs = np.arange(x0 - coarse, x1 + 2 * coarse, coarse)
    cys = np.arange(y0 - coarse, y1 + 2 * coarse, coarse)
    cx, cy = np.meshgrid(cxs, cys, indexing="ij")
    dc = density(np.column_stack([cx.ravel(), cy.ravel()])).reshape(cx.shape)
    pitch = GYROID_SPACING * width / max(float(dc.max()), step) / 20.0
    xs, ys, gx, gy = _lattice(area.bounds, pitch)
    # scipy only for graded gyroids: a plain slice does not pay for its import.
    from scipy.interpolate import RegularGridInterpolator

    fine = RegularGridInterpolator((cxs, cys), dc, bounds_error=False, fill_value=None)
    d = np.maximum(fine(np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape), step)
    level = np.floor(d / step - 1e-9).astype(np.int64)
    frac = d / step - level
    vals = np.zeros_like(gx)
    for k in np.unique(np.concatenate([level, level + 1])):
        near = (level == k) | (level + 1 == k)
        if not near.any():
            continue
        g = _gyroid_values(gx, gy, z, GYROID_SPACING * width / max(k * step, step))
        weight = np.where(level == k, 1.0 - frac, np.where(level + 1 == k, frac, 0.0))
        vals += weight * g
    return _zero_lines(vals, xs, ys, pitch, area)


def _lattice(bounds: tuple[float, float, float, float], pitch: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Axes (nx,), (ny,) at multiples of ``pitch`` one step past ``bounds``, and their
    (nx, ny) meshgrid."""
    x0, y0, x1, y1 = bounds
    xs = (np.arange(math.floor(x0 / pitch) - 1, math.ceil(x1 / pitch) + 2)) * pitch
    ys = (np.arange(math.floor(y0 / pitch) - 1, math.ceil(y1 / pitch) + 2)) * pitch
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return xs, ys, gx, gy


def _zero_lines(vals: np.ndarray, xs: np.ndarray, ys: np.ndarray, pitch: float,
                area: BaseGeometry) -> list[np.ndarray]:
    """The zero curves of ``vals`` (sampled on the lattice ``xs`` x ``ys``), clipped to
    ``area``, as line segments."""
    lines = []
    for c in measure.find_contours(vals, 0.0):
        pts = np.column_stack([xs[0] + c[:, 0] * pitch, ys[0] + c[:, 1] * pitch])
        if len(pts) >= 2:
            lines.append(pts)
    if not lines:
        return []
    simplified = shapely.simplify([shapely.LineString(ln) for ln in lines], pitch / 10)
    return segments_of(shapely.intersection(shapely.MultiLineString(list(simplified)), area))
