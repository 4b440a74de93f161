"""Dense evaluator: runs a tape over arrays of points, one instruction at a time per block.

With numba installed the compiled interpreter of :mod:`frep.jit` runs instead;
this numpy path is the reference and the fallback (tapes with externs).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np

from frep import jit
from frep.ratios import RATIO_SLACK
from frep.tape import Tape

__all__ = ["BLOCK", "evaluate_tape", "evaluate_xyz"]

#: Points per block: small enough that a tape's live arrays stay in cache.
BLOCK = 16384

_Arr = np.ndarray


def bounded_ratio(a: _Arr, d: _Arr, value: float) -> _Arr:
    """An ``ndiv`` (:mod:`frep.ratios`): ``a / d``, NaN where that exceeds its bound.

    Only underflow (``|a| < 1e-150 L`` with the rest of the sum below 1e-290) can
    make it exceed ``L``: there the quotient is not the formula's and reads as
    outside, as NaN always does.
    """
    q = np.divide(a, d)
    ok = np.abs(q) <= abs(value) * RATIO_SLACK
    return q if np.all(ok) else np.where(ok, q, np.nan)


def _r_union(a: _Arr, b: _Arr, alpha: float) -> _Arr:
    if alpha == 1.0:
        return np.maximum(a, b)
    if alpha == 0.0:
        return a + b + np.sqrt(a * a + b * b)
    return (a + b + np.sqrt(np.maximum(a * a + b * b - 2 * alpha * a * b, 0.0))) / (1 + alpha)


def _r_intersection(a: _Arr, b: _Arr, alpha: float) -> _Arr:
    if alpha == 1.0:
        return np.minimum(a, b)
    if alpha == 0.0:
        return a + b - np.sqrt(a * a + b * b)
    return (a + b - np.sqrt(np.maximum(a * a + b * b - 2 * alpha * a * b, 0.0))) / (1 + alpha)


_UNARY: dict[str, Callable[[_Arr], _Arr]] = {
    "neg": np.negative,
    "abs": np.abs,
    "sqrt": np.sqrt,
    "square": np.square,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "asin": np.arcsin,
    "acos": np.arccos,
    "atan": np.arctan,
    "exp": np.exp,
    "log": np.log,
    "floor": np.floor,
    "ceil": np.ceil,
    "sign": np.sign,
    "copy": lambda a: a,
}

_BINARY: dict[str, Callable[[_Arr, _Arr], _Arr]] = {
    "add": np.add,
    "sub": np.subtract,
    "mul": np.multiply,
    "div": np.divide,
    "pow": np.power,
    "min": np.minimum,
    "max": np.maximum,
    "atan2": np.arctan2,
    "mod": np.fmod,
    "lt": lambda a, b: (a < b).astype(np.float64),
    "le": lambda a, b: (a <= b).astype(np.float64),
    "gt": lambda a, b: (a > b).astype(np.float64),
    "ge": lambda a, b: (a >= b).astype(np.float64),
    "eq": lambda a, b: (a == b).astype(np.float64),
    "ne": lambda a, b: (a != b).astype(np.float64),
}


@lru_cache(maxsize=4096)
def _last_use(tape: Tape) -> tuple[int, ...]:
    """For each slot, the index of the last instruction reading it (to free arrays early)."""
    last = list(range(len(tape.instrs)))
    for i, ins in enumerate(tape.instrs):
        for a in ins.args:
            last[a] = i
    last[tape.output] = len(tape.instrs)
    return tuple(last)


def _run_block(tape: Tape, x: _Arr, y: _Arr, z: _Arr) -> _Arr:
    n = x.shape[0]
    coords = (x, y, z)
    last = _last_use(tape)
    slots: list[_Arr | None] = [None] * len(tape.instrs)
    for i, ins in enumerate(tape.instrs):
        op, args = ins.op, ins.args
        if op == "const":
            # A numpy scalar broadcasts in every opcode at no cost per point.
            val: _Arr = np.float64(ins.value)  # type: ignore[assignment]
        elif op == "var":
            val = coords[int(ins.value)]
        elif op in _BINARY:
            val = _BINARY[op](slots[args[0]], slots[args[1]])
        elif op == "ndiv":
            val = bounded_ratio(slots[args[0]], slots[args[1]], ins.value)  # type: ignore[arg-type]
        elif op in _UNARY:
            val = _UNARY[op](slots[args[0]])
        elif op == "r_union":
            val = _r_union(slots[args[0]], slots[args[1]], ins.value)  # type: ignore[arg-type]
        elif op == "r_intersection":
            val = _r_intersection(slots[args[0]], slots[args[1]], ins.value)  # type: ignore[arg-type]
        elif op == "select":
            val = np.where(slots[args[0]] != 0, slots[args[1]], slots[args[2]])  # type: ignore[operator]
        elif op == "extern":
            assert ins.fn is not None
            val = np.asarray(ins.fn.fn(*(slots[a] for a in args)), dtype=np.float64)
        else:
            raise ValueError(f"unknown opcode {op!r}")
        slots[i] = val
        for a in args:
            if last[a] == i:
                slots[a] = None
    out = slots[tape.output]
    assert out is not None
    return np.broadcast_to(out, (n,))


def evaluate_xyz(tape: Tape, x: _Arr, y: _Arr, z: _Arr) -> _Arr:
    """Evaluate ``tape`` at points given by three (n,) coordinate arrays.

    Returns
    -------
    (n,) float64
    """
    x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
    y = np.ascontiguousarray(y, dtype=np.float64).reshape(-1)
    z = np.ascontiguousarray(z, dtype=np.float64).reshape(-1)
    if jit.enabled():
        fast = jit.evaluate_points(tape, x, y, z)
        if fast is not None:
            return fast
    n = x.shape[0]
    out = np.zeros(n, dtype=np.float64)
    with np.errstate(all="ignore"):
        for start in range(0, n, BLOCK):
            stop = min(start + BLOCK, n)
            out[start:stop] = _run_block(tape, x[start:stop], y[start:stop], z[start:stop])
    return out


def evaluate_tape(tape: Tape, points: _Arr) -> _Arr:
    """Evaluate ``tape`` at ``points``.

    Parameters
    ----------
    points : (n, 3) float
        Coordinates in millimetres.

    Returns
    -------
    (n,) float64
        Field values: >= 0 inside, < 0 outside.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {pts.shape}")
    return evaluate_xyz(tape, pts[:, 0], pts[:, 1], pts[:, 2])
