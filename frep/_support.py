"""Helpers shared by the operation modules: expression shorthands and box fitting."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from frep.box import Box
from frep.errors import FrepError
from frep.eval_array import evaluate_xyz
from frep.expr import BinOp, Expr, ExprLike, UnOp, as_expr, binary, unary
from frep.shape import Shape
from frep.tape import compile_expr

__all__ = ["BoundingError", "clamp", "fit_box", "sq", "sqrt"]

#: Samples per axis when a bounding box has to be found by sampling.
FIT_SAMPLES = 40


class BoundingError(FrepError):
    """No bounding box could be found for the result of an operation."""


def sq(e: ExprLike) -> Expr:
    """``e ** 2`` as one node."""
    return unary(UnOp.SQUARE, e)


def sqrt(e: ExprLike) -> Expr:
    """``sqrt(e)``."""
    return unary(UnOp.SQRT, e)


def clamp(e: ExprLike, lo: ExprLike, hi: ExprLike) -> Expr:
    """``min(max(e, lo), hi)``."""
    return binary(BinOp.MIN, binary(BinOp.MAX, e, lo), hi)


def fit_box(field: Expr, known: Box, hint: float, tries: int = 6) -> Box:
    """A box holding ``{field >= 0}``, found by sampling around ``known``.

    For operations whose growth has no closed-form bound (blends, offsets of
    fields that are not distances). A grid of ``FIT_SAMPLES`` per axis covers
    ``known`` grown by ``2 * hint``; while inside samples touch the grid's border
    the margin doubles. The answer is the inside samples' extent, grown by one
    grid cell and joined with ``known``. This is a sampled bound: features
    thinner than a grid cell outside ``known`` can escape it, and the slicer's
    border check then asks for a larger box.
    """
    tape = compile_expr(field)
    margin = max(2.0 * abs(hint), 1e-3 * max(known.size) + 1e-6)
    for _ in range(tries):
        search = known.expanded(margin)
        axes = [np.linspace(lo, hi, FIT_SAMPLES) for lo, hi in zip(search.lo, search.hi, strict=True)]
        g = np.meshgrid(*axes, indexing="ij")
        vals = evaluate_xyz(tape, g[0].ravel(), g[1].ravel(), g[2].ravel()).reshape(g[0].shape)
        inside = np.isfinite(vals) & (vals >= 0)
        border = (inside[0].any() or inside[-1].any() or inside[:, 0].any()
                  or inside[:, -1].any() or inside[:, :, 0].any() or inside[:, :, -1].any())
        if not border:
            if not inside.any():
                return known
            cell = np.array(search.size) / (FIT_SAMPLES - 1)
            pts = np.column_stack([a[inside] for a in g])
            found = Box.of(pts.min(axis=0) - cell, pts.max(axis=0) + cell)
            return found.union(known)
        margin *= 2.0
    raise BoundingError("cannot bound the result of the operation: give the shape an explicit "
                        "bounding box (Shape.bounded)")


def expr_of(value: Shape | ExprLike) -> Expr:
    """The field of a shape, or an expression / number as an expression."""
    return value.field if isinstance(value, Shape) else as_expr(value)


def xy_bounds(values: Sequence[float]) -> tuple[float, float, float, float]:
    """Check and return ``(xmin, ymin, xmax, ymax)``."""
    xmin, ymin, xmax, ymax = (float(v) for v in values)
    if not (xmin <= xmax and ymin <= ymax):
        raise ValueError(f"bounds must be (xmin, ymin, xmax, ymax), got {tuple(values)}")
    return xmin, ymin, xmax, ymax
