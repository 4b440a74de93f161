"""Skeletal primitives: tubes along polylines and blobby (soft) objects."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from frep._support import clamp, sq, sqrt
from frep.box import Box
from frep.expr import X, Y, Z, BinOp, Expr, RFunc, RKind, UnOp, binary, unary
from frep.shape import Shape

__all__ = ["blobby", "capsule", "tube"]

Vec3 = Sequence[float]


def _dist_to_segment(a: np.ndarray, b: np.ndarray) -> Expr:
    d = b - a
    length2 = float(d @ d)
    px, py, pz = X - float(a[0]), Y - float(a[1]), Z - float(a[2])
    if length2 == 0:
        return sqrt(sq(px) + sq(py) + sq(pz))
    proj = (float(d[0]) / length2) * px + (float(d[1]) / length2) * py \
        + (float(d[2]) / length2) * pz
    t = clamp(proj, 0.0, 1.0)
    qx = binary(BinOp.SUB, px, binary(BinOp.MUL, float(d[0]), t))
    qy = binary(BinOp.SUB, py, binary(BinOp.MUL, float(d[1]), t))
    qz = binary(BinOp.SUB, pz, binary(BinOp.MUL, float(d[2]), t))
    return sqrt(sq(qx) + sq(qy) + sq(qz))


def capsule(a: Vec3, b: Vec3, radius: float) -> Shape:
    """Points within ``radius`` of the segment ``a-b``: ``r - dist`` (a signed distance)."""
    if not radius > 0:
        raise ValueError(f"radius must be positive, got {radius}")
    pa, pb = np.asarray(a, float), np.asarray(b, float)
    f = binary(BinOp.SUB, float(radius), _dist_to_segment(pa, pb))
    lo, hi = np.minimum(pa, pb) - radius, np.maximum(pa, pb) + radius
    return Shape(f, Box.of(lo, hi))


def tube(points: Sequence[Vec3], radius: float) -> Shape:
    """A tube of ``radius`` along the polyline ``points``: the max-union of capsules.

    Max (not R0) keeps the field the exact distance to the skeleton minus the
    radius, so the tube stays round at its joints.
    """
    pts = [np.asarray(p, float) for p in points]
    if len(pts) < 2:
        raise ValueError("a tube needs at least two points")
    parts = [capsule(a, b, radius) for a, b in zip(pts, pts[1:], strict=False)]
    field, bbox = parts[0].field, parts[0].bbox
    for p in parts[1:]:
        field = RFunc(RKind.UNION, field, p.field, 1.0)
        bbox = bbox.union(p.bbox)  # type: ignore[union-attr]
    return Shape(field, bbox)


def blobby(centres: Sequence[Vec3], radii: Sequence[float], threshold: float = 0.5) -> Shape:
    """Blinn's blobby object ``sum exp(-|p - c_i|^2 / r_i^2) - T``.

    Each term is at least ``T / n`` somewhere inside, so the solid lies within
    ``r_i * sqrt(ln(n / T))`` of some centre: that sets the box.
    """
    n = len(centres)
    if n == 0 or n != len(radii):
        raise ValueError("blobby needs as many radii as centres, at least one")
    if not 0 < threshold < n:
        raise ValueError(f"threshold must be in (0, {n}), got {threshold}")
    total: Expr | None = None
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    reach = math.sqrt(math.log(max(n / threshold, 1.0 + 1e-9)))
    for c, r in zip(centres, radii, strict=True):
        cx, cy, cz = (float(v) for v in c)
        r2 = sq(X - cx) + sq(Y - cy) + sq(Z - cz)
        term = unary(UnOp.EXP, binary(BinOp.MUL, -1.0 / (float(r) ** 2), r2))
        total = term if total is None else binary(BinOp.ADD, total, term)
        lo = np.minimum(lo, np.array(c, float) - r * reach)
        hi = np.maximum(hi, np.array(c, float) + r * reach)
    assert total is not None
    return Shape(binary(BinOp.SUB, total, float(threshold)), Box.of(lo, hi))
