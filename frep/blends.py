"""Blended set operations: Pasko's displacement blends, global and bounded."""

from __future__ import annotations

from frep._support import fit_box, sq
from frep.box import Box
from frep.expr import BinOp, Const, Expr, RFunc, RKind, Select, binary
from frep.shape import Shape

__all__ = ["blend_intersection", "blend_union", "bounded_blend"]


def _check(a1: float, a2: float) -> None:
    if not (a1 > 0 and a2 > 0):
        raise ValueError(f"blend widths a1, a2 must be positive, got {a1}, {a2}")


def _displacement(f1: Expr, f2: Expr, a0: float, a1: float, a2: float) -> Expr:
    # a0 / (1 + (f1/a1)^2 + (f2/a2)^2): a sum of squares, as HyperFun's code has it.
    r2 = binary(BinOp.ADD, sq(binary(BinOp.DIV, f1, a1)), sq(binary(BinOp.DIV, f2, a2)))
    return binary(BinOp.DIV, float(a0), binary(BinOp.ADD, 1.0, r2))


def _blend(kind: RKind, a: Shape, b: Shape, a0: float, a1: float, a2: float,
           known: Box | None) -> Shape:
    _check(a1, a2)
    field = binary(BinOp.ADD, RFunc(kind, a.field, b.field, 0.0),
                   _displacement(a.field, b.field, a0, a1, a2))
    if known is None or a0 <= 0:
        return Shape(field, known)
    return Shape(field, fit_box(field, known, a0 + max(a1, a2)))


def blend_union(a: Shape, b: Shape, a0: float = 1.0, a1: float = 1.0, a2: float = 1.0) -> Shape:
    """Blended union (HyperFun ``hfBlendUni``): ``R0 OR + a0 / (1 + (f1/a1)^2 + (f2/a2)^2)``.

    ``a0`` is the amount of added material (negative removes material), ``a1``
    and ``a2`` how far the blend reaches along each operand, in field units.
    The displacement is global (it is small but nonzero everywhere), so the box
    is fitted by sampling around the union's box.
    """
    known = None if a.bbox is None or b.bbox is None else a.bbox.union(b.bbox)
    return _blend(RKind.UNION, a, b, a0, a1, a2, known)


def blend_intersection(a: Shape, b: Shape, a0: float = 1.0, a1: float = 1.0,
                       a2: float = 1.0) -> Shape:
    """Blended intersection (``hfBlendInt``): ``R0 AND + a0 / (1 + (f1/a1)^2 + (f2/a2)^2)``."""
    if a.bbox is None or b.bbox is None:
        known = a.bbox if b.bbox is None else b.bbox
    else:
        known = a.bbox.intersection(b.bbox) or Box.of(a.bbox.lo, a.bbox.lo)
    return _blend(RKind.INTERSECTION, a, b, a0, a1, a2, known)


def bounded_blend(a: Shape, b: Shape, bound: Shape, a0: float = 1.0, a1: float = 1.0,
                  a2: float = 1.0, a3: float = 1.0, union: bool = True) -> Shape:
    """Bounded blending (G. Pasko, A. Pasko, Kunii 2005): the blend only inside ``bound``.

    ``F = R0(f1, f2) + a0 * disp(r)``, ``disp = (1 - r^2)^3 / (1 + r^2)`` for
    ``r < 1``, else 0, with ``r^2 = r1^2 / (r1^2 + r3^2)`` where ``f3 > 0`` (else 1),
    ``r1^2 = (f1/a1)^2 + (f2/a2)^2`` and ``r3 = f3/a3``. The added material lies
    inside ``bound``, so the box is the operation's box joined with ``bound``'s.
    """
    _check(a1, a2)
    if not a3 > 0:
        raise ValueError(f"a3 must be positive, got {a3}")
    kind = RKind.UNION if union else RKind.INTERSECTION
    r1 = binary(BinOp.ADD, sq(binary(BinOp.DIV, a.field, a1)), sq(binary(BinOp.DIV, b.field, a2)))
    r3 = sq(binary(BinOp.DIV, bound.field, a3))
    # r^2 < 1 exactly where f3 > 0 and r3 != 0; the tiny term keeps 0/0 away.
    r2 = binary(BinOp.DIV, r1, binary(BinOp.ADD, binary(BinOp.ADD, r1, r3), 1e-300))
    u = binary(BinOp.SUB, 1.0, r2)
    disp = binary(BinOp.DIV, binary(BinOp.MUL, sq(u), u), binary(BinOp.ADD, 1.0, r2))
    inside = binary(BinOp.GT, bound.field, 0.0)
    field = binary(BinOp.ADD, RFunc(kind, a.field, b.field, 0.0),
                   binary(BinOp.MUL, float(a0), Select(inside, disp, Const(0.0))))
    base = (a | b) if union else (a & b)
    bbox = base.bbox
    if a0 > 0 and bbox is not None:
        bbox = bbox.union(bound.bbox) if bound.bbox is not None else fit_box(field, bbox, a0)
    return Shape(field, bbox)
