"""Compiled evaluators (numba), used when numba is installed and ``FREPSLICE_JIT`` is not 0.

One interpreter of the flat program is compiled per machine and cached on disk,
so no model pays a compile. Tapes holding ``extern`` instructions (Python
callables) stay on the numpy evaluators, as do all tapes without numba.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from frep.tape import Tape

__all__ = ["AVAILABLE", "enabled", "evaluate_boxes", "evaluate_points", "use"]

#: Whether numba is installed.
AVAILABLE = importlib.util.find_spec("numba") is not None
_state = {"on": AVAILABLE and os.environ.get("FREPSLICE_JIT", "1").strip() != "0"}


def enabled() -> bool:
    """Whether the evaluators use the compiled kernels."""
    return _state["on"]


@contextmanager
def use(flag: bool) -> Iterator[None]:
    """Run the enclosed code with the compiled kernels on (``True``) or off.

    Raises
    ------
    RuntimeError
        If ``flag`` is true and numba is not installed.
    """
    if flag and not AVAILABLE:
        raise RuntimeError("numba is not installed: pip install 'frepslice[fast]'")
    old = _state["on"]
    _state["on"] = bool(flag)
    try:
        yield
    finally:
        _state["on"] = old


def evaluate_points(tape: Tape, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray | None:
    """Field at points; three contiguous (n,) float64 arrays. None if ``tape`` has externs."""
    from frep.jit.encode import encode

    prog = encode(tape)
    if prog is None:
        return None
    from frep.jit.dense import run_dense

    out = np.empty(x.shape[0])
    run_dense(prog.code, prog.value, prog.const_reg, prog.const_val, prog.nregs, prog.out,
              x, y, z, out)
    return out


def evaluate_boxes(tape: Tape, box: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Bounds over boxes ``box`` (6, n) float64 rows xlo, xhi, ylo, yhi, zlo, zhi.

    Returns (lo, hi), each (n,), by the rules of :mod:`frep.eval_interval`; None
    if ``tape`` has externs.
    """
    from frep.jit.encode import encode

    prog = encode(tape)
    if prog is None:
        return None
    from frep.jit.interval import run_interval

    n = box.shape[1]
    lo, hi = np.empty(n), np.empty(n)
    run_interval(prog.code, prog.value, prog.const_reg, prog.const_val, prog.nregs, prog.out,
                 box, lo, hi)
    return lo, hi
