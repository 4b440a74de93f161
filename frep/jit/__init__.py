"""Compiled evaluators (numba), used when numba is installed and ``FREPSLICE_JIT`` is not 0.

One interpreter of the flat program is compiled per machine and cached on disk,
so no model pays a compile. Tapes holding ``extern`` instructions (Python
callables) stay on the numpy evaluators, as do all tapes without numba, and
tapes shorter than :data:`MIN_LENGTH` unless the kernels are forced
(``FREPSLICE_JIT=1`` or :func:`use`).
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from frep.tape import Tape

__all__ = ["AVAILABLE", "MIN_LENGTH", "applies", "enabled", "evaluate_boxes",
           "evaluate_boxes_choices", "evaluate_points", "needs_compiling", "prepare", "use"]

#: Whether numba is installed.
AVAILABLE = importlib.util.find_spec("numba") is not None
#: Programs shorter than this stay on numpy unless the kernels are forced: numpy's cost per
#: operation is small on them, and loading numba (its import, its registries, which import
#: scipy, and the cached kernels: 0.5-1 s) costs more than the kernels save. Sampling the
#: sphere (10 instructions) takes 0.05 s either way; reptile-relief (775) 1.1 s against 0.4 s.
MIN_LENGTH = 64
_SWITCH = os.environ.get("FREPSLICE_JIT", "").strip()
_state = {"on": AVAILABLE and _SWITCH != "0", "min_length": 0 if _SWITCH == "1" else MIN_LENGTH}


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
    old = dict(_state)
    _state["on"] = bool(flag)
    _state["min_length"] = 0  # on means every tape the kernels can run
    try:
        yield
    finally:
        _state.update(old)


def applies(tape: Tape) -> bool:
    """Whether the kernels evaluate ``tape``: on, long enough (or forced), and no externs."""
    if not _state["on"] or tape.dispatch_length < _state["min_length"]:
        return False
    from frep.jit.encode import encode

    return encode(tape) is not None


def needs_compiling(tape: Tape) -> bool:
    """Whether evaluating ``tape`` now would first compile the kernels: they apply to it
    and numba's disk cache holds no fresh copy for this machine (the first use after
    installing; about 30 s). Imports numba when the kernels apply."""
    if not applies(tape):
        return False
    return not all(_cached(kernel) for kernel in _kernels())


def _kernels() -> tuple[object, ...]:
    """The compiled entry points: the dense and interval interpreters, and the tile tree
    over a plane (:mod:`frep.jit.render`) that contours and sign images use."""
    from frep.jit import render
    from frep.jit.dense import run_dense
    from frep.jit.interval import run_interval

    return (run_dense, run_interval, render._tile, render._cells, render._probe)


def _cached(kernel: object) -> bool:
    """Whether numba's cache index of ``kernel`` is fresh and holds this machine's code."""
    try:
        index = kernel._cache._cache_file._load_index()  # type: ignore[attr-defined]
        magic = kernel.targetctx.codegen().magic_tuple()  # type: ignore[attr-defined]
    except (AttributeError, OSError, ValueError, EOFError):  # numba's internals moved
        return False
    return any(key[1] == magic for key in index)


def prepare() -> None:
    """Compile the kernels now (or load them from numba's cache), as a first evaluation
    would: for installers and images, so no user waits for it. Needs numba."""
    from frep.jit import render
    from frep.jit.ssa import encode_ssa
    from frep.primitives import sphere

    tape = sphere(1.0).tape
    with use(True):
        pts = np.zeros(1)
        evaluate_points(tape, pts, pts, pts)
        evaluate_boxes(tape, np.array([[-1.0], [1.0]] * 3).reshape(6, 1))
        # The tile tree, each entry point with the argument types the sampler gives it.
        prog = encode_ssa(tape)
        assert prog is not None
        plane = (-30, -30, 61, 61, 0.05, 0.0)
        for sign_mode in (False, True):
            render.any_inside(prog, *plane, sign_mode, 1e-9)
            render.render_signs(prog, *plane, sign_mode, near=1e-9)
            render.shortening_gain(prog, *plane, 8, 4, sign_mode=sign_mode)
        render.sample_cells(prog, *plane, 8, 4)
        render.sample_cells(prog, *plane, 8, 4, sign_mode=True, nears=np.full((1, 1), 1e-9),
                            block=64)


def evaluate_points(tape: Tape, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray | None:
    """Field at points; three contiguous (n,) float64 arrays. None if ``tape`` has externs
    or is shorter than the kernels are used for (:data:`MIN_LENGTH`)."""
    if tape.dispatch_length < _state["min_length"]:
        return None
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
    if ``tape`` has externs or is shorter than the kernels are used for.
    """
    fast = evaluate_boxes_choices(tape, box, False)
    return None if fast is None else (fast[0], fast[1])


def evaluate_boxes_choices(tape: Tape, box: np.ndarray, record: bool = True,
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`evaluate_boxes` and, with ``record``, the choice of every tape slot.

    Returns (lo, hi, choice): choice is (len(tape), n) int8, the codes of
    :mod:`frep.simplify` (0 for slots that are no choice); (0, 0) without ``record``.
    """
    if tape.dispatch_length < _state["min_length"]:
        return None
    from frep.jit.encode import encode

    prog = encode(tape)
    if prog is None:
        return None
    from frep.jit.interval import run_interval

    n = box.shape[1]
    lo, hi = np.empty(n), np.empty(n)
    rows = np.zeros((prog.code.shape[0] if record else 0, n if record else 0), dtype=np.int8)
    run_interval(prog.code, prog.value, prog.const_reg, prog.const_val, prog.nregs, prog.out,
                 box, lo, hi, rows)
    if not record:
        return lo, hi, rows
    choice = np.zeros((len(tape), n), dtype=np.int8)
    choice[prog.slot] = rows
    return lo, hi, choice
