"""Prisms: fields that are a profile in x and y cut only by bounds in z, found in the tree."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frep.eval_array import evaluate_xyz
from frep.expr import Binary, BinOp, Expr, Remap, RFunc, RKind, Select, Unary, UnOp, Var
from frep.tape import Extern, children, compile_expr

__all__ = ["Prism", "axes_of", "split_prism"]


@dataclass(frozen=True)
class Prism:
    """A field ``F`` split into a ``profile`` in x and y and ``caps`` in z alone: at a
    height where every cap is positive, ``F``'s sign at each point is the profile's,
    so its section is the profile's, the same at every such height.
    """

    profile: Expr
    caps: tuple[Expr, ...]


def _kind(node: Expr) -> str | None:
    """``"and"`` / ``"or"`` for an intersection / union whose sign is the conjunction /
    disjunction of its arguments' signs, ``"neg"`` for a negation, else None."""
    if isinstance(node, RFunc):
        # R_alpha for -1 < alpha <= 1 is >= 0 exactly where both (either) arguments are.
        if not -1.0 < node.alpha <= 1.0:
            return None
        return "and" if node.kind is RKind.INTERSECTION else "or"
    if isinstance(node, Binary):
        return {BinOp.MIN: "and", BinOp.MAX: "or"}.get(node.op)
    if isinstance(node, Unary) and node.op is UnOp.NEG:
        return "neg"
    return None


class _Axes:
    """The coordinates (0 x, 1 y, 2 z) fields depend on, remembered across calls.

    Iterative, so trees deeper than Python's recursion limit are fine; shared
    subtrees are visited once.
    """

    def __init__(self) -> None:
        self.memo: dict[int, frozenset[int]] = {}
        self.keep: list[Expr] = []  # keeps the ids in ``memo`` alive

    def __call__(self, root: Expr) -> frozenset[int]:
        memo = self.memo
        stack: list[tuple[Expr, bool]] = [(root, False)]
        while stack:
            node, done = stack.pop()
            if id(node) in memo:
                continue
            kids = _operands(node)
            if not done and kids:
                stack.append((node, True))
                stack.extend((k, False) for k in kids if id(k) not in memo)
                continue
            if isinstance(node, Var):
                out = frozenset((node.axis,))
            elif isinstance(node, Remap):
                maps = (node.x, node.y, node.z)
                out = frozenset().union(*(memo[id(maps[k])] for k in memo[id(node.a)]))
            elif isinstance(node, Extern):
                # The function reads all three coordinates, each given or the point's own.
                subs = (node.x, node.y, node.z)
                out = frozenset().union(*(memo[id(s)] if s is not None else {k}
                                          for k, s in enumerate(subs)))
            else:
                out = frozenset().union(*(memo[id(k)] for k in kids))
            memo[id(node)] = out
            self.keep.append(node)
        return memo[id(root)]


def _operands(node: Expr) -> tuple[Expr, ...]:
    """Every expression ``node`` reads, changes of coordinates' maps included."""
    if isinstance(node, Remap):
        return (node.a, node.x, node.y, node.z)
    if isinstance(node, Extern):
        return tuple(s for s in (node.x, node.y, node.z) if s is not None)
    return children(node)


def axes_of(root: Expr) -> frozenset[int]:
    """The coordinates (0 x, 1 y, 2 z) the field ``root`` depends on."""
    return _Axes()(root)


def split_prism(field: Expr) -> Prism | None:
    """The profile and z caps of ``field``, or None when it is not a prism.

    The tree is walked down from the top while a part uses both z and another
    coordinate, through intersections and unions (R-functions, ``min``,
    ``max``), negations, changes of coordinates, conditions on constants and
    choices in the plane between a branch without z and one with it; any other
    such part refuses. A part of an intersection that uses z alone is a cap
    (it must be positive), of a union a cap negated (it must be negative);
    the profile keeps the tree's own operations without those parts, so its
    values come from the same formula.
    """
    axes = _Axes()
    caps: list[Expr] = []
    # Post-order; each entry yields the part's profile, None for a cap.
    out: list[Expr | None] = []
    stack: list[tuple[Expr, tuple[Remap, ...], int, str | None]] = [(field, (), 0, None)]
    while stack:
        node, wraps, stage, parent = stack.pop()
        if stage == 0:
            part = _wrap(node, wraps)
            used = axes(part)
            if 2 not in used:
                out.append(part)
                continue
            if used == {2}:
                if parent is None:
                    return None  # a part in z alone only caps an intersection or union
                caps.append(part if parent == "and" else Unary(UnOp.NEG, part))
                out.append(None)
                continue
        if isinstance(node, Remap):
            stack.append((node.a, wraps + (node,), 0, parent))
            continue
        if isinstance(node, Select):
            if 2 in axes(_wrap(node.cond, wraps)):
                return None
            if not axes(node.cond):
                # A constant condition (HyperFun's ``if`` on numbers) picks one branch.
                stack.append((node.a if _constant(node.cond) != 0 else node.b, wraps, 0, parent))
                continue
            # A choice in the plane: the plain branch wherever it is chosen, else the other.
            plain_a = 2 not in axes(_wrap(node.a, wraps))
            if not plain_a and 2 in axes(_wrap(node.b, wraps)):
                return None  # z on both sides of the choice
            if stage == 0:
                stack.append((node, wraps, 1, parent))
                stack.append((node.b if plain_a else node.a, wraps, 0, None))
                continue
            kept = out.pop()
            cond = _wrap(node.cond, wraps)
            out.append(Select(cond, _wrap(node.a, wraps), kept) if plain_a
                       else Select(cond, kept, _wrap(node.b, wraps)))
            continue
        kind = _kind(node)
        if kind is None:
            return None
        if kind == "neg":
            if stage == 0:
                stack.append((node, wraps, 1, parent))
                stack.append((node.a, wraps, 0, None))  # type: ignore[attr-defined]
                continue
            out.append(Unary(UnOp.NEG, out.pop()))  # type: ignore[arg-type]
            continue
        if stage == 0:
            stack.append((node, wraps, 1, parent))
            stack.append((node.b, wraps, 0, kind))  # type: ignore[attr-defined]
            stack.append((node.a, wraps, 0, kind))  # type: ignore[attr-defined]
            continue
        b, a = out.pop(), out.pop()
        out.append(a if b is None else b if a is None else _rebuild(node, a, b))
    profile = out.pop()
    if profile is None:
        return None
    return Prism(profile, tuple(caps))


def _constant(node: Expr) -> float:
    """The value of a field that uses no coordinate, as the evaluators compute it."""
    zero = np.zeros(1)
    return float(evaluate_xyz(compile_expr(node), zero, zero, zero)[0])


def _wrap(node: Expr, wraps: tuple[Remap, ...]) -> Expr:
    """``node`` under the changes of coordinates ``wraps`` (outermost first)."""
    for r in reversed(wraps):
        node = Remap(node, r.x, r.y, r.z)
    return node


def _rebuild(node: Expr, a: Expr, b: Expr) -> Expr:
    """The intersection or union ``node`` of new operands (which already carry their
    changes of coordinates)."""
    if isinstance(node, RFunc):
        return RFunc(node.kind, a, b, node.alpha)
    assert isinstance(node, Binary)
    return Binary(node.op, a, b)
