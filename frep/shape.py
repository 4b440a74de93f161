"""Solids as immutable values: a field expression (f >= 0 inside) and a bounding box."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from frep.box import Box
from frep.eval_array import evaluate_tape
from frep.expr import BinOp, Expr, Remap, RFunc, RKind, UnOp, X, Y, Z, as_expr, binary, unary
from frep.tape import Tape, compile_expr

__all__ = ["Shape", "complement", "difference", "intersection", "union"]


@dataclass(frozen=True, eq=False)
class Shape:
    """A solid: ``field(x, y, z) >= 0`` inside, ``0`` on the surface, ``< 0`` outside.

    Shapes are immutable; operators build new ones with Rvachev's R0 functions:
    ``a | b`` union, ``a & b`` intersection, ``a - b`` difference, ``~a``
    complement. ``bbox`` holds the solid (None when unbounded).

    Examples
    --------
    >>> from frep import sphere
    >>> s = sphere(10.0) - sphere(5.0)
    >>> [float(v) for v in s.evaluate([[7.5, 0, 0], [0, 0, 0]]) >= 0]
    [1.0, 0.0]
    """

    field: Expr
    bbox: Box | None = None

    def __bool__(self) -> bool:
        raise TypeError("a shape has no truth value; evaluate it at points instead")

    @cached_property
    def tape(self) -> Tape:
        """The field compiled once into a flat program."""
        return compile_expr(self.field)

    def evaluate(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """Field values at ``points``.

        Parameters
        ----------
        points : (n, 3) float
            Coordinates in millimetres.

        Returns
        -------
        (n,) float64
        """
        return evaluate_tape(self.tape, np.asarray(points, dtype=np.float64))

    def __or__(self, other: Shape) -> Shape:
        return union(self, other)

    def __and__(self, other: Shape) -> Shape:
        return intersection(self, other)

    def __sub__(self, other: Shape) -> Shape:
        return difference(self, other)

    def __invert__(self) -> Shape:
        return complement(self)

    def bounded(self, box: Box | Sequence[Sequence[float]]) -> Shape:
        """The same solid with ``box`` (a :class:`Box` or ``(lo, hi)``) as its bounding box."""
        if not isinstance(box, Box):
            box = Box.of(box[0], box[1])
        return Shape(self.field, box)

    def translate(self, dx: float | Sequence[float] = 0.0, dy: float = 0.0,
                  dz: float = 0.0) -> Shape:
        """Move by ``(dx, dy, dz)`` millimetres; one ``(3,)`` vector works too."""
        if np.ndim(dx) == 1:
            if dy or dz or len(dx) != 3:  # type: ignore[arg-type]
                raise TypeError("translate takes dx, dy, dz, or one vector (dx, dy, dz)")
            dx, dy, dz = dx  # type: ignore[misc]
        try:
            offset = tuple(float(v) for v in (dx, dy, dz))  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise TypeError(f"translate takes numbers in mm (got {dx!r}, {dy!r}, {dz!r})") from None
        return self.affine(np.eye(3), offset)

    def scale(self, sx: float, sy: float | None = None, sz: float | None = None) -> Shape:
        """Scale about the origin; one factor scales uniformly."""
        sy = sx if sy is None else sy
        sz = sx if sz is None else sz
        if min(abs(sx), abs(sy), abs(sz)) == 0:
            raise ValueError("scale factors must be non-zero")
        return self.affine(np.diag([sx, sy, sz]), (0.0, 0.0, 0.0))

    def rotate_x(self, angle: float) -> Shape:
        """Rotate about the x axis by ``angle`` degrees (right-handed)."""
        return self.affine(_rotation(0, angle), (0.0, 0.0, 0.0))

    def rotate_y(self, angle: float) -> Shape:
        """Rotate about the y axis by ``angle`` degrees (right-handed)."""
        return self.affine(_rotation(1, angle), (0.0, 0.0, 0.0))

    def rotate_z(self, angle: float) -> Shape:
        """Rotate about the z axis by ``angle`` degrees (right-handed)."""
        return self.affine(_rotation(2, angle), (0.0, 0.0, 0.0))

    def affine(self, matrix: np.ndarray, offset: Sequence[float]) -> Shape:
        """The image of the solid under ``p -> matrix @ p + offset``.

        The field is remapped through the inverse map; the bounding box is the box
        of the transformed corners.
        """
        m = np.asarray(matrix, dtype=float).reshape(3, 3)
        t = np.asarray(offset, dtype=float).reshape(3)
        if not (np.all(np.isfinite(m)) and np.all(np.isfinite(t))):
            raise ValueError("a transform needs finite numbers")
        inv = np.linalg.inv(m)  # LinAlgError (a ValueError) if singular
        if not np.all(np.isfinite(inv)):
            raise ValueError("the transform cannot be inverted in floating point")
        q = (X - float(t[0]), Y - float(t[1]), Z - float(t[2]))
        coords = [_dot(inv[i], q) for i in range(3)]
        field = Remap(self.field, coords[0], coords[1], coords[2])
        bbox = None
        if self.bbox is not None:
            bbox = Box.from_points(self.bbox.corners() @ m.T + t)
        return Shape(field, bbox)


def _dot(row: np.ndarray, q: tuple[Expr, Expr, Expr]) -> Expr:
    acc: Expr | float = 0.0
    for coef, e in zip(row, q, strict=True):
        c = float(coef)
        if abs(c) < 1e-15:
            continue
        term = e if c == 1.0 else binary(BinOp.MUL, c, e)
        acc = term if isinstance(acc, float) and acc == 0.0 else binary(BinOp.ADD, acc, term)
    return as_expr(acc)


def _rotation(axis: int, degrees: float) -> np.ndarray:
    if not math.isfinite(degrees):
        raise ValueError(f"a rotation needs a finite angle, got {degrees}")
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    # Snap exact quarter turns so rotated boxes stay exact.
    c = round(c) if abs(c - round(c)) < 1e-15 else c
    s = round(s) if abs(s - round(s)) < 1e-15 else s
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def union(a: Shape, b: Shape, alpha: float = 0.0) -> Shape:
    """Set union by the R-function of system ``alpha`` (0: R0, 1: max)."""
    bbox = None if a.bbox is None or b.bbox is None else a.bbox.union(b.bbox)
    return Shape(RFunc(RKind.UNION, a.field, b.field, alpha), bbox)


def intersection(a: Shape, b: Shape, alpha: float = 0.0) -> Shape:
    """Set intersection by the R-function of system ``alpha`` (0: R0, 1: min)."""
    if a.bbox is None:
        bbox = b.bbox
    elif b.bbox is None:
        bbox = a.bbox
    else:
        bbox = a.bbox.intersection(b.bbox) or Box.of(a.bbox.lo, a.bbox.lo)
    return Shape(RFunc(RKind.INTERSECTION, a.field, b.field, alpha), bbox)


def complement(a: Shape) -> Shape:
    """Set complement: the field negated (unbounded)."""
    return Shape(unary(UnOp.NEG, a.field), None)


def difference(a: Shape, b: Shape, alpha: float = 0.0) -> Shape:
    """``a`` minus ``b``: intersection of ``a`` with the complement of ``b``."""
    return Shape(RFunc(RKind.INTERSECTION, a.field, unary(UnOp.NEG, b.field), alpha), a.bbox)
