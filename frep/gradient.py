"""Symbolic gradients of field expressions, built from the same node types.

The gradient is an expression tree like the field, so every evaluator (dense
arrays now, intervals later) handles it without special cases, and the tape
compiler shares the subexpressions the field and its derivatives have in common.
Piecewise-constant operations (``floor``, ``ceil``, ``sign``, comparisons) have
derivative zero; ``abs``, ``min``, ``max``, ``mod`` and ``select`` differentiate
branch by branch.
"""

from __future__ import annotations

from frep.expr import (
    Binary,
    BinOp,
    Const,
    Expr,
    Remap,
    RFunc,
    RKind,
    Select,
    Unary,
    UnOp,
    Var,
    binary,
    unary,
)

__all__ = ["gradient"]

Grad = tuple[Expr, Expr, Expr]

_ZERO = Const(0.0)
_ONE = Const(1.0)
_ZERO3: Grad = (_ZERO, _ZERO, _ZERO)
_PIECEWISE_CONSTANT = {UnOp.FLOOR, UnOp.CEIL, UnOp.SIGN}
_COMPARISONS = {BinOp.LT, BinOp.LE, BinOp.GT, BinOp.GE, BinOp.EQ, BinOp.NE}


def _is_zero(e: Expr) -> bool:
    return isinstance(e, Const) and e.value == 0.0


def _mul(a: Expr, b: Expr) -> Expr:
    if _is_zero(a) or _is_zero(b):
        return _ZERO
    return binary(BinOp.MUL, a, b)


def _add(a: Expr, b: Expr) -> Expr:
    return binary(BinOp.ADD, a, b)


def _scale(k: Expr, g: Grad) -> Grad:
    return (_mul(k, g[0]), _mul(k, g[1]), _mul(k, g[2]))


def _lin(ka: Expr, ga: Grad, kb: Expr, gb: Grad) -> Grad:
    return tuple(_add(_mul(ka, p), _mul(kb, q)) for p, q in zip(ga, gb, strict=True))  # type: ignore[return-value]


class _Differentiator:
    """Memoised reverse walk: each node's gradient is built once per node object."""

    def __init__(self) -> None:
        self.memo: dict[int, tuple[Expr, Grad]] = {}

    def grad(self, node: Expr) -> Grad:
        hit = self.memo.get(id(node))
        if hit is not None:
            return hit[1]
        g = self._grad(node)
        self.memo[id(node)] = (node, g)  # keep the node alive so its id stays unique
        return g

    def _grad(self, node: Expr) -> Grad:
        if isinstance(node, Const):
            return _ZERO3
        if isinstance(node, Var):
            return tuple(_ONE if i == node.axis else _ZERO for i in range(3))  # type: ignore[return-value]
        if isinstance(node, Unary):
            return self._unary(node)
        if isinstance(node, Binary):
            return self._binary(node)
        if isinstance(node, RFunc):
            return self._rfunc(node)
        if isinstance(node, Select):
            ga, gb = self.grad(node.a), self.grad(node.b)
            return tuple(Select(node.cond, p, q) for p, q in zip(ga, gb, strict=True))  # type: ignore[return-value]
        if isinstance(node, Remap):
            return self._remap(node)
        raise TypeError(f"cannot differentiate a {type(node).__name__} node")

    def _unary(self, node: Unary) -> Grad:
        op, a = node.op, node.a
        if op in _PIECEWISE_CONSTANT:
            return _ZERO3
        ga = self.grad(a)
        k: Expr
        if op is UnOp.NEG:
            k = Const(-1.0)
        elif op is UnOp.ABS:
            k = unary(UnOp.SIGN, a)
        elif op is UnOp.SQRT:
            k = binary(BinOp.DIV, 0.5, node)
        elif op is UnOp.SQUARE:
            k = binary(BinOp.MUL, 2.0, a)
        elif op is UnOp.SIN:
            k = unary(UnOp.COS, a)
        elif op is UnOp.COS:
            k = unary(UnOp.NEG, unary(UnOp.SIN, a))
        elif op is UnOp.TAN:
            k = binary(BinOp.ADD, 1.0, unary(UnOp.SQUARE, node))
        elif op is UnOp.ASIN:
            k = binary(BinOp.DIV, 1.0, unary(UnOp.SQRT, binary(BinOp.SUB, 1.0, unary(UnOp.SQUARE, a))))
        elif op is UnOp.ACOS:
            k = binary(BinOp.DIV, -1.0, unary(UnOp.SQRT, binary(BinOp.SUB, 1.0, unary(UnOp.SQUARE, a))))
        elif op is UnOp.ATAN:
            k = binary(BinOp.DIV, 1.0, binary(BinOp.ADD, 1.0, unary(UnOp.SQUARE, a)))
        elif op is UnOp.EXP:
            k = node
        elif op is UnOp.LOG:
            k = binary(BinOp.DIV, 1.0, a)
        else:  # pragma: no cover - every UnOp is listed above
            raise TypeError(f"no derivative for {op}")
        return _scale(k, ga)

    def _binary(self, node: Binary) -> Grad:
        op, a, b = node.op, node.a, node.b
        if op in _COMPARISONS:
            return _ZERO3
        ga, gb = self.grad(a), self.grad(b)
        one, minus = _ONE, Const(-1.0)
        if op is BinOp.ADD:
            return _lin(one, ga, one, gb)
        if op is BinOp.SUB:
            return _lin(one, ga, minus, gb)
        if op is BinOp.MUL:
            return _lin(b, ga, a, gb)
        if op is BinOp.DIV:
            return _lin(binary(BinOp.DIV, 1.0, b), ga,
                        unary(UnOp.NEG, binary(BinOp.DIV, node, b)), gb)
        if op is BinOp.POW:
            # d(a^b) = b a^(b-1) da + a^b log(a) db; the second term only when b varies.
            ka = binary(BinOp.MUL, b, binary(BinOp.POW, a, binary(BinOp.SUB, b, 1.0)))
            if all(_is_zero(c) for c in gb):
                return _scale(ka, ga)
            return _lin(ka, ga, binary(BinOp.MUL, node, unary(UnOp.LOG, a)), gb)
        if op in (BinOp.MIN, BinOp.MAX):
            cmp = BinOp.LE if op is BinOp.MIN else BinOp.GE
            take_a = binary(cmp, a, b)
            return tuple(Select(take_a, p, q) for p, q in zip(ga, gb, strict=True))  # type: ignore[return-value]
        if op is BinOp.ATAN2:
            # atan2(a, b): (b da - a db) / (a^2 + b^2)
            den = binary(BinOp.ADD, unary(UnOp.SQUARE, a), unary(UnOp.SQUARE, b))
            return _lin(binary(BinOp.DIV, b, den), ga,
                        unary(UnOp.NEG, binary(BinOp.DIV, a, den)), gb)
        if op is BinOp.MOD:
            # fmod(a, b) = a - b trunc(a / b): the quotient is piecewise constant.
            q = binary(BinOp.DIV, binary(BinOp.SUB, a, node), b)
            return _lin(one, ga, unary(UnOp.NEG, q), gb)
        raise TypeError(f"no derivative for {op}")  # pragma: no cover

    def _rfunc(self, node: RFunc) -> Grad:
        a, b, alpha = node.a, node.b, node.alpha
        ga, gb = self.grad(a), self.grad(b)
        if alpha == 1.0:
            cmp = BinOp.GE if node.kind is RKind.UNION else BinOp.LE
            take_a = binary(cmp, a, b)
            return tuple(Select(take_a, p, q) for p, q in zip(ga, gb, strict=True))  # type: ignore[return-value]
        # R_alpha: (a + b +- s) / (1 + alpha), s = sqrt(a^2 + b^2 - 2 alpha a b);
        # ds = ((a - alpha b) da + (b - alpha a) db) / s.
        s2 = binary(BinOp.ADD, unary(UnOp.SQUARE, a), unary(UnOp.SQUARE, b))
        if alpha:
            s2 = binary(BinOp.SUB, s2, binary(BinOp.MUL, 2.0 * alpha, binary(BinOp.MUL, a, b)))
        # For R0, a / sqrt(a^2 + b^2) in this form is bounded by 1 (frep.ratios).
        s = unary(UnOp.SQRT, s2)
        sign = 1.0 if node.kind is RKind.UNION else -1.0
        ka = binary(BinOp.SUB, a, binary(BinOp.MUL, alpha, b)) if alpha else a
        kb = binary(BinOp.SUB, b, binary(BinOp.MUL, alpha, a)) if alpha else b
        ca = binary(BinOp.ADD, 1.0, binary(BinOp.MUL, sign, binary(BinOp.DIV, ka, s)))
        cb = binary(BinOp.ADD, 1.0, binary(BinOp.MUL, sign, binary(BinOp.DIV, kb, s)))
        if alpha:
            ca = binary(BinOp.DIV, ca, 1.0 + alpha)
            cb = binary(BinOp.DIV, cb, 1.0 + alpha)
        return _lin(ca, ga, cb, gb)

    def _remap(self, node: Remap) -> Grad:
        # Chain rule: the inner gradient evaluated at the remapped point, times the
        # Jacobian of the map (u, v, w)(x, y, z).
        inner = self.grad(node.a)
        at = tuple(_ZERO if _is_zero(g) else Remap(g, node.x, node.y, node.z) for g in inner)
        jac = (self.grad(node.x), self.grad(node.y), self.grad(node.z))
        out = []
        for axis in range(3):
            acc: Expr = _ZERO
            for k in range(3):
                acc = _add(acc, _mul(at[k], jac[k][axis]))
            out.append(acc)
        return out[0], out[1], out[2]


def gradient(field: Expr) -> Grad:
    """The symbolic gradient ``(df/dx, df/dy, df/dz)`` of ``field``.

    Examples
    --------
    >>> from frep.expr import X, Y
    >>> from frep.tape import compile_expr
    >>> from frep.eval_array import evaluate_tape
    >>> gx, gy, gz = gradient(X * X + 3 * Y)
    >>> [float(evaluate_tape(compile_expr(g), [[2.0, 0.0, 0.0]])[0]) for g in (gx, gy, gz)]
    [4.0, 3.0, 0.0]
    """
    return _Differentiator().grad(field)
