"""Interval evaluator: bounds of a tape over many axis-aligned boxes at once.

With numba installed the compiled interpreter of :mod:`frep.jit` applies the same
rules; this numpy path is the reference and the fallback (tapes with externs).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from frep import jit
from frep.interval_ops import (  # the kernels, one per op
    INF,
    UNARY_BOUNDS,
    Arr,
    Interval,
    any_nan,
    either_flag,
    interval_atan2,
    interval_compare,
    interval_div,
    interval_mod,
    interval_mul,
    interval_ndiv,
    interval_pow,
    interval_r_func,
    is_unbounded,
)
from frep.tape import Tape
from frep.values import OUTSIDE

__all__ = ["Interval", "IntervalProgram", "evaluate_interval", "finish_bounds", "interval_sign",
           "prepare", "step"]

_FINITE_ON_FINITE = frozenset({"const", "var", "copy", "neg", "abs", "square", "sqrt", "add",
                               "sub", "mul", "min", "max", "floor", "ceil", "r_union",
                               "r_intersection", "select", "mod"})
_ALWAYS_FINITE = frozenset({"sin", "cos", "atan", "asin", "acos", "atan2", "sign", "lt", "le",
                            "gt", "ge", "eq", "ne"})


@dataclass(frozen=True, eq=False)
class IntervalProgram:
    """A tape prepared for interval evaluation (prepare once, evaluate many times)."""

    tape: Tape
    last: tuple[int, ...]
    expo: tuple[float | None, ...]
    #: Slots that may hold an infinity at some point: only there do ops check for
    #: inf - inf and 0 * inf (NaN).
    unbounded: tuple[bool, ...]


@lru_cache(maxsize=4096)
def prepare(tape: Tape) -> IntervalProgram:
    """Analyse ``tape`` once for :func:`evaluate_interval` (cached per tape)."""
    last, expo = _plan(tape)
    unb: list[bool] = []
    for i, ins in enumerate(tape.instrs):
        if ins.op in _ALWAYS_FINITE:
            unb.append(False)
        elif ins.op in _FINITE_ON_FINITE:
            unb.append(any(unb[a] for a in ins.args))
        elif ins.op == "div" and tape.instrs[ins.args[1]].op == "const" \
                and tape.instrs[ins.args[1]].value != 0:
            unb.append(unb[ins.args[0]])
        elif ins.op == "pow" and expo[i] is not None and expo[i] >= 0:  # type: ignore[operator]
            unb.append(unb[ins.args[0]])
        else:
            unb.append(True)
    return IntervalProgram(tape, last, expo, tuple(unb))


def _plan(tape: Tape) -> tuple[tuple[int, ...], tuple[float | None, ...]]:
    """Last reader of each slot, and the constant exponent of each ``pow``."""
    last = list(range(len(tape.instrs)))
    for i, ins in enumerate(tape.instrs):
        for a in ins.args:
            last[a] = i
    last[tape.output] = len(tape.instrs)
    expo: list[float | None] = [None] * len(tape.instrs)
    for i, ins in enumerate(tape.instrs):
        if ins.op == "pow" and tape.instrs[ins.args[1]].op == "const":
            expo[i] = tape.instrs[ins.args[1]].value
    return tuple(last), tuple(expo)


def evaluate_interval(tape: Tape | IntervalProgram, xlo: Arr, xhi: Arr, ylo: Arr, yhi: Arr,
                      zlo: Arr, zhi: Arr) -> tuple[Arr, Arr]:
    """Bounds of the field over boxes ``[xlo, xhi] x [ylo, yhi] x [zlo, zhi]``.

    Parameters
    ----------
    tape : Tape or IntervalProgram
        A program from :func:`prepare` saves re-analysing the tape per call.
    xlo, xhi, ylo, yhi, zlo, zhi : (n,) float
        Box corners, mm; scalars broadcast.

    Returns
    -------
    lo, hi : (n,) float64
        Bounds of the field as consumers read it (:mod:`frep.values`: NaN and
        infinities are outside, read as -1): every finite value the dense
        evaluator can produce at a point of box ``k`` lies in ``[lo[k], hi[k]]``;
        where a point may give NaN or an infinity, ``lo`` is at most -1; where no
        point can give a finite value (the bounds are both infinite on one side,
        or the field is a constant that is not finite), ``lo = hi = -1``: the box is
        proven outside.
    """
    cols = [np.asarray(v, dtype=np.float64) for v in (xlo, xhi, ylo, yhi, zlo, zhi)]
    n = np.broadcast(*cols).shape
    const = _constant(tape.tape if isinstance(tape, IntervalProgram) else tape)
    if const is not None:  # the same at every point: exact
        c = const if math.isfinite(const) else OUTSIDE
        return np.full(n, c), np.full(n, c)
    if jit.enabled():
        box = np.empty((6, math.prod(n)))
        for k, c in enumerate(cols):
            box[k] = np.broadcast_to(c, n).reshape(-1)
        fast = jit.evaluate_boxes(tape.tape if isinstance(tape, IntervalProgram) else tape, box)
        if fast is not None:
            return fast[0].reshape(n), fast[1].reshape(n)
    lo, hi, nan = _run(tape, *cols)
    return finish_bounds(lo, hi, nan, n)


def finish_bounds(lo: Arr, hi: Arr, nan: Arr | None, n: tuple[int, ...]) -> tuple[Arr, Arr]:
    """The output interval as consumers read it (see :func:`evaluate_interval`)."""
    lo = np.broadcast_to(lo, n).astype(np.float64)
    hi = np.broadcast_to(hi, n).astype(np.float64)
    none = (lo == INF) | (hi == -INF)  # every point +inf, or every point -inf
    bad = ~np.isfinite(lo) | ~np.isfinite(hi)
    if nan is not None:
        bad = bad | np.broadcast_to(nan, n)
    lo = np.where(bad, np.minimum(np.where(np.isnan(lo), -INF, lo), OUTSIDE), lo)
    hi = np.where(np.isnan(hi), INF, hi)
    return np.where(none, OUTSIDE, lo), np.where(none, OUTSIDE, hi)


# Shortened programs (frep.simplify) are many: room for a layer's worth.
@lru_cache(maxsize=4096)
def _constant(tape: Tape) -> float | None:
    """The field's value if it depends on no coordinate (no var or extern reaches the output)."""
    dep = [False] * len(tape.instrs)
    for i, ins in enumerate(tape.instrs):
        dep[i] = ins.op in ("var", "extern") or any(dep[a] for a in ins.args)
    if dep[tape.output]:
        return None
    from frep.eval_array import evaluate_xyz

    zero = np.zeros(1)
    return float(evaluate_xyz(tape, zero, zero, zero)[0])


def interval_sign(tape: Tape | IntervalProgram, xlo: Arr, xhi: Arr, ylo: Arr, yhi: Arr,
                  zlo: Arr, zhi: Arr) -> Arr:
    """Per box: 1 if proven inside (f >= 0 everywhere), -1 if proven outside, 0 if unknown.

    Returns
    -------
    (n,) int8
    """
    lo, hi = evaluate_interval(tape, xlo, xhi, ylo, yhi, zlo, zhi)
    return np.where(lo >= 0, 1, np.where(hi < 0, -1, 0)).astype(np.int8)


def _run(prog: Tape | IntervalProgram, xlo: Arr, xhi: Arr, ylo: Arr, yhi: Arr, zlo: Arr,
         zhi: Arr) -> Interval:
    if not isinstance(prog, IntervalProgram):
        prog = prepare(prog)
    tape, last, expo, unb = prog.tape, prog.last, prog.expo, prog.unbounded
    coords = ((xlo, xhi), (ylo, yhi), (zlo, zhi))
    slots: list[Interval | None] = [None] * len(tape.instrs)
    with np.errstate(all="ignore"):
        for i, ins in enumerate(tape.instrs):
            slots[i] = step(ins, i, slots, coords, expo, unb)
            for a in ins.args:
                if last[a] == i:
                    slots[a] = None
    out = slots[tape.output]
    assert out is not None
    return out


def step(ins, i: int, slots: list, coords: tuple, expo: tuple,  # type: ignore[no-untyped-def]
          unb: tuple[bool, ...]) -> Interval:
    """Interval of instruction ``ins`` (slot ``i``) from its arguments' in ``slots``."""
    op, args = ins.op, ins.args
    if op == "const":
        v = np.float64(ins.value)
        return v, v, None
    if op == "var":
        lo, hi = coords[int(ins.value)]
        return lo, hi, None
    if op in UNARY_BOUNDS:
        al, ah, an = slots[args[0]]
        lo, hi, nan = UNARY_BOUNDS[op](al, ah)
        return lo, hi, any_nan(an, nan)
    if op == "select":
        (cl, ch, cn), (al, ah, an), (bl, bh, bn) = (slots[a] for a in args)
        # NaN != 0 is true: a NaN condition picks the first branch.
        take_a = (cl > 0) | (ch < 0)
        take_b = (cl == 0) & (ch == 0)
        if cn is not None:
            take_b = take_b & ~cn
        lo = np.where(take_a, al, np.where(take_b, bl, np.minimum(al, bl)))
        hi = np.where(take_a, ah, np.where(take_b, bh, np.maximum(ah, bh)))
        return lo, hi, any_nan(an, bn)
    if op == "extern":
        fn = ins.fn
        assert fn is not None
        if fn.bounds is None:
            shape = np.broadcast(*(slots[a][0] for a in args)).shape
            return np.full(shape, -INF), np.full(shape, INF), None
        lo, hi = _extern_bounds(fn.bounds, [slots[a] for a in args])
        return lo, hi, any_nan(*(slots[a][2] for a in args))
    (al, ah, an), (bl, bh, bn) = slots[args[0]], slots[args[1]]
    nan = any_nan(an, bn)
    if op in ("lt", "le", "gt", "ge", "eq", "ne"):
        lo, hi = interval_compare(op, al, ah, bl, bh)
        if nan is not None:  # NaN compares false (ne: true): anything in [0, 1]
            lo, hi = np.where(nan, 0.0, lo), np.where(nan, 1.0, hi)
        return lo, hi, None
    if unb[args[0]] or unb[args[1]]:
        inf_in = is_unbounded(al, ah) | is_unbounded(bl, bh)
    else:
        inf_in = None
    if op == "add":
        return al + bl, ah + bh, either_flag(nan, inf_in)
    if op == "sub":
        return al - bh, ah - bl, either_flag(nan, inf_in)
    if op == "mul":
        lo, hi = interval_mul(al, ah, bl, bh)
        return lo, hi, either_flag(nan, inf_in)
    if op == "min":
        return np.minimum(al, bl), np.minimum(ah, bh), nan
    if op == "max":
        return np.maximum(al, bl), np.maximum(ah, bh), nan
    if op in ("r_union", "r_intersection"):
        alpha = ins.value
        if not -1.0 < alpha <= 1.0:  # outside the monotone family: know nothing
            shape = np.broadcast(al, bl).shape
            return np.full(shape, -INF), np.full(shape, INF), None
        lo, hi = interval_r_func(op == "r_union", alpha, al, ah, bl, bh)
        return lo, hi, either_flag(nan, inf_in)
    if op == "ndiv":
        tl, th, tn = slots[args[2]]
        lo, hi, dn = interval_ndiv(al, ah, bl, bh, tl, th, ins.value)
        return lo, hi, any_nan(nan, dn, tn)
    if op == "div":
        lo, hi, dn = interval_div(al, ah, bl, bh)
    elif op == "pow":
        lo, hi, dn = interval_pow(al, ah, bl, bh, expo[i])
    elif op == "mod":
        lo, hi, dn = interval_mod(al, ah, bl, bh)
    elif op == "atan2":
        lo, hi, dn = interval_atan2(al, ah, bl, bh)
    else:
        raise ValueError(f"unknown opcode {op!r}")
    return lo, hi, any_nan(nan, dn, inf_in)


def _extern_bounds(bounds: Callable[..., tuple[float, float]],
                   args: list[Interval]) -> tuple[Arr, Arr]:
    """An extern's ``bounds`` over every box: vectorised if it accepts arrays, else per box."""
    shape = np.broadcast(*(np.asarray(a[0]) for a in args),
                         *(np.asarray(a[1]) for a in args)).shape
    cols = [np.broadcast_to(np.asarray(v, dtype=np.float64), shape).reshape(-1)
            for a in args for v in a[:2]]
    n = cols[0].size
    pairs = [(cols[2 * j], cols[2 * j + 1]) for j in range(len(args))]
    try:
        vlo, vhi = bounds(*pairs)
        lo = np.broadcast_to(np.asarray(vlo, dtype=np.float64), (n,))
        hi = np.broadcast_to(np.asarray(vhi, dtype=np.float64), (n,))
    except (TypeError, ValueError):
        # Bounds written for scalars: opaque Python code, one call per box.
        lo, hi = np.empty(n), np.empty(n)
        for k in range(n):
            lo[k], hi[k] = bounds(*[(p[0][k], p[1][k]) for p in pairs])
    return lo.reshape(shape), hi.reshape(shape)
