"""Primitive solids in FRep form (f >= 0 inside), with exact bounding boxes."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from frep.box import Box
from frep.expr import X, Y, Z, BinOp, Expr, UnOp, binary, unary
from frep.shape import Shape, intersection

__all__ = ["box", "cone", "cylinder", "ellipsoid", "half_space", "sphere", "torus"]

Vec3 = Sequence[float]
_ORIGIN = (0.0, 0.0, 0.0)


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite positive number, got {value}")
    return v


def _finite(name: str, values: Vec3) -> tuple[float, float, float]:
    vs = tuple(float(v) for v in values)
    if len(vs) != 3 or not all(math.isfinite(v) for v in vs):
        raise ValueError(f"{name} must be three finite numbers, got {tuple(values)}")
    return vs  # type: ignore[return-value]


def _local(center: Vec3) -> tuple[Expr, Expr, Expr]:
    cx, cy, cz = _finite("center", center)
    return X - cx, Y - cy, Z - cz


def _sq(e: Expr) -> Expr:
    return unary(UnOp.SQUARE, e)


def _slab(coord: Expr, half: float) -> Expr:
    # Linear on each side of the faces, so sampled crossings are exact there.
    return half - unary(UnOp.ABS, coord)


def sphere(radius: float, center: Vec3 = _ORIGIN) -> Shape:
    """Ball: ``r^2 - |p - c|^2`` (HyperFun's hfSphere)."""
    r = _positive("radius", radius)
    x, y, z = _local(center)
    c = np.asarray(center, dtype=float)
    return Shape(r * r - (_sq(x) + _sq(y) + _sq(z)), Box.of(c - r, c + r))


def ellipsoid(radii: Vec3, center: Vec3 = _ORIGIN) -> Shape:
    """Ellipsoid with semi-axes ``radii``: ``1 - sum(((p - c) / a)^2)``."""
    a, b, cz = (_positive("radii", v) for v in radii)
    x, y, z = _local(center)
    c = np.asarray(center, dtype=float)
    f = 1.0 - (_sq(x / a) + _sq(y / b) + _sq(z / cz))
    return Shape(f, Box.of(c - (a, b, cz), c + (a, b, cz)))


def box(size: Vec3, center: Vec3 = _ORIGIN) -> Shape:
    """Rectangular block of edge lengths ``size`` centred at ``center``.

    The R0 intersection of three slabs ``h - |x - c|``.
    """
    hx, hy, hz = (_positive("size", v) / 2 for v in size)
    x, y, z = _local(center)
    c = np.asarray(center, dtype=float)
    f = intersection(
        intersection(Shape(_slab(x, hx)), Shape(_slab(y, hy))), Shape(_slab(z, hz))
    ).field
    return Shape(f, Box.of(c - (hx, hy, hz), c + (hx, hy, hz)))


def cylinder(radius: float, height: float, center: Vec3 = _ORIGIN) -> Shape:
    """Upright circular cylinder (axis along z) centred at ``center``."""
    r = _positive("radius", radius)
    h = _positive("height", height) / 2
    x, y, z = _local(center)
    c = np.asarray(center, dtype=float)
    f = intersection(Shape(r * r - (_sq(x) + _sq(y))), Shape(_slab(z, h))).field
    return Shape(f, Box.of(c - (r, r, h), c + (r, r, h)))


def cone(radius: float, height: float, center: Vec3 = _ORIGIN) -> Shape:
    """Upright cone: base of ``radius`` at the bottom, apex at the top, centred at ``center``."""
    r = _positive("radius", radius)
    hh = _positive("height", height) / 2
    x, y, z = _local(center)
    c = np.asarray(center, dtype=float)
    rho = unary(UnOp.SQRT, _sq(x) + _sq(y))
    side = binary(BinOp.MUL, r / (2 * hh), hh - z) - rho
    f = intersection(Shape(side), Shape(_slab(z, hh))).field
    return Shape(f, Box.of(c - (r, r, hh), c + (r, r, hh)))


def torus(major: float, minor: float, center: Vec3 = _ORIGIN) -> Shape:
    """Torus about the z axis: ``r^2 - (sqrt(x^2 + y^2) - R)^2 - z^2``."""
    big = _positive("major radius", major)
    small = _positive("minor radius", minor)
    if small >= big:
        raise ValueError("a torus needs its minor radius below its major radius")
    x, y, z = _local(center)
    c = np.asarray(center, dtype=float)
    rho = unary(UnOp.SQRT, _sq(x) + _sq(y))
    f = small * small - (_sq(rho - big) + _sq(z))
    ext = (big + small, big + small, small)
    return Shape(f, Box.of(c - ext, c + ext))


def half_space(normal: Vec3, offset: float = 0.0) -> Shape:
    """Points with ``normal . p <= offset`` (unbounded): ``offset - n . p``, n normalised."""
    n = np.asarray(_finite("normal", normal), dtype=float)
    length = float(np.linalg.norm(n))
    if not (length > 0 and math.isfinite(length) and math.isfinite(float(offset))):
        raise ValueError("half_space needs a finite non-zero normal and a finite offset")
    n = n / length
    f: Expr = binary(BinOp.SUB, float(offset), float(n[0]) * X + float(n[1]) * Y + float(n[2]) * Z)
    return Shape(f, None)
