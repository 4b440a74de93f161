"""Compiled evaluators: equal to the numpy ones on every tape they run; which tapes they run.

Tapes with ``extern`` nodes (Python callables) are never compiled: they go to the
numpy evaluators whatever the switch says. Comparing the two back ends on such a
tape would compare numpy with itself, so these tests check the routing instead,
and compare back ends only where a spy has seen the compiled kernels run.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Iterator

import numpy as np
import pytest

import frep
from frep import jit
from frep.eval_array import evaluate_xyz
from frep.eval_interval import evaluate_interval, prepare
from frep.expr import BinOp, X, Y, Z, binary
from frep.jit.encode import encode
from frep.tape import Tape, compile_expr
from tests.helpers.nodes import COMPILED, EXTERNS, NODES, random_boxes

needs_numba = pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed")
# numpy's vectorised libm (SVML) and the C library round transcendental functions
# differently by an ulp or two; everything else is bit for bit.
RTOL, ATOL = 1e-12, 1e-12

#: What the compiled kernels did, one entry per call: (kernel, ran); ``ran`` is
#: false when they declined the tape (it holds externs).
Calls = list[tuple[str, bool]]


@pytest.fixture
def kernels(monkeypatch: pytest.MonkeyPatch) -> Iterator[Calls]:
    """Record every call of :func:`jit.evaluate_points` and :func:`jit.evaluate_boxes`."""
    calls: Calls = []

    def spy(name: str) -> Callable[..., object]:
        real = getattr(jit, name)

        def call(*args: object) -> object:
            out = real(*args)
            calls.append((name, out is not None))
            return out
        return call

    for name in ("evaluate_points", "evaluate_boxes"):
        monkeypatch.setattr(jit, name, spy(name))
    yield calls


def _both(kernels: Calls, run: Callable[[], object]) -> tuple[object, object]:
    """``run()`` on the compiled kernels, then on numpy; fails unless the kernels ran."""
    kernels.clear()
    with jit.use(True):
        fast = run()
    assert kernels and all(ran for _, ran in kernels), kernels
    kernels.clear()
    with jit.use(False):
        ref = run()
    assert not kernels  # the switch off: numpy only
    return fast, ref


def _points(seed: int, n: int, scale: float) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-scale, scale, size=(3, n))
    pts[:, : n // 8] = np.round(pts[:, : n // 8], 1)  # exact ties, zeros and integers
    return pts[0], pts[1], pts[2]


def _same(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    assert np.array_equal(np.isnan(a), np.isnan(b))
    assert np.allclose(a, b, rtol=RTOL, atol=ATOL, equal_nan=True)


@pytest.mark.parametrize("name", sorted(NODES))
def test_compiled_exactly_when_free_of_externs(name: str) -> None:
    """The routing decision: every tape is encoded for the kernels but those with externs."""
    tape = compile_expr(NODES[name])
    assert (encode(tape) is None) == (name in EXTERNS)
    assert (encode(compile_expr(NODES[name] * 2.0 + Y)) is None) == (name in EXTERNS)


@needs_numba
@pytest.mark.parametrize("name", sorted(COMPILED))
@pytest.mark.parametrize("seed", [0, 1])
def test_dense_equals_numpy(kernels: Calls, name: str, seed: int) -> None:
    tape = compile_expr(COMPILED[name])
    x, y, z = _points(seed, 3001, 3.0)  # not a multiple of the block
    fast, ref = _both(kernels, lambda: evaluate_xyz(tape, x, y, z))
    _same(fast, ref)


@needs_numba
@pytest.mark.parametrize("name", sorted(COMPILED))
@pytest.mark.parametrize("scale", [0.05, 0.7, 30.0])
def test_interval_equals_numpy(kernels: Calls, name: str, scale: float) -> None:
    prog = prepare(compile_expr(COMPILED[name]))
    boxes = random_boxes(7, 700, scale)
    (lo, hi), (rlo, rhi) = _both(kernels, lambda: evaluate_interval(prog, *boxes))
    _same(lo, rlo)
    _same(hi, rhi)


@needs_numba
def test_large_program_reuses_registers(kernels: Calls) -> None:
    rng = np.random.default_rng(5)
    s = frep.sphere(1.0)
    for _ in range(150):
        s = s | frep.ellipsoid(rng.uniform(0.5, 2, 3), rng.uniform(-8, 8, 3))
    prog = encode(s.tape)
    assert prog is not None and prog.nregs - prog.const_reg.size < 20 < len(s.tape)
    x, y, z = _points(3, 5000, 9.0)
    fast, ref = _both(kernels, lambda: (evaluate_xyz(s.tape, x, y, z),
                                        *evaluate_interval(s.tape, x, x + 0.5, y, y + 0.5, z, z)))
    for a, b in zip(fast, ref, strict=True):
        _same(a, b)


@needs_numba
@pytest.mark.parametrize("n", [0, 1, 511, 512, 513])
def test_shapes_and_block_edges(kernels: Calls, n: int) -> None:
    tape = (frep.sphere(2.0) - frep.box((1, 1, 1))).tape
    x, y, z = _points(n, n, 3.0)
    fast, ref = _both(kernels, lambda: (evaluate_xyz(tape, x, y, z),
                                        *evaluate_interval(tape, x, x, y, y, 0.5, 0.5)))
    for a, b in zip(fast, ref, strict=True):
        _same(a, b)
    (slo, shi), (rslo, rshi) = _both(
        kernels, lambda: evaluate_interval(tape, 0.1, 0.2, 0.1, 0.2, 0.0, 0.0))
    assert slo.shape == rslo.shape == () and slo == rslo and shi == rshi


@needs_numba
@pytest.mark.parametrize("expr", [X, binary(BinOp.ADD, 2.0, 3.0), binary(BinOp.POW, 2.0, 3.0),
                                  X * 0.0 + Z], ids=["x", "2+3", "2^3", "0x+z"])
def test_constant_and_variable_outputs(kernels: Calls, expr) -> None:
    tape = compile_expr(expr)
    x, y, z = _points(1, 100, 2.0)
    fast, ref = _both(kernels, lambda: evaluate_xyz(tape, x, y, z))
    _same(fast, ref)


def _extern(name: str):
    node = EXTERNS[name]
    return node, compile_expr(node)


@pytest.mark.parametrize("name", sorted(EXTERNS))
def test_extern_tapes_run_on_numpy_with_the_switch_on(kernels: Calls, name: str) -> None:
    """With the kernels on, an extern tape is offered to them, declined, and evaluated by
    numpy: the values are the callable's own."""
    node, tape = _extern(name)
    x, y, z = _points(2, 50, 1.0)
    with jit.use(jit.AVAILABLE):
        v = evaluate_xyz(tape, x, y, z)
    assert kernels == ([("evaluate_points", False)] if jit.AVAILABLE else [])
    assert np.array_equal(v, node.fn(x, y, z))


@pytest.mark.parametrize("name", sorted(EXTERNS))
def test_extern_bounds_come_from_the_callable(kernels: Calls, name: str) -> None:
    """Intervals over an extern tape are its own ``bounds`` (none: unbounded), and hold
    its samples."""
    node, tape = _extern(name)
    xl, xh, yl, yh, zl, zh = random_boxes(7, 200, 0.7)
    with jit.use(jit.AVAILABLE):
        lo, hi = evaluate_interval(tape, xl, xh, yl, yh, zl, zh)
    assert kernels == ([("evaluate_boxes", False)] if jit.AVAILABLE else [])
    if node.bounds is None:
        assert np.all(lo == -np.inf) and np.all(hi == np.inf)
    else:
        want = np.array([node.bounds((a, b), (c, d), (e, f))
                         for a, b, c, d, e, f in zip(xl, xh, yl, yh, zl, zh, strict=True)])
        assert np.array_equal(lo, want[:, 0]) and np.array_equal(hi, want[:, 1])
    for t in (0.0, 0.3, 1.0):
        v = node.fn(xl + t * (xh - xl), yl + t * (yh - yl), zl + t * (zh - zl))
        assert np.all(lo <= v) and np.all(v <= hi)


def test_an_extern_anywhere_keeps_the_whole_tape_on_numpy(kernels: Calls) -> None:
    node, _ = _extern("extern_bounded")
    tape: Tape = compile_expr(X * X + node * Y - Z)
    assert encode(tape) is None
    x, y, z = _points(4, 64, 1.0)
    with jit.use(jit.AVAILABLE):
        v = evaluate_xyz(tape, x, y, z)
        lo, hi = evaluate_interval(tape, x, x + 0.1, y, y, z, z)
    assert all(not ran for _, ran in kernels)
    assert v == pytest.approx(x * x + np.sinh(x) * y - z, abs=1e-12)
    assert np.all(lo <= v) and np.all(v <= hi + 1e-12)


def test_use_without_numba_is_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(jit, "AVAILABLE", False)
    with pytest.raises(RuntimeError, match="numba"):
        with jit.use(True):
            pass
    with jit.use(False):
        assert not jit.enabled()


@pytest.mark.parametrize("value, expected", [("0", False), ("1", jit.AVAILABLE)])
def test_environment_switch(value: str, expected: bool) -> None:
    env = dict(os.environ, FREPSLICE_JIT=value)
    out = subprocess.run([sys.executable, "-c", "import frep.jit as j; print(j.enabled())"],
                         env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(expected)


_TINY, _BIG = np.finfo(np.float64).tiny, np.finfo(np.float64).max


@needs_numba
@pytest.mark.parametrize("v", [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, -5e-324, 1.0, -1.0,
                               2.0, -2.0, 0.1, -3.7e-310, _TINY, -_TINY, _BIG, -_BIG])
def test_outward_rounding_is_nextafter_bit_for_bit(v: float) -> None:
    from frep.jit.interval import next_down, next_up

    with np.errstate(over="ignore"):  # the float after the largest is inf
        pairs = ((next_down(v), np.nextafter(v, -np.inf)), (next_up(v), np.nextafter(v, np.inf)))
    for got, want in pairs:
        assert np.asarray(got).tobytes() == np.asarray(want).tobytes()
