"""Deformations as coordinate remaps: twist, taper, bend and periodic repetition."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from frep._support import clamp, sq, sqrt
from frep.box import Box
from frep.expr import X, Y, Z, BinOp, Expr, Remap, UnOp, binary, unary
from frep.shape import Shape

__all__ = ["bend", "repeat", "taper", "twist"]


def _need_box(shape: Shape, what: str) -> Box:
    if shape.bbox is None:
        raise ValueError(f"{what} needs a bounded shape (give it a box with Shape.bounded)")
    return shape.bbox


def twist(shape: Shape, z0: float, z1: float, angle0: float, angle1: float) -> Shape:
    """Twist about the z axis: the section at height z turns by an angle linear in z.

    The angle is ``angle0`` degrees at ``z0`` and ``angle1`` at ``z1`` (extrapolated
    linearly beyond, as HyperFun's ``hfTwistZ``). Each section is rotated, so
    section areas are preserved. The box is the circumscribed cylinder's.
    """
    if z0 == z1:
        raise ValueError("twist needs z0 != z1")
    b = _need_box(shape, "twist")
    t = binary(BinOp.DIV, binary(BinOp.SUB, Z, float(z0)), float(z1 - z0))
    th = binary(BinOp.ADD, math.radians(angle0),
                binary(BinOp.MUL, math.radians(angle1 - angle0), t))
    c, s = unary(UnOp.COS, th), unary(UnOp.SIN, th)
    # Inverse rotation: the point is turned back by the angle before sampling.
    xr = binary(BinOp.ADD, binary(BinOp.MUL, c, X), binary(BinOp.MUL, s, Y))
    yr = binary(BinOp.SUB, binary(BinOp.MUL, c, Y), binary(BinOp.MUL, s, X))
    r = max(math.hypot(x, y) for x in (b.lo[0], b.hi[0]) for y in (b.lo[1], b.hi[1]))
    return Shape(Remap(shape.field, xr, yr, Z), Box.of((-r, -r, b.lo[2]), (r, r, b.hi[2])))


def taper(shape: Shape, z0: float, z1: float, s0: float, s1: float) -> Shape:
    """Scale sections about the z axis by ``s0`` below ``z0``, ``s1`` above ``z1``, linear between.

    Section areas scale by ``s(z)^2`` (as HyperFun's ``hfTaperZ``, whose factor
    is held constant outside ``[z0, z1]``).
    """
    if not (s0 > 0 and s1 > 0):
        raise ValueError(f"taper factors must be positive, got {s0}, {s1}")
    if not z0 < z1:
        raise ValueError(f"taper needs z0 < z1, got {z0}, {z1}")
    b = _need_box(shape, "taper")
    t = clamp(binary(BinOp.DIV, binary(BinOp.SUB, Z, float(z0)), float(z1 - z0)), 0.0, 1.0)
    s = binary(BinOp.ADD, float(s0), binary(BinOp.MUL, float(s1 - s0), t))
    field = Remap(shape.field, binary(BinOp.DIV, X, s), binary(BinOp.DIV, Y, s), Z)
    cand = [(b.lo[a] * k, b.hi[a] * k) for a in (0, 1) for k in (s0, s1)]
    xs = [v for v in cand[0] + cand[1]]
    ys = [v for v in cand[2] + cand[3]]
    return Shape(field, Box.of((min(xs), min(ys), b.lo[2]), (max(xs), max(ys), b.hi[2])))


def bend(shape: Shape, radius: float) -> Shape:
    """Bend the x axis onto a circle of ``radius`` in the x-z plane, centred at ``(0, 0, radius)``.

    A point at ``(x, y, z)`` of the straight shape goes to angle ``x / radius``
    and distance ``radius - z`` from the bend axis (the line ``x = 0, z = radius``
    along y): lengths along ``z = 0`` are kept. The shape must satisfy
    ``z < radius`` and ``|x| < pi * radius`` (no wrap-around).
    """
    if not radius > 0:
        raise ValueError(f"bend radius must be positive, got {radius}")
    b = _need_box(shape, "bend")
    if b.hi[2] >= radius or max(abs(b.lo[0]), abs(b.hi[0])) > math.pi * radius:
        raise ValueError("bend: the shape must lie below z = radius and within "
                         "|x| <= pi * radius")
    dz = binary(BinOp.SUB, float(radius), Z)
    theta = binary(BinOp.ATAN2, X, dz)
    r = sqrt(sq(X) + sq(dz))
    field = Remap(shape.field, binary(BinOp.MUL, float(radius), theta), Y,
                  binary(BinOp.SUB, float(radius), r))
    return Shape(field, _bent_box(b, radius))


def _bent_box(b: Box, radius: float) -> Box:
    # The image of [x0, x1] x [z0, z1] is an annular sector: its extremes are at
    # the corners and where the angle crosses a multiple of pi / 2.
    angles = [b.lo[0] / radius, b.hi[0] / radius]
    angles += [k * math.pi / 2 for k in range(-2, 3) if angles[0] < k * math.pi / 2 < angles[1]]
    radii = (radius - b.lo[2], radius - b.hi[2])
    xs = [math.sin(a) * r for a in angles for r in radii]
    zs = [radius - math.cos(a) * r for a in angles for r in radii]
    return Box.of((min(xs), b.lo[1], min(zs)), (max(xs), b.hi[1], max(zs)))


def repeat(shape: Shape, spacing: Sequence[float], count: Sequence[int]) -> Shape:
    """``count[i]`` copies along each axis, ``spacing[i]`` mm apart, starting at the shape.

    Each point is folded into its nearest copy's cell, ``x - s * clamp(round(x / s), 0,
    n - 1)``, so the program holds the shape once. Copies must not reach into
    their neighbours' cells: the shape's box has to lie within half a spacing of
    the origin on every repeated axis (ValueError otherwise).
    """
    b = _need_box(shape, "repeat")
    coords: list[Expr] = [X, Y, Z]
    lo, hi = list(b.lo), list(b.hi)
    for axis, (s, n) in enumerate(zip(spacing, count, strict=True)):
        n = int(n)
        if n < 1:
            raise ValueError(f"repeat count must be at least 1, got {n}")
        if n == 1:
            continue
        s = float(s)
        if not s > 0:
            raise ValueError(f"repeat spacing must be positive, got {s}")
        if b.lo[axis] < -s / 2 or b.hi[axis] > s / 2:
            raise ValueError(f"repeat: the shape spans {b.lo[axis]:g}..{b.hi[axis]:g} on axis "
                             f"{'xyz'[axis]}, wider than its cell (+-{s / 2:g})")
        v = (X, Y, Z)[axis]
        k = clamp(unary(UnOp.FLOOR, binary(BinOp.ADD, binary(BinOp.DIV, v, s), 0.5)),
                  0.0, float(n - 1))
        coords[axis] = binary(BinOp.SUB, v, binary(BinOp.MUL, s, k))
        hi[axis] += s * (n - 1)
    return Shape(Remap(shape.field, *coords), Box.of(np.array(lo), np.array(hi)))
