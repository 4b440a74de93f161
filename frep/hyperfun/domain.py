"""Value domains the HyperFun executor runs in, with the reference's error checks.

Both domains offer the same operations, so one executor and one library serve
both: :class:`SymDomain` builds :mod:`frep.expr` nodes (the lowering), and
:class:`ArrDomain` computes numpy arrays over a batch of points (the masked
interpreter used when a program cannot be lowered). Every operation that the
reference interpreter may reject at a point (division by ``|d| < 1e-6``, real
power of a negative base, ...) records the condition with :meth:`fail`; the
point is then a runtime-error point. Every operation is charged to the model's
:class:`~frep.hyperfun.budget.Budget` (one step; over ``n`` points for arrays).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from frep.expr import BinOp, Const, RFunc, RKind, Select, UnOp, binary, unary
from frep.expr import Expr as E
from frep.hyperfun.budget import Budget
from frep.tape import Extern

__all__ = ["EPS", "ArrDomain", "HFExtern", "NotLowerable", "SymDomain"]

EPS = 1e-6
"""The reference interpreter's global tolerance (truth, equality, division)."""


class HFExtern(Extern):
    """An :class:`~frep.tape.Extern` that is truthy.

    ``frep.tape`` tests ``instr.fn`` for truth, which a plain expression node refuses.
    """

    __slots__ = ()

    def __bool__(self) -> bool:
        return True


class NotLowerable(Exception):
    """The program cannot be lowered to an expression (point-dependent loop, size)."""


_NP1 = {
    "sinh": np.sinh, "cosh": np.cosh, "tanh": np.tanh, "logd": np.log10,
}


def _mono_bounds(fn: Any, increasing: bool = True) -> Any:
    def bounds(xb: tuple[float, float], *_: Any) -> tuple[float, float]:
        with np.errstate(all="ignore"):
            lo, hi = float(fn(xb[0])), float(fn(xb[1]))
        return (lo, hi) if increasing else (hi, lo)
    return bounds


def _cosh_bounds(xb: tuple[float, float], *_: Any) -> tuple[float, float]:
    lo, hi = xb
    with np.errstate(all="ignore"):
        top = float(max(np.cosh(lo), np.cosh(hi)))
    return (1.0 if lo <= 0 <= hi else float(min(np.cosh(lo), np.cosh(hi))), top)


_BOUNDS = {
    "sinh": _mono_bounds(np.sinh), "tanh": _mono_bounds(np.tanh),
    "logd": _mono_bounds(np.log10), "cosh": _cosh_bounds,
}


class SymDomain:
    """Values are :class:`frep.expr.Expr`; constants fold with numpy semantics."""

    symbolic = True

    def __init__(self, max_nodes: int, budget: Budget) -> None:
        self.err: E | None = None
        self.nodes = 0
        self.max_nodes = max_nodes
        self.budget = budget
        self.x_axes: dict[int, E] = {}

    # -- bookkeeping ------------------------------------------------------------------
    def count(self, e: E) -> E:
        if not isinstance(e, Const):
            self.nodes += 1
            if self.nodes > self.max_nodes:
                raise NotLowerable(f"lowered expression exceeds {self.max_nodes} nodes")
        return e

    @staticmethod
    def const_of(v: E) -> float | None:
        return v.value if isinstance(v, Const) else None

    def const(self, v: float) -> E:
        return Const(float(v))

    def _fold(self, fn: Any, *args: E) -> E | None:
        vals = [self.const_of(a) for a in args]
        if any(v is None for v in vals):
            return None
        with np.errstate(all="ignore"):
            return Const(float(fn(*(np.float64(v) for v in vals))))

    def un(self, op: UnOp, a: E) -> E:
        self.budget.spend(1)
        r = self._fold(ARR_UN[op], a)
        return r if r is not None else self.count(unary(op, a))

    def bin(self, op: BinOp, a: E, b: E) -> E:
        self.budget.spend(1)
        r = self._fold(ARR_BIN[op], a, b)
        return r if r is not None else self.count(binary(op, a, b))

    def select(self, c: E, a: E, b: E) -> E:
        self.budget.spend(1)
        cv = self.const_of(c)
        if cv is not None:
            return a if cv != 0 else b
        if a is b:
            return a
        return self.count(Select(c, a, b))

    def rfunc(self, kind: RKind, a: E, b: E) -> E:
        self.budget.spend(1)
        fn = ArrDomain.r_union if kind is RKind.UNION else ArrDomain.r_inter
        r = self._fold(fn, a, b)
        return r if r is not None else self.count(RFunc(kind, a, b, 0.0))

    def ext(self, name: str, a: E) -> E:
        self.budget.spend(1)
        r = self._fold(_NP1[name], a)
        if r is not None:
            return r
        fn = _NP1[name]
        return self.count(HFExtern(lambda x, y, z: fn(x), name=name, bounds=_BOUNDS[name], x=a))

    def fail(self, cond: E) -> None:
        self.budget.spend(1)
        cv = self.const_of(cond)
        if cv is not None and cv == 0:
            return
        self.err = cond if self.err is None else self.bin(BinOp.MAX, self.err, cond)

    def table(self, values: np.ndarray, idx: E) -> E:
        """``values[idx - 1]`` for a point-dependent item number ``idx`` (0 out of range).

        One node however long the table: a look-up, not a chain of selects.
        """
        self.budget.spend(values.size)
        table = np.asarray(values, dtype=np.float64)
        size = table.size

        def look(i: np.ndarray, *_: np.ndarray) -> np.ndarray:
            k = np.asarray(i, dtype=np.float64)
            ok = (k >= 1) & (k <= size)
            return np.where(ok, table[np.where(ok, k, 1).astype(np.int64) - 1], 0.0)

        lo, hi = float(min(table.min(), 0.0)), float(max(table.max(), 0.0))
        return self.count(HFExtern(look, name=f"table[{size}]",
                                   bounds=lambda *_: (lo, hi), x=idx))

    def zero_flag(self) -> E | None:
        return None


class ArrDomain:
    """Values are float64 arrays (or Python floats) over ``n`` points."""

    symbolic = False

    def __init__(self, n: int, budget: Budget) -> None:
        self.n = n
        self.budget = budget
        self.err = np.zeros(n, dtype=bool)

    @staticmethod
    def const_of(v: Any) -> float | None:
        return float(v) if not isinstance(v, np.ndarray) else None

    def const(self, v: float) -> float:
        return float(v)

    def un(self, op: UnOp, a: Any) -> Any:
        self.budget.spend(self.n)
        with np.errstate(all="ignore"):
            return ARR_UN[op](a)

    def bin(self, op: BinOp, a: Any, b: Any) -> Any:
        self.budget.spend(self.n)
        with np.errstate(all="ignore"):
            return ARR_BIN[op](a, b)

    def select(self, c: Any, a: Any, b: Any) -> Any:
        self.budget.spend(self.n)
        if not isinstance(c, np.ndarray):
            return a if c != 0 else b
        return np.where(c != 0, a, b)

    @staticmethod
    def r_union(a: Any, b: Any) -> Any:
        return a + b + np.sqrt(a * a + b * b)

    @staticmethod
    def r_inter(a: Any, b: Any) -> Any:
        return a + b - np.sqrt(a * a + b * b)

    def rfunc(self, kind: RKind, a: Any, b: Any) -> Any:
        self.budget.spend(self.n)
        with np.errstate(all="ignore"):
            return self.r_union(a, b) if kind is RKind.UNION else self.r_inter(a, b)

    def ext(self, name: str, a: Any) -> Any:
        self.budget.spend(self.n)
        with np.errstate(all="ignore"):
            return _NP1[name](a)

    def fail(self, cond: Any) -> None:
        self.budget.spend(self.n)
        if isinstance(cond, np.ndarray):
            self.err |= cond != 0
        elif cond != 0:
            self.err[:] = True


ARR_UN: dict[UnOp, Any] = {
    UnOp.NEG: np.negative, UnOp.ABS: np.abs, UnOp.SQRT: np.sqrt, UnOp.SQUARE: np.square,
    UnOp.SIN: np.sin, UnOp.COS: np.cos, UnOp.TAN: np.tan, UnOp.ASIN: np.arcsin,
    UnOp.ACOS: np.arccos, UnOp.ATAN: np.arctan, UnOp.EXP: np.exp, UnOp.LOG: np.log,
    UnOp.FLOOR: np.floor, UnOp.CEIL: np.ceil, UnOp.SIGN: np.sign,
}


def _cmp(fn: Any) -> Any:
    def op(a: Any, b: Any) -> Any:
        r = fn(a, b)
        return r.astype(np.float64) if isinstance(r, np.ndarray) else float(r)
    return op


ARR_BIN: dict[BinOp, Any] = {
    BinOp.ADD: np.add, BinOp.SUB: np.subtract, BinOp.MUL: np.multiply,
    BinOp.DIV: np.divide, BinOp.POW: np.power, BinOp.MIN: np.minimum,
    BinOp.MAX: np.maximum, BinOp.ATAN2: np.arctan2, BinOp.MOD: np.fmod,
    BinOp.LT: _cmp(np.less), BinOp.LE: _cmp(np.less_equal), BinOp.GT: _cmp(np.greater),
    BinOp.GE: _cmp(np.greater_equal), BinOp.EQ: _cmp(np.equal), BinOp.NE: _cmp(np.not_equal),
}

