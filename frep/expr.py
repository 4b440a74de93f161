"""Immutable scalar expression nodes over x, y, z: the model's tree before compilation."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Union

__all__ = [
    "X",
    "Y",
    "Z",
    "BinOp",
    "Binary",
    "Const",
    "Expr",
    "ExprLike",
    "Remap",
    "Select",
    "RFunc",
    "RKind",
    "UnOp",
    "Unary",
    "Var",
    "as_expr",
]


class UnOp(enum.Enum):
    """Unary operations; the value is the opcode name kept stable in compiled programs."""

    NEG = "neg"
    ABS = "abs"
    SQRT = "sqrt"
    SQUARE = "square"
    SIN = "sin"
    COS = "cos"
    TAN = "tan"
    ASIN = "asin"
    ACOS = "acos"
    ATAN = "atan"
    EXP = "exp"
    LOG = "log"
    FLOOR = "floor"
    CEIL = "ceil"
    SIGN = "sign"


class BinOp(enum.Enum):
    """Binary arithmetic operations."""

    ADD = "add"
    SUB = "sub"
    MUL = "mul"
    DIV = "div"
    POW = "pow"
    MIN = "min"
    MAX = "max"
    ATAN2 = "atan2"
    MOD = "mod"
    LT = "lt"
    LE = "le"
    GT = "gt"
    GE = "ge"
    EQ = "eq"
    NE = "ne"


class RKind(enum.Enum):
    """R-function set operations, kept whole so evaluators can use their monotonicity."""

    UNION = "r_union"
    INTERSECTION = "r_intersection"


class Expr:
    """Base class of scalar expressions; arithmetic operators build new nodes.

    Nodes are immutable and compare by identity; the compiler deduplicates equal
    subtrees structurally, so deep trees never need a recursive ``__eq__``.
    """

    __slots__ = ()

    def __add__(self, other: ExprLike) -> Expr:
        return binary(BinOp.ADD, self, other)

    def __radd__(self, other: ExprLike) -> Expr:
        return binary(BinOp.ADD, other, self)

    def __sub__(self, other: ExprLike) -> Expr:
        return binary(BinOp.SUB, self, other)

    def __rsub__(self, other: ExprLike) -> Expr:
        return binary(BinOp.SUB, other, self)

    def __mul__(self, other: ExprLike) -> Expr:
        return binary(BinOp.MUL, self, other)

    def __rmul__(self, other: ExprLike) -> Expr:
        return binary(BinOp.MUL, other, self)

    def __truediv__(self, other: ExprLike) -> Expr:
        return binary(BinOp.DIV, self, other)

    def __rtruediv__(self, other: ExprLike) -> Expr:
        return binary(BinOp.DIV, other, self)

    def __pow__(self, other: ExprLike) -> Expr:
        if isinstance(other, int | float) and other == 2:
            return unary(UnOp.SQUARE, self)
        return binary(BinOp.POW, self, other)

    def __neg__(self) -> Expr:
        return unary(UnOp.NEG, self)

    def __bool__(self) -> bool:
        raise TypeError("an expression has no truth value; compare evaluated arrays instead")


@dataclass(frozen=True, slots=True, eq=False)
class Const(Expr):
    """A constant value."""

    value: float


@dataclass(frozen=True, slots=True, eq=False)
class Var(Expr):
    """A coordinate: axis 0, 1, 2 for x, y, z."""

    axis: int


@dataclass(frozen=True, slots=True, eq=False)
class Unary(Expr):
    """``op(a)``."""

    op: UnOp
    a: Expr


@dataclass(frozen=True, slots=True, eq=False)
class Binary(Expr):
    """``op(a, b)``."""

    op: BinOp
    a: Expr
    b: Expr


@dataclass(frozen=True, slots=True, eq=False)
class RFunc(Expr):
    """An R-function of two arguments.

    ``alpha`` selects the system: 0 is Rvachev's R0
    (``a + b +- sqrt(a^2 + b^2)``), ``alpha`` in (-1, 1) is R_alpha
    (``(a + b +- sqrt(a^2 + b^2 - 2 alpha a b)) / (1 + alpha)``) and
    ``alpha == 1`` is min/max.
    """

    kind: RKind
    a: Expr
    b: Expr
    alpha: float = 0.0


@dataclass(frozen=True, slots=True, eq=False)
class Remap(Expr):
    """``a`` evaluated at the point ``(x, y, z)``: a change of coordinates.

    Transforms are remaps; the compiler substitutes them, so they cost no node kind
    of their own in the compiled program.
    """

    a: Expr
    x: Expr
    y: Expr
    z: Expr


@dataclass(frozen=True, slots=True, eq=False)
class Select(Expr):
    """``a`` where ``cond != 0``, else ``b``, point by point (conditionals by masking)."""

    cond: Expr
    a: Expr
    b: Expr


ExprLike = Union[Expr, float, int]

X = Var(0)
Y = Var(1)
Z = Var(2)


def as_expr(value: ExprLike) -> Expr:
    """Return ``value`` as an expression (numbers become constants)."""
    if isinstance(value, Expr):
        return value
    if isinstance(value, int | float):
        return Const(float(value))
    raise TypeError(f"expected an expression or a number, got {type(value).__name__}")


def _const(e: Expr) -> float | None:
    return e.value if isinstance(e, Const) else None


def unary(op: UnOp, a: ExprLike) -> Expr:
    """Build ``op(a)``, folding constants and double negation."""
    a = as_expr(a)
    if op is UnOp.NEG and isinstance(a, Unary) and a.op is UnOp.NEG:
        return a.a
    return Unary(op, a)


def binary(op: BinOp, a: ExprLike, b: ExprLike) -> Expr:
    """Build ``op(a, b)``, simplifying identities such as ``t + 0`` and ``t * 1``."""
    a, b = as_expr(a), as_expr(b)
    ca, cb = _const(a), _const(b)
    if op is BinOp.ADD:
        if ca == 0.0:
            return b
        if cb == 0.0:
            return a
    elif op is BinOp.SUB:
        if cb == 0.0:
            return a
        if ca == 0.0:
            return unary(UnOp.NEG, b)
    elif op is BinOp.MUL:
        if ca == 1.0:
            return b
        if cb == 1.0:
            return a
    elif op is BinOp.DIV:
        if cb == 1.0:
            return a
    if ca is not None and cb is not None and op in _FOLD:
        return Const(_FOLD[op](ca, cb))
    return Binary(op, a, b)


_FOLD = {
    BinOp.ADD: lambda p, q: p + q,
    BinOp.SUB: lambda p, q: p - q,
    BinOp.MUL: lambda p, q: p * q,
    BinOp.MIN: min,
    BinOp.MAX: max,
    BinOp.ATAN2: math.atan2,
}
