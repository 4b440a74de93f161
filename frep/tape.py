"""Compile an expression tree once into a flat, deduplicated program (a tape)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from frep.expr import Binary, Const, Expr, Remap, RFunc, Select, Unary, Var
from frep.ratios import mark_bounded_ratios

__all__ = ["Extern", "Instr", "Tape", "compile_expr"]

ExternFn = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True, slots=True, eq=False)
class Extern(Expr):
    """A field computed by Python code over coordinate arrays.

    For models that cannot be written as an expression tree (loops in HyperFun
    programs). ``fn(x, y, z)`` takes three (n,) float64 arrays and returns (n,)
    float64. ``bounds``, when given, maps three (lo, hi) pairs to a (lo, hi) pair
    containing the function over the box; without it interval evaluators know
    nothing.
    """

    fn: ExternFn
    name: str = "extern"
    bounds: Callable[..., tuple[float, float]] | None = field(default=None)
    x: Expr | None = None
    y: Expr | None = None
    z: Expr | None = None


@dataclass(frozen=True, slots=True)
class Instr:
    """One slot of the tape: ``op`` applied to earlier slots ``args``.

    ``op`` is ``"const"`` (``value``), ``"var"`` (axis in ``value``), a
    :class:`~frep.expr.UnOp` / :class:`~frep.expr.BinOp` value, ``"r_union"`` /
    ``"r_intersection"`` (R-function system in ``value``: the alpha), or
    ``"select"`` (args: condition, then, else), ``"copy"`` (identity),
    ``"ndiv"`` (a division bounded by its form, ``|a / b| <= value``: see
    :mod:`frep.ratios`) or ``"extern"`` (function in ``fn``, args are the x, y, z slots).
    """

    op: str
    args: tuple[int, ...] = ()
    value: float = 0.0
    fn: Extern | None = None


@dataclass(frozen=True, slots=True, eq=False)
class Tape:
    """A flat program; slot ``i`` depends only on slots before it.

    The last slot (``output``) is the field's value. Tapes compare by identity, so
    evaluators can cache per-tape analyses cheaply.
    """

    instrs: tuple[Instr, ...]
    #: Length of the program this one was shortened from (:mod:`frep.simplify`), 0 if
    #: none: evaluators choose their back end by it, so shortening never switches
    #: between back ends (whose libm calls may round differently).
    origin_length: int = 0

    @property
    def output(self) -> int:
        """Index of the slot holding the result."""
        return len(self.instrs) - 1

    def __len__(self) -> int:
        return len(self.instrs)

    @property
    def dispatch_length(self) -> int:
        """The length by which evaluators choose a back end."""
        return max(len(self.instrs), self.origin_length)


def children(node: Expr) -> tuple[Expr, ...]:
    """The operands of an operation node (none for leaves, remaps and externs)."""
    if isinstance(node, Unary):
        return (node.a,)
    if isinstance(node, Binary | RFunc):
        return (node.a, node.b)
    if isinstance(node, Select):
        return (node.cond, node.a, node.b)
    return ()


class _Compiler:
    """Iterative post-order walk with remap substitution and structural CSE."""

    def __init__(self) -> None:
        self.instrs: list[Instr] = []
        self.by_key: dict[tuple, int] = {}
        self.memo: dict[tuple[int, tuple[int, int, int]], int] = {}
        self.keep: list[Expr] = []  # keeps ids in ``memo`` from being reused

    def emit(self, instr: Instr) -> int:
        key = (instr.op, instr.args, instr.value, id(instr.fn) if instr.fn is not None else None)
        slot = self.by_key.get(key)
        if slot is None:
            slot = len(self.instrs)
            self.instrs.append(instr)
            self.by_key[key] = slot
        return slot

    def run(self, root: Expr) -> Tape:
        env0 = tuple(self.emit(Instr("var", (), float(axis))) for axis in range(3))
        out = self.walk(root, env0)  # type: ignore[arg-type]
        # The output must be the last slot: append an identity copy if needed.
        if out != len(self.instrs) - 1:
            self.instrs.append(Instr("copy", (out,)))
        return Tape(mark_bounded_ratios(tuple(self.instrs)))

    def walk(self, root: Expr, env0: tuple[int, int, int]) -> int:
        stack: list[tuple[Expr, tuple[int, int, int], int]] = [(root, env0, 0)]
        results: list[int] = []
        while stack:
            node, env, stage = stack.pop()
            mkey = (id(node), env)
            if stage == 0 and mkey in self.memo:
                results.append(self.memo[mkey])
                continue
            if isinstance(node, Remap):
                if stage == 0:
                    stack.append((node, env, 1))
                    for sub in (node.z, node.y, node.x):
                        stack.append((sub, env, 0))
                    continue
                if stage == 1:
                    zs, ys, xs = results.pop(), results.pop(), results.pop()
                    stack.append((node, env, 2))
                    stack.append((node.a, (xs, ys, zs), 0))
                    continue
                slot = results.pop()
            elif isinstance(node, Extern):
                subs = [s for s in (node.x, node.y, node.z) if s is not None]
                if stage == 0 and subs:
                    stack.append((node, env, 1))
                    for sub in reversed(subs):
                        stack.append((sub, env, 0))
                    continue
                args = list(env)
                if subs:
                    vals = [results.pop() for _ in subs][::-1]
                    it = iter(vals)
                    args = [next(it) if s is not None else e
                            for s, e in zip((node.x, node.y, node.z), env, strict=True)]
                slot = self.emit(Instr("extern", tuple(args), 0.0, node))
            else:
                kids = children(node)
                if stage == 0 and kids:
                    stack.append((node, env, 1))
                    for kid in reversed(kids):
                        stack.append((kid, env, 0))
                    continue
                args = tuple(results[len(results) - len(kids):]) if kids else ()
                if kids:
                    del results[len(results) - len(kids):]
                slot = self.leaf_or_op(node, env, args)
            self.memo[mkey] = slot
            self.keep.append(node)
            results.append(slot)
        return results.pop()

    def leaf_or_op(self, node: Expr, env: tuple[int, int, int], args: tuple[int, ...]) -> int:
        if isinstance(node, Const):
            return self.emit(Instr("const", (), float(node.value)))
        if isinstance(node, Var):
            return env[node.axis]
        if isinstance(node, Unary):
            return self.emit(Instr(node.op.value, args))
        if isinstance(node, Binary):
            return self.emit(Instr(node.op.value, args))
        if isinstance(node, RFunc):
            return self.emit(Instr(node.kind.value, args, float(node.alpha)))
        if isinstance(node, Select):
            return self.emit(Instr("select", args))
        raise TypeError(f"cannot compile node of type {type(node).__name__}")


def compile_expr(expr: Expr) -> Tape:
    """Flatten ``expr`` into a :class:`Tape`, leaves first, equal subtrees shared.

    The walk is iterative, so trees deeper than Python's recursion limit compile.
    """
    return _Compiler().run(expr)
