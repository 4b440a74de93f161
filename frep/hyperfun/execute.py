"""Run a HyperFun object in a value domain: symbolic lowering or masked arrays.

Variables and array items are slots ``(value, defined)``: ``value`` is None until a
first assignment on some path, ``defined`` is None when assigned on every path
and otherwise a 0/1 domain value. Reading a slot that may be unassigned records a
runtime error ("Not initialized variable") where it is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from frep.hyperfun import ast, library_attr, library_conv, library_numeric  # noqa: F401  (register)
from frep.hyperfun.catalog import BUILTINS
from frep.hyperfun.domain import ArrDomain, NotLowerable
from frep.hyperfun.errors import HyperFunError, HyperFunLimitError
from frep.hyperfun.library import LIBRARY_IMPL, Degenerate
from frep.hyperfun.ops import binop, builtin, hf_round, truth, unop

__all__ = ["MAX_LOOP_ITERATIONS", "Env", "Executor"]

MAX_LOOP_ITERATIONS = 100_000
"""Iterations one ``while`` statement may run (per point when interpreted)."""

Slot = tuple[Any, Any]
_UNSET: Slot = (None, None)


@dataclass
class Env:
    """Variables and arrays of one running object."""

    scalars: dict[str, Slot] = field(default_factory=dict)
    arrays: dict[str, list[Slot]] = field(default_factory=dict)

    def copy(self) -> Env:
        return Env(dict(self.scalars), {k: list(v) for k, v in self.arrays.items()})

    def take(self, idx: np.ndarray) -> Env:
        sub = lambda v: v[idx] if isinstance(v, np.ndarray) else v  # noqa: E731
        slot = lambda s: (sub(s[0]), sub(s[1]))  # noqa: E731
        return Env({k: slot(s) for k, s in self.scalars.items()},
                   {k: [slot(s) for s in v] for k, v in self.arrays.items()})

    def put(self, idx: np.ndarray, sub: Env, n: int) -> None:
        for k, s in sub.scalars.items():
            self.scalars[k] = _put_slot(self.scalars.get(k, _UNSET), idx, s, n)
        for k, items in sub.arrays.items():
            full = self.arrays[k]
            for i, s in enumerate(items):
                full[i] = _put_slot(full[i], idx, s, n)


def _put_value(old: Any, idx: np.ndarray, new: Any, n: int) -> Any:
    if old is new:
        return old
    if isinstance(old, np.ndarray):
        base = old.astype(np.float64, copy=True)
    else:
        base = np.full(n, 0.0 if old is None else float(old))
    base[idx] = 0.0 if new is None else new
    return base


def _put_slot(old: Slot, idx: np.ndarray, new: Slot, n: int) -> Slot:
    if old is new:
        return old
    value = None if old[0] is None and new[0] is None else _put_value(old[0], idx, new[0], n)
    od = 0.0 if old[0] is None else (1.0 if old[1] is None else old[1])
    nd = 0.0 if new[0] is None else (1.0 if new[1] is None else new[1])
    if isinstance(od, float) and isinstance(nd, float) and od == nd == 1.0:
        return (value, None)
    return (value, _put_value(od, idx, nd, n))


class Executor:
    """Runs objects of ``program`` in domain ``d`` (see :mod:`frep.hyperfun.domain`)."""

    def __init__(self, d: Any, program: ast.Program, path: str) -> None:
        self.d = d
        self.program = program
        self.path = path

    # -- objects ----------------------------------------------------------------------
    def run_object(self, obj: ast.Object, x: list[Any], a: list[Any], s: list[Any]) -> Any:
        """Value of ``obj`` with argument arrays of slots ``x``, ``a``, ``s`` (mutated)."""
        env = Env()
        env.arrays["x"], env.arrays["a"], env.arrays["s"] = x, a, s
        for name, size in obj.arrays:
            env.arrays[name] = [_UNSET] * size
        self.block(obj.body, env)
        return self.expr(obj.result, env)

    # -- statements -------------------------------------------------------------------
    def block(self, stmts: tuple[ast.Stmt, ...], env: Env) -> None:
        for st in stmts:
            self.stmt(st, env)

    def stmt(self, st: ast.Stmt, env: Env) -> None:
        d = self.d
        if isinstance(st, ast.Assign):
            env.scalars[st.name] = (self.expr(st.value, env), None)
        elif isinstance(st, ast.AssignIndex):
            items = env.arrays[st.array]
            idx = hf_round(d, self.expr(st.index, env))
            value = self.expr(st.value, env)
            self.store(items, idx, value)
        elif isinstance(st, ast.AssignList):
            items = env.arrays[st.array]
            for i, v in enumerate(st.values):
                items[i] = (d.const(v), None)
        elif isinstance(st, ast.If):
            self.if_stmt(st, env)
        elif isinstance(st, ast.While):
            self.while_stmt(st, env)
        else:  # pragma: no cover - the parser makes no other statements
            raise TypeError(type(st).__name__)

    def store(self, items: list[Slot], idx: Any, value: Any) -> None:
        d = self.d
        k = d.const_of(idx)
        if k is not None:
            if 1 <= k <= len(items):
                items[int(k) - 1] = (value, None)
            else:
                d.fail(d.const(1.0))
            return
        d.fail(self.out_of_range(idx, len(items)))
        for i, old in enumerate(items):
            hit = d.bin(_EQ, idx, d.const(i + 1.0))
            items[i] = _merge(d, hit, (value, None), old)

    def out_of_range(self, idx: Any, n: int) -> Any:
        d = self.d
        return d.bin(_MAX, d.bin(_LT, idx, d.const(1.0)), d.bin(_GT, idx, d.const(float(n))))

    def if_stmt(self, st: ast.If, env: Env) -> None:
        d = self.d
        c = truth(d, self.expr(st.cond, env))
        cv = d.const_of(c)
        if cv is not None:
            self.block(st.then if cv else st.orelse, env)
            return
        if d.symbolic:
            saved = d.err
            branches = []
            for body in (st.then, st.orelse):
                d.err = None
                sub = env.copy()
                self.block(body, sub)
                branches.append((sub, d.err))
            (et, errt), (ee, erre) = branches
            d.err = saved
            if errt is not None or erre is not None:
                zero = d.const(0.0)
                d.fail(d.select(c, zero if errt is None else errt, zero if erre is None else erre))
            _merge_env(d, c, et, ee, env)
            return
        mask = c != 0
        for body, sel in ((st.then, mask), (st.orelse, ~mask)):
            idx = np.nonzero(sel)[0]
            if idx.size and body:
                self.run_subset(body, env, idx)

    def run_subset(self, body: tuple[ast.Stmt, ...], env: Env, idx: np.ndarray) -> None:
        outer = self.d
        sub_env = env.take(idx)
        self.d = ArrDomain(idx.size)
        try:
            self.block(body, sub_env)
            outer.err[idx] |= self.d.err
        finally:
            self.d = outer
        env.put(idx, sub_env, outer.n)

    def while_stmt(self, st: ast.While, env: Env) -> None:
        d = self.d
        if d.symbolic:
            for _ in range(MAX_LOOP_ITERATIONS):
                c = truth(d, self.expr(st.cond, env))
                cv = d.const_of(c)
                if cv is None:
                    raise NotLowerable(f"{self.path}:{st.line}:{st.col}: loop condition "
                                       f"depends on the point")
                if not cv:
                    return
                self.block(st.body, env)
            raise HyperFunLimitError(
                f"loop runs more than {MAX_LOOP_ITERATIONS} iterations", self.path, st.line, st.col)
        active = np.nonzero(~d.err)[0]
        for _ in range(MAX_LOOP_ITERATIONS):
            if active.size == 0:
                return
            outer = d
            sub_env = env.take(active)
            self.d = ArrDomain(active.size)
            try:
                c = np.broadcast_to(truth(self.d, self.expr(st.cond, sub_env)), (active.size,))
                go = (c != 0) & ~self.d.err
                outer.err[active] |= self.d.err
                sel = np.nonzero(go)[0]
                if sel.size:
                    inner = sub_env.take(sel)
                    self.d = ArrDomain(sel.size)
                    self.block(st.body, inner)
                    outer.err[active[sel]] |= self.d.err
                    sub_env.put(sel, inner, active.size)
                    go &= np.isin(np.arange(active.size), sel[~self.d.err])
            finally:
                self.d = outer
            env.put(active, sub_env, d.n)
            active = active[go]
        d.err[active] = True  # the iteration cap: these points never finish

    # -- expressions ------------------------------------------------------------------
    def read(self, slot: Slot) -> Any:
        d = self.d
        value, defined = slot
        if value is None:
            d.fail(d.const(1.0))
            return d.const(0.0)
        if defined is not None:
            d.fail(d.bin(_SUB, d.const(1.0), defined))
        return value

    def expr(self, e: ast.Expr, env: Env) -> Any:
        d = self.d
        if isinstance(e, ast.Num):
            return d.const(e.value)
        if isinstance(e, ast.VarRef):
            return self.read(env.scalars.get(e.name, _UNSET))
        if isinstance(e, ast.Index):
            return self.index(env.arrays[e.array], hf_round(d, self.expr(e.index, env)))
        if isinstance(e, ast.Unary):
            return unop(d, e.op, self.expr(e.operand, env))
        if isinstance(e, ast.BinOp):
            return binop(d, e.op, self.expr(e.left, env), self.expr(e.right, env))
        if isinstance(e, ast.Call):
            return self.call(e, env)
        if isinstance(e, ast.BodyCall):
            return self.body_call(e, env)
        raise TypeError(type(e).__name__)  # pragma: no cover

    def index(self, items: list[Slot], idx: Any) -> Any:
        d = self.d
        k = d.const_of(idx)
        if k is not None:
            if 1 <= k <= len(items):
                return self.read(items[int(k) - 1])
            d.fail(d.const(1.0))
            return d.const(0.0)
        d.fail(self.out_of_range(idx, len(items)))
        value: Any = d.const(0.0)
        for i in range(len(items) - 1, -1, -1):
            hit = d.bin(_EQ, idx, d.const(i + 1.0))
            slot = items[i]
            if slot[0] is None:
                d.fail(hit)
                continue
            if slot[1] is not None:
                d.fail(d.bin(_MUL, hit, d.bin(_SUB, d.const(1.0), slot[1])))
            value = d.select(hit, slot[0], value)
        return value

    def array_values(self, items: list[Slot]) -> list[Any]:
        return [self.read(s) for s in items]

    def call(self, e: ast.Call, env: Env) -> Any:
        d = self.d
        args: list[Any] = []
        arrays: list[tuple[list[Slot], list[Any]]] = []
        shared: dict[str, list[Any]] = {}  # an array passed twice is one array (C aliasing)
        for arg in e.args:
            if isinstance(arg, ast.ArrayArg):
                if arg.name not in shared:
                    items = env.arrays[arg.name]
                    shared[arg.name] = self.array_values(items)
                    arrays.append((items, shared[arg.name]))
                args.append(shared[arg.name])
            else:
                args.append(self.expr(arg, env))  # type: ignore[arg-type]
        if e.name in BUILTINS:
            return builtin(d, e.name, args)
        impl = LIBRARY_IMPL.get(e.name)
        if impl is None:
            raise HyperFunError(f"library function {e.name} is not implemented in frepslice",
                                self.path, e.line, e.col)
        try:
            result = impl(d, *args)
        except (IndexError, Degenerate) as exc:
            detail = str(exc) if isinstance(exc, Degenerate) else "an array argument is too short"
            raise HyperFunError(f"{e.name}: {detail}", self.path, e.line, e.col) from None
        for items, values in arrays:  # arrays are passed by reference
            for i, v in enumerate(values):
                if v is not items[i][0]:
                    items[i] = (v, None)
        return result

    def body_call(self, e: ast.BodyCall, env: Env) -> Any:
        callee = self.program.find(e.name)
        assert callee is not None
        src = [env.arrays[a.name] for a in e.arrays]
        x = [(v, None) for v in self.array_values(src[0])]
        a = [(v, None) for v in self.array_values(src[1])]
        if len(src) == 3:
            s = [(v, None) for v in self.array_values(src[2])]
        else:
            s = [(self.d.const(0.0), None)] * callee.sdim
        value = self.run_object(callee, x, a, s)
        if len(src) == 3:  # value-result: s comes back, x and a do not
            src[2][:] = s
        return value


def _merge(d: Any, c: Any, a: Slot, b: Slot) -> Slot:
    """The slot holding ``a`` where ``c`` else ``b``."""
    if a is b:
        return a
    if a[0] is None and b[0] is None:
        return _UNSET
    va = d.const(0.0) if a[0] is None else a[0]
    vb = d.const(0.0) if b[0] is None else b[0]
    da = d.const(0.0) if a[0] is None else (d.const(1.0) if a[1] is None else a[1])
    db = d.const(0.0) if b[0] is None else (d.const(1.0) if b[1] is None else b[1])
    defined = d.select(c, da, db)
    dv = d.const_of(defined)
    return (d.select(c, va, vb), None if dv == 1.0 else defined)


def _merge_env(d: Any, c: Any, et: Env, ee: Env, out: Env) -> None:
    for name in set(et.scalars) | set(ee.scalars):
        out.scalars[name] = _merge(d, c, et.scalars.get(name, _UNSET),
                                   ee.scalars.get(name, _UNSET))
    for name, items in out.arrays.items():
        ti, ei = et.arrays[name], ee.arrays[name]
        items[:] = [_merge(d, c, p, q) for p, q in zip(ti, ei, strict=True)]


from frep.expr import BinOp as _BinOp  # noqa: E402

_EQ, _LT, _GT, _MAX, _SUB, _MUL = (_BinOp.EQ, _BinOp.LT, _BinOp.GT, _BinOp.MAX, _BinOp.SUB,
                                   _BinOp.MUL)
