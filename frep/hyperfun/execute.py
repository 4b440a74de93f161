"""Run a HyperFun object in a value domain: symbolic lowering or masked arrays.

Variables and array items are slots ``(value, defined)``: ``value`` is None until a
first assignment on some path, ``defined`` is None when assigned on every path
and otherwise a 0/1 domain value. Reading a slot that may be unassigned records a
runtime error ("Not initialized variable") where it is.

Loops run until their condition fails: the model's
:class:`~frep.hyperfun.budget.Budget`, charged by every operation, is what stops
one that never ends, naming the innermost loop or call it was in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from frep.hyperfun import ast, library_attr, library_conv, library_numeric  # noqa: F401  (register)
from frep.hyperfun.catalog import BUILTINS
from frep.hyperfun.domain import ArrDomain, NotLowerable
from frep.hyperfun.errors import HyperFunError
from frep.hyperfun.library import LIBRARY_IMPL, Degenerate
from frep.hyperfun.ops import binop, builtin, hf_round, truth, unop

__all__ = ["LOOP_STEPS", "Env", "Executor"]

TABLE_MIN = 8
"""Arrays longer than this, holding constants, are read by a point-dependent index as
one table look-up when lowered (instead of a select per item)."""

LOOP_STEPS = 2
"""Budget steps one iteration of an interpreted loop costs besides its own operations
(its bookkeeping; copying the variables for the points still looping, when some have
left, is charged per slot)."""

Slot = tuple[Any, Any]
_UNSET: Slot = (None, None)


@dataclass
class Env:
    """Variables and arrays of one running object."""

    scalars: dict[str, Slot] = field(default_factory=dict)
    arrays: dict[str, list[Slot]] = field(default_factory=dict)

    def copy(self) -> Env:
        return Env(dict(self.scalars), {k: list(v) for k, v in self.arrays.items()})

    def size(self) -> int:
        """Slots held: what copying the environment in and out of a loop costs."""
        return len(self.scalars) + sum(len(v) for v in self.arrays.values())

    def take(self, idx: np.ndarray) -> Env:
        """The slots at points ``idx``; a slot with no per-point value is shared, not copied."""
        return Env({k: _take_slot(s, idx) for k, s in self.scalars.items()},
                   {k: _take_items(v, idx) for k, v in self.arrays.items()})

    def put(self, idx: np.ndarray, sub: Env, n: int) -> None:
        for k, s in sub.scalars.items():
            self.scalars[k] = _put_slot(self.scalars.get(k, _UNSET), idx, s, n)
        for k, items in sub.arrays.items():
            full = self.arrays[k]
            changed = [i for i, (a, b) in enumerate(zip(full, items, strict=True)) if a is not b]
            for i in changed:  # untouched items need no writing back
                full[i] = _put_slot(full[i], idx, items[i], n)


def _take_slot(s: Slot, idx: np.ndarray) -> Slot:
    v, d = s
    if isinstance(v, np.ndarray) or isinstance(d, np.ndarray):
        return (v[idx] if isinstance(v, np.ndarray) else v,
                d[idx] if isinstance(d, np.ndarray) else d)
    return s


def _take_items(items: list[Slot], idx: np.ndarray) -> list[Slot]:
    if not any(isinstance(v, np.ndarray) or isinstance(d, np.ndarray) for v, d in items):
        return list(items)
    return [_take_slot(s, idx) for s in items]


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
        self.sites = d.budget.sites  # the loops and calls being run, for budget errors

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
            self.store(items, idx, value, st)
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

    def store(self, items: list[Slot], idx: Any, value: Any, node: ast.Node) -> None:
        d = self.d
        k = d.const_of(idx)
        if k is not None:
            if 1 <= k <= len(items):  # False for NaN and infinities
                items[int(k) - 1] = (value, None)
            else:
                d.fail(d.const(1.0))
            return
        self.sites.append(node)
        try:
            d.fail(self.out_of_range(idx, len(items)))
            if d.symbolic:
                for i, old in enumerate(items):
                    hit = d.bin(_EQ, idx, d.const(i + 1.0))
                    items[i] = _merge(d, hit, (value, None), old)
                return
            # Per point: only the items some point writes change.
            k_all, ok = _item_numbers(idx, len(items), d.n)
            for i in np.unique(k_all[ok]).tolist():
                hit = (k_all == i).astype(np.float64)
                items[i] = _merge(d, hit, (value, None), items[i])
        finally:
            self.sites.pop()

    def out_of_range(self, idx: Any, n: int) -> Any:
        """1 where ``idx`` is not an item number of an ``n``-item array (NaN included)."""
        d = self.d
        within = d.bin(_MUL, d.bin(_GE, idx, d.const(1.0)), d.bin(_LE, idx, d.const(float(n))))
        return d.bin(_SUB, d.const(1.0), within)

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
        self.d = ArrDomain(idx.size, outer.budget)
        try:
            self.block(body, sub_env)
            outer.err[idx] |= self.d.err
        finally:
            self.d = outer
        env.put(idx, sub_env, outer.n)

    def while_stmt(self, st: ast.While, env: Env) -> None:
        self.sites.append(st)
        try:
            if self.d.symbolic:
                self.while_symbolic(st, env)
            else:
                self.while_masked(st, env)
        finally:
            self.sites.pop()

    def while_symbolic(self, st: ast.While, env: Env) -> None:
        d = self.d
        while True:
            c = truth(d, self.expr(st.cond, env))
            cv = d.const_of(c)
            if cv is None:
                raise NotLowerable(f"{self.path}:{st.line}:{st.col}: loop condition "
                                   f"depends on the point")
            if not cv:
                return
            self.block(st.body, env)

    def while_masked(self, st: ast.While, env: Env) -> None:
        d = self.d
        active = np.nonzero(~d.err)[0]
        while active.size:
            # Points still looping run on copies of the variables, unless all still loop.
            whole = active.size == d.n
            for _ in range(LOOP_STEPS):
                d.budget.spend(active.size)
            outer = d
            if not whole:
                d.budget.spend(env.size())
            sub_env = env if whole else env.take(active)
            self.d = ArrDomain(active.size, d.budget)
            try:
                c = np.broadcast_to(truth(self.d, self.expr(st.cond, sub_env)), (active.size,))
                go = (c != 0) & ~self.d.err
                outer.err[active] |= self.d.err
                sel = np.nonzero(go)[0]
                if sel.size:
                    every = sel.size == active.size
                    inner = sub_env if every else sub_env.take(sel)
                    self.d = ArrDomain(sel.size, d.budget)
                    self.block(st.body, inner)
                    outer.err[active[sel]] |= self.d.err
                    if not every:
                        sub_env.put(sel, inner, active.size)
                    go &= np.isin(np.arange(active.size), sel[~self.d.err])
            finally:
                self.d = outer
            if not whole:
                env.put(active, sub_env, d.n)
            active = active[go]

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
            return self.index(env.arrays[e.array], hf_round(d, self.expr(e.index, env)), e)
        if isinstance(e, ast.Unary):
            return unop(d, e.op, self.expr(e.operand, env))
        if isinstance(e, ast.BinOp):
            # Binary operators associate to the left: ``a + b + c + ...`` is a tree as deep
            # as the chain is long, so the chain is walked in a loop, not by recursion
            # (the right operands nest only through brackets, which the parser caps).
            spine = []
            while isinstance(e, ast.BinOp):
                spine.append(e)
                e = e.left
            acc = self.expr(e, env)
            for node in reversed(spine):
                acc = binop(self.d, node.op, acc, self.expr(node.right, env))
            return acc
        if isinstance(e, ast.Call):
            return self.call(e, env)
        if isinstance(e, ast.BodyCall):
            return self.body_call(e, env)
        raise TypeError(type(e).__name__)  # pragma: no cover

    def index(self, items: list[Slot], idx: Any, node: ast.Node) -> Any:
        d = self.d
        k = d.const_of(idx)
        if k is not None:
            if 1 <= k <= len(items):  # False for NaN and infinities
                return self.read(items[int(k) - 1])
            d.fail(d.const(1.0))
            return d.const(0.0)
        self.sites.append(node)
        try:
            d.fail(self.out_of_range(idx, len(items)))
            if d.symbolic:
                table = _constant_table(items) if len(items) > TABLE_MIN else None
                if table is not None:
                    values, missing = table
                    if missing.any():
                        d.fail(d.table(missing.astype(np.float64), idx))
                    return d.table(values, idx)
                if 3 * len(items) > d.max_nodes - d.nodes:
                    raise NotLowerable(f"{self.path}:{node.line}:{node.col}: an array of "
                                       f"{len(items)} items indexed by a point-dependent value")
                return self.select_item(items, idx)
            return self.gather(items, idx)
        finally:
            self.sites.pop()

    def gather(self, items: list[Slot], idx: np.ndarray) -> np.ndarray:
        """``items[idx]`` per point, grouping the points by item (a table look-up)."""
        d = self.d
        k_all, ok = _item_numbers(idx, len(items), d.n)
        d.budget.spend(d.n)
        value = np.zeros(d.n)
        pts = np.flatnonzero(ok)
        k = k_all[pts]
        order = np.argsort(k, kind="stable")
        pts, k = pts[order], k[order]
        cuts = np.flatnonzero(np.diff(k)) + 1
        d.budget.spend(cuts.size)
        for group in np.split(pts, cuts) if pts.size else []:
            v, defined = items[int(k_all[group[0]])]
            if v is None:
                d.err[group] = True
                continue
            value[group] = v[group] if isinstance(v, np.ndarray) else v
            if defined is not None:
                undef = (defined[group] if isinstance(defined, np.ndarray) else defined) == 0
                d.err[group] |= undef
        return value

    def select_item(self, items: list[Slot], idx: Any) -> Any:
        """``items[idx]`` as a chain of selects (the lowering)."""
        d = self.d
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
        self.sites.append(e)
        try:
            result = impl(d, *args)
        except (IndexError, Degenerate) as exc:
            detail = str(exc) if isinstance(exc, Degenerate) else "an array argument is too short"
            raise HyperFunError(f"{e.name}: {detail}", self.path, e.line, e.col) from None
        finally:
            self.sites.pop()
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
        self.sites.append(e)
        try:
            value = self.run_object(callee, x, a, s)
        finally:
            self.sites.pop()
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
from frep.expr import Const  # noqa: E402

_EQ, _GE, _LE, _SUB, _MUL = (_BinOp.EQ, _BinOp.GE, _BinOp.LE, _BinOp.SUB, _BinOp.MUL)


def _constant_table(items: list[Slot]) -> tuple[np.ndarray, np.ndarray] | None:
    """The items' values and which are unassigned, if every item is a constant or unset."""
    values = np.zeros(len(items))
    missing = np.zeros(len(items), dtype=bool)
    for i, (v, defined) in enumerate(items):
        if v is None:
            missing[i] = True
        elif isinstance(v, Const) and defined is None:
            values[i] = v.value
        else:
            return None
    return values, missing


def _item_numbers(idx: Any, size: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """0-based item numbers of rounded indices ``idx`` over ``n`` points (-1 where out of
    range, NaN included), and the in-range mask."""
    idx = np.broadcast_to(np.asarray(idx, dtype=np.float64), (n,))
    ok = (idx >= 1) & (idx <= size)
    return np.where(ok, idx, 0).astype(np.int64) - 1, ok
