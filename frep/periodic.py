"""Triply periodic surfaces (gyroid, Schwarz P, diamond) as sheets of a given thickness."""

from __future__ import annotations

import math
from collections.abc import Callable

from frep._support import sq, sqrt
from frep.expr import X, Y, Z, BinOp, Expr, UnOp, binary, unary
from frep.gradient import gradient
from frep.shape import Shape, intersection

__all__ = ["diamond", "gyroid", "lattice", "schwarz_p"]


def _sin(e: Expr) -> Expr:
    return unary(UnOp.SIN, e)


def _cos(e: Expr) -> Expr:
    return unary(UnOp.COS, e)


def _add(*terms: Expr) -> Expr:
    acc = terms[0]
    for t in terms[1:]:
        acc = binary(BinOp.ADD, acc, t)
    return acc


def _gyroid(x: Expr, y: Expr, z: Expr) -> Expr:
    return _add(binary(BinOp.MUL, _sin(x), _cos(y)), binary(BinOp.MUL, _sin(y), _cos(z)),
                binary(BinOp.MUL, _sin(z), _cos(x)))


def _schwarz_p(x: Expr, y: Expr, z: Expr) -> Expr:
    return _add(_cos(x), _cos(y), _cos(z))


def _diamond(x: Expr, y: Expr, z: Expr) -> Expr:
    sx, sy, sz, cx, cy, cz = _sin(x), _sin(y), _sin(z), _cos(x), _cos(y), _cos(z)

    def m3(a: Expr, b: Expr, c: Expr) -> Expr:
        return binary(BinOp.MUL, binary(BinOp.MUL, a, b), c)

    return _add(m3(sx, sy, sz), m3(sx, cy, cz), m3(cx, sy, cz), m3(cx, cy, sz))


def _sheet(level: Callable[[Expr, Expr, Expr], Expr], period: float, thickness: float) -> Shape:
    if not period > 0:
        raise ValueError(f"period must be positive, got {period}")
    if not thickness > 0:
        raise ValueError(f"thickness must be positive, got {thickness}")
    k = 2.0 * math.pi / period
    g = level(binary(BinOp.MUL, k, X), binary(BinOp.MUL, k, Y), binary(BinOp.MUL, k, Z))
    gx, gy, gz = gradient(g)
    # |g| / |grad g| is the first-order distance to the surface g = 0, so the
    # sheet is about ``thickness`` mm thick wherever the surface is smooth.
    grad = sqrt(binary(BinOp.ADD, sq(gx) + sq(gy) + sq(gz), 1e-12))
    dist = binary(BinOp.DIV, unary(UnOp.ABS, g), grad)
    return Shape(binary(BinOp.SUB, thickness / 2.0, dist), None)


def gyroid(period: float, thickness: float) -> Shape:
    """Gyroid sheet ``sin x cos y + sin y cos z + sin z cos x = 0``, thickened (unbounded).

    ``period`` is the cell size in mm; ``thickness`` the wall thickness in mm
    (first order). Intersect with a bounded shape, e.g. with :func:`lattice`.
    """
    return _sheet(_gyroid, period, thickness)


def schwarz_p(period: float, thickness: float) -> Shape:
    """Schwarz P sheet ``cos x + cos y + cos z = 0``, thickened (unbounded)."""
    return _sheet(_schwarz_p, period, thickness)


def diamond(period: float, thickness: float) -> Shape:
    """Schwarz diamond sheet (``sin sin sin + sin cos cos + cos sin cos + cos cos sin = 0``)."""
    return _sheet(_diamond, period, thickness)


def lattice(shape: Shape, sheet: Shape) -> Shape:
    """``shape`` filled with (intersected by) a periodic ``sheet``; keeps ``shape``'s box."""
    return intersection(shape, sheet)
