"""Relief from a projection: a polygon's field as a height field, raised on a support.

The Reptiles construction (Pasko, Savchenko & Sourin, "Synthetic carving using
implicit surface primitives", CAD 33(5), 2001): a 2D contour becomes a field
``F(u, v)``; its positive part, scaled and clamped, is a height ``D(u, v)``; the
support's normalised field ``N`` is offset along its normal by ``D`` at the
projection ``(u, v) = P(p)`` of each point: ``N + D(P(p))`` embosses,
``N - D(P(p))`` carves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from frep._support import fit_box
from frep.expr import X, Y, Z, BinOp, Const, Expr, Remap, binary
from frep.operations import normalize
from frep.polygon import PolygonField, polygon_field
from frep.shape import Shape

__all__ = ["HeightField", "height_field", "relief"]

_PROJECTIONS = {"z": (X, Y), "y": (X, Z), "x": (Y, Z)}


@dataclass(frozen=True)
class HeightField:
    """A height ``D(u, v) >= 0`` in mm over a plane, with its largest value ``top``."""

    field: Expr
    top: float


def height_field(profile: PolygonField | Sequence[Sequence[float]], scale: float = 1.0,
                 clamp: float | None = None) -> HeightField:
    """``min(clamp, scale * max(0, F))`` for the polygon field ``F`` of ``profile``.

    ``scale`` is mm of height per unit of ``F`` (near the outline, per mm inward:
    the relief rises at ``atan(scale)`` from the outline); ``clamp`` flattens it
    at that height. ``top`` bounds the height: ``clamp``, or ``scale`` times the
    polygon field's bound.
    """
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    pf = profile if isinstance(profile, PolygonField) else polygon_field(profile)
    d = binary(BinOp.MUL, float(scale), binary(BinOp.MAX, pf.field, 0.0))
    top = scale * pf.top
    if clamp is not None:
        if not clamp > 0:
            raise ValueError(f"clamp must be positive, got {clamp}")
        d = binary(BinOp.MIN, d, float(clamp))
        top = min(top, float(clamp))
    return HeightField(d, top)


def relief(support: Shape, height: HeightField, axis: str = "z", carve: bool = False,
           scale: float | None = None, normalized: bool = True) -> Shape:
    """Offset ``support`` along its normal by ``height`` projected along ``axis``.

    The support's field is first normalised (:func:`frep.operations.normalize`,
    length scale ``scale``, default ``max(1, 2 * top)``) so the offset is in mm
    to first order; pass ``normalized=False`` for a support whose field already is
    a distance (it saves the gradient's instructions). The height applies wherever the projection lands, on every
    face the projection crosses: cut away faces that should stay flat (e.g. by
    intersecting with a half space).
    """
    if axis not in _PROJECTIONS:
        raise ValueError(f"axis must be one of x, y, z, got {axis!r}")
    if support.bbox is None:
        raise ValueError("relief needs a bounded support")
    scale = max(1.0, 2.0 * height.top) if scale is None else float(scale)
    if not scale > height.top:
        raise ValueError("the normalisation scale must exceed the relief height")
    u, v = _PROJECTIONS[axis]
    d = Remap(height.field, u, v, Const(0.0))
    n = normalize(support, scale).field if normalized else support.field
    field = binary(BinOp.SUB if carve else BinOp.ADD, n, d)
    if carve:
        return Shape(field, support.bbox)
    return Shape(field, fit_box(field, support.bbox.expanded(height.top), height.top))
