"""HyperFun operators and built-in functions over a value domain, as ``int_calc.c`` computes them.

Each function takes the domain ``d`` first; checks the reference makes at run time
become :meth:`fail` conditions, so the values stay those of the reference at
every point where it reports no error.
"""

from __future__ import annotations

import math
from typing import Any

from frep.expr import BinOp, RKind, UnOp
from frep.hyperfun.domain import EPS

__all__ = ["binop", "builtin", "div", "hf_round", "power", "round_half_up", "truth", "unop"]

V = Any
_B = BinOp
_U = UnOp


def _abs(d: Any, v: V) -> V:
    return d.un(_U.ABS, v)


def _not(d: Any, c: V) -> V:
    """1 - c for a 0/1 value."""
    return d.bin(_B.SUB, d.const(1.0), c)


def truth(d: Any, v: V) -> V:
    """1.0 where ``|v| >= EPS`` else 0.0."""
    return d.bin(_B.GE, _abs(d, v), d.const(EPS))


def hf_round(d: Any, v: V) -> V:
    """Nearest integer, halves up (``HF_round``: ceil, minus one if more than .5 above)."""
    c = d.un(_U.CEIL, v)
    return d.select(d.bin(_B.GT, d.bin(_B.SUB, c, v), d.const(0.5)),
                    d.bin(_B.SUB, c, d.const(1.0)), c)


def trunc(d: Any, v: V) -> V:
    """Integer part toward zero (C ``modf``)."""
    return d.select(d.bin(_B.LT, v, d.const(0.0)), d.un(_U.CEIL, v), d.un(_U.FLOOR, v))


def div(d: Any, a: V, b: V) -> V:
    d.fail(d.bin(_B.LT, _abs(d, b), d.const(EPS)))
    return d.bin(_B.DIV, a, b)


def _int_power(d: Any, b: V, n: int) -> V:
    # value = 1; value *= b, n times: the same rounding as the reference.
    if n == 0:
        return d.const(1.0)
    if n == 2:
        return d.un(_U.SQUARE, b)
    acc = b
    for _ in range(n - 1):
        acc = d.bin(_B.MUL, acc, b)
    return acc


MAX_UNROLLED_POWER = 64


def power(d: Any, b: V, e: V) -> V:
    """``b ^ e`` with the reference's zero-base, integer-exponent and negative-base rules."""
    small = d.bin(_B.LT, _abs(d, b), d.const(EPS))
    ec = d.const_of(e)
    if ec is not None and not math.isfinite(ec):
        # The reference multiplies round(|e|) times: an infinite exponent never ends
        # there. Here it is IEEE pow (inf, 0 or 1), a NaN exponent an error everywhere.
        d.fail(d.const(1.0) if math.isnan(ec) else small if ec < 0 else d.const(0.0))
        return d.bin(_B.POW, b, e)
    if ec is not None:
        if ec <= EPS:
            d.fail(small)
        if ec - float(_floor(ec)) < EPS:
            n = int(round_half_up(abs(ec)))
            if n <= MAX_UNROLLED_POWER:
                val = _int_power(d, b, n)
            else:
                val = d.bin(_B.POW, b, d.const(float(n)))
            if ec < 0:
                val = d.bin(_B.DIV, d.const(1.0), val)
            if n % 2 == 1 or ec < 0:  # a tiny base gives exactly 0 in the reference
                val = d.select(small, d.const(0.0), val)
            return val
        d.fail(d.bin(_B.MUL, _not(d, small), d.bin(_B.LT, b, d.const(0.0))))
        real = d.un(_U.EXP, d.bin(_B.MUL, e, d.un(_U.LOG, b)))
        return d.select(small, d.const(0.0), real)
    is_int = d.bin(_B.LT, d.bin(_B.SUB, e, d.un(_U.FLOOR, e)), d.const(EPS))
    d.fail(d.bin(_B.MUL, small, d.bin(_B.LE, e, d.const(EPS))))
    d.fail(d.bin(_B.MUL, d.bin(_B.MUL, _not(d, small), _not(d, is_int)),
                 d.bin(_B.LT, b, d.const(0.0))))
    n = hf_round(d, _abs(d, e))
    ip = d.bin(_B.POW, b, n)
    ip = d.select(d.bin(_B.LT, e, d.const(0.0)), d.bin(_B.DIV, d.const(1.0), ip), ip)
    real = d.un(_U.EXP, d.bin(_B.MUL, e, d.un(_U.LOG, b)))
    return d.select(small, d.const(0.0), d.select(is_int, ip, real))


def _floor(v: float) -> float:
    return math.floor(v)


def round_half_up(v: float) -> float:
    """``HF_round`` on a Python float."""
    c = math.ceil(v)
    return c - 1 if c - v > 0.5 else c


def binop(d: Any, op: str, a: V, b: V) -> V:
    """The value of ``a op b`` for a HyperFun binary operator."""
    if op == "+":
        return d.bin(_B.ADD, a, b)
    if op == "-":
        return d.bin(_B.SUB, a, b)
    if op == "*":
        return d.bin(_B.MUL, a, b)
    if op == "/":
        return div(d, a, b)
    if op == "^":
        return power(d, a, b)
    if op == "|":
        return d.rfunc(RKind.UNION, a, b)
    if op in ("&", "@"):
        return d.rfunc(RKind.INTERSECTION, a, b)
    if op == "\\":
        return d.rfunc(RKind.INTERSECTION, a, d.un(_U.NEG, b))
    if op == "<":
        return d.bin(_B.LT, a, b)
    if op == "<=":
        return d.bin(_B.LE, a, b)
    if op == ">":
        return d.bin(_B.GT, a, b)
    if op == ">=":
        return d.bin(_B.GE, a, b)
    if op == "=":
        return d.bin(_B.LT, _abs(d, d.bin(_B.SUB, a, b)), d.const(EPS))
    if op == "/=":
        return d.bin(_B.GE, _abs(d, d.bin(_B.SUB, a, b)), d.const(EPS))
    if op == "and":
        return d.bin(_B.MUL, truth(d, a), truth(d, b))
    if op == "or":
        return d.bin(_B.MAX, truth(d, a), truth(d, b))
    raise ValueError(f"unknown operator {op!r}")


def unop(d: Any, op: str, a: V) -> V:
    """``op a`` for ``-``, ``+``, ``~``, ``not``."""
    if op in ("-", "~"):
        return d.un(_U.NEG, a)
    if op == "+":
        return a
    return d.bin(_B.LT, _abs(d, a), d.const(EPS))


_SIMPLE = {
    "exp": _U.EXP, "sin": _U.SIN, "cos": _U.COS, "atan": _U.ATAN, "abs": _U.ABS,
    "ceil": _U.CEIL, "floor": _U.FLOOR,
}


def builtin(d: Any, name: str, args: list[V]) -> V:
    """A built-in function of ``int_calc.c`` (``sign`` returns 1.0, as the reference)."""
    a = args[0]
    if name in _SIMPLE:
        return d.un(_SIMPLE[name], a)
    if name == "sqrt":
        d.fail(d.bin(_B.LT, a, d.const(0.0)))
        return d.un(_U.SQRT, a)
    if name in ("log", "logd"):
        d.fail(_not(d, d.bin(_B.GT, a, d.const(0.0))))
        return d.un(_U.LOG, a) if name == "log" else d.ext("logd", a)
    if name == "tan":
        d.fail(d.bin(_B.LT, _abs(d, d.un(_U.COS, a)), d.const(EPS)))
        return d.un(_U.TAN, a)
    if name in ("asin", "acos"):
        d.fail(d.bin(_B.GT, _abs(d, a), d.const(1.0)))
        return d.un(_U.ASIN if name == "asin" else _U.ACOS, a)
    if name in ("sinh", "cosh", "tanh"):
        return d.ext(name, a)
    if name == "sign":
        return d.const(1.0)
    if name == "int":
        return trunc(d, a)
    if name == "frac":
        return d.bin(_B.SUB, a, trunc(d, a))
    b = args[1]
    if name == "mod":
        return d.bin(_B.MOD, hf_round(d, a), hf_round(d, b))
    if name == "max":
        return d.bin(_B.MAX, a, b)
    if name == "min":
        return d.bin(_B.MIN, a, b)
    if name == "atan2":
        return d.bin(_B.ATAN2, a, b)
    raise ValueError(f"unknown built-in {name!r}")
