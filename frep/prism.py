"""Prisms: fields that are a profile in x and y cut only by bounds in z, found in the tree."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frep.eval_array import evaluate_xyz
from frep.expr import Binary, BinOp, Expr, Remap, RFunc, RKind, Select, Unary, Var
from frep.tape import Extern, compile_expr

__all__ = ["Prism", "axes_of", "split_prism"]


@dataclass(frozen=True)
class Prism:
    """A field ``F`` whose top-level intersections split into ``profile`` (x, y only)
    and ``caps`` (z only): ``F >= 0`` exactly where ``profile >= 0`` and every cap
    ``>= 0``. So where every cap is positive, a section of ``F`` is a section of
    ``profile``, the same at every such height.
    """

    profile: Expr
    caps: tuple[Expr, ...]


def _is_and(node: Expr) -> bool:
    """Whether ``node`` is an intersection whose sign is the conjunction of its arguments'."""
    if isinstance(node, RFunc):
        # R_alpha for -1 < alpha <= 1 is >= 0 exactly where both arguments are.
        return node.kind is RKind.INTERSECTION and -1.0 < node.alpha <= 1.0
    return isinstance(node, Binary) and node.op is BinOp.MIN


def axes_of(root: Expr) -> frozenset[int]:
    """The coordinates (0 x, 1 y, 2 z) the field ``root`` depends on.

    Iterative, so trees deeper than Python's recursion limit are fine; shared
    subtrees are visited once.
    """
    memo: dict[int, frozenset[int]] = {}
    keep: list[Expr] = []  # keeps the ids in ``memo`` alive
    stack: list[tuple[Expr, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in memo:
            continue
        if isinstance(node, Remap):
            kids: tuple[Expr, ...] = (node.a, node.x, node.y, node.z)
        elif isinstance(node, Extern):
            kids = tuple(s for s in (node.x, node.y, node.z) if s is not None)
        elif isinstance(node, Unary):
            kids = (node.a,)
        elif isinstance(node, Binary | RFunc):
            kids = (node.a, node.b)
        elif isinstance(node, Select):
            kids = (node.cond, node.a, node.b)
        else:
            kids = ()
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
        keep.append(node)
    return memo[id(root)]


def split_prism(field: Expr) -> Prism | None:
    """The profile and z caps of ``field``, or None when it is not a prism.

    The intersections at the top of the tree (R-function intersections, ``min``,
    through changes of coordinates, and through choices in the plane between a
    branch without z and one with it) are walked; each operand that is not one
    is a conjunct. Every conjunct must use z alone or not use z; the profile
    keeps the tree's own operations with the z conjuncts taken out, so its
    values are those of the same formula. A field without z-only conjuncts but
    also without z is a prism with no caps (its box gives the heights).
    """
    caps: list[Expr] = []
    # Post-order over the intersection skeleton; each entry yields the node's profile
    # (None: nothing but caps) and appends its z-only conjuncts to ``caps``.
    out: list[Expr | None] = []
    stack: list[tuple[Expr, tuple[Remap, ...], int]] = [(field, (), 0)]
    while stack:
        node, wraps, stage = stack.pop()
        if isinstance(node, Remap) and _skeleton(node):
            stack.append((node.a, wraps + (node,), 0))
            continue
        if isinstance(node, Select) and 2 not in axes_of(_wrap(node.cond, wraps)):
            if not axes_of(node.cond):
                # A constant condition (HyperFun's ``if`` on numbers) picks one branch.
                stack.append((node.a if _constant(node.cond) != 0 else node.b, wraps, 0))
                continue
            # A choice in the plane between a branch without z and one with it: the
            # field is the first wherever the choice makes it, the second elsewhere.
            plain_a = 2 not in axes_of(_wrap(node.a, wraps))
            plain_b = 2 not in axes_of(_wrap(node.b, wraps))
            if stage == 1:
                kept = out.pop()
                if kept is None:
                    return None
                cond = _wrap(node.cond, wraps)
                out.append(Select(cond, _wrap(node.a, wraps), kept) if plain_a
                           else Select(cond, kept, _wrap(node.b, wraps)))
                continue
            if plain_a != plain_b:
                stack.append((node, wraps, 1))
                stack.append((node.b if plain_a else node.a, wraps, 0))
                continue
        if _is_and(node):
            if stage == 0:
                stack.append((node, wraps, 1))
                stack.append((node.b, wraps, 0))  # type: ignore[attr-defined]
                stack.append((node.a, wraps, 0))  # type: ignore[attr-defined]
                continue
            b, a = out.pop(), out.pop()
            if a is None or b is None:
                out.append(a if b is None else b)
            else:
                out.append(_rebuild(node, a, b))
            continue
        leaf = _wrap(node, wraps)
        axes = axes_of(leaf)
        if 2 not in axes:
            out.append(leaf)
        elif axes == {2}:
            caps.append(leaf)
            out.append(None)
        else:
            return None
    profile = out.pop()
    if profile is None:
        return None  # nothing in x and y: not bounded in the plane
    return Prism(profile, tuple(caps))


def _skeleton(node: Remap) -> bool:
    """Whether the skeleton walk passes through the change of coordinates ``node``."""
    inner = node.a
    while isinstance(inner, Remap):
        inner = inner.a
    return _is_and(inner) or isinstance(inner, Select)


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
    """The intersection ``node`` (an R-function or ``min``) of new operands.

    Operands already carry their changes of coordinates; this node's own are
    applied to them (the walk passed them down).
    """
    if isinstance(node, RFunc):
        return RFunc(node.kind, a, b, node.alpha)
    return Binary(BinOp.MIN, a, b)
