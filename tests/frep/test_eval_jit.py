"""Compiled evaluators: equal to the numpy ones for every opcode, fallbacks and switches."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import frep
from frep import jit
from frep.eval_array import evaluate_xyz
from frep.eval_interval import evaluate_interval, prepare
from frep.expr import X, Y, Z, binary, BinOp
from frep.tape import compile_expr
from tests.helpers.nodes import NODES, random_boxes

needs_numba = pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed")
# numpy's vectorised libm (SVML) and the C library round transcendental functions
# differently by an ulp or two; everything else is bit for bit.
RTOL, ATOL = 1e-12, 1e-12


def _points(seed: int, n: int, scale: float) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-scale, scale, size=(3, n))
    pts[:, : n // 8] = np.round(pts[:, : n // 8], 1)  # exact ties, zeros and integers
    return pts[0], pts[1], pts[2]


def _same(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    assert np.array_equal(np.isnan(a), np.isnan(b))
    assert np.allclose(a, b, rtol=RTOL, atol=ATOL, equal_nan=True)


@needs_numba
@pytest.mark.parametrize("name", sorted(NODES))
@pytest.mark.parametrize("seed", [0, 1])
def test_dense_equals_numpy(name: str, seed: int) -> None:
    tape = compile_expr(NODES[name])
    x, y, z = _points(seed, 3001, 3.0)  # not a multiple of the block
    with jit.use(True):
        fast = evaluate_xyz(tape, x, y, z)
    with jit.use(False):
        ref = evaluate_xyz(tape, x, y, z)
    _same(fast, ref)


@needs_numba
@pytest.mark.parametrize("name", sorted(NODES))
@pytest.mark.parametrize("scale", [0.05, 0.7, 30.0])
def test_interval_equals_numpy(name: str, scale: float) -> None:
    prog = prepare(compile_expr(NODES[name]))
    boxes = random_boxes(7, 700, scale)
    with jit.use(True):
        lo, hi = evaluate_interval(prog, *boxes)
    with jit.use(False):
        rlo, rhi = evaluate_interval(prog, *boxes)
    _same(lo, rlo)
    _same(hi, rhi)


@needs_numba
def test_large_program_reuses_registers() -> None:
    rng = np.random.default_rng(5)
    s = frep.sphere(1.0)
    for _ in range(150):
        s = s | frep.ellipsoid(rng.uniform(0.5, 2, 3), rng.uniform(-8, 8, 3))
    from frep.jit.encode import encode

    prog = encode(s.tape)
    assert prog is not None and prog.nregs - prog.const_reg.size < 20 < len(s.tape)
    x, y, z = _points(3, 5000, 9.0)
    with jit.use(True):
        fast = evaluate_xyz(s.tape, x, y, z)
        lo, hi = evaluate_interval(s.tape, x, x + 0.5, y, y + 0.5, z, z)
    with jit.use(False):
        ref = evaluate_xyz(s.tape, x, y, z)
        rlo, rhi = evaluate_interval(s.tape, x, x + 0.5, y, y + 0.5, z, z)
    _same(fast, ref)
    _same(lo, rlo)
    _same(hi, rhi)


@needs_numba
@pytest.mark.parametrize("n", [0, 1, 511, 512, 513])
def test_shapes_and_block_edges(n: int) -> None:
    tape = (frep.sphere(2.0) - frep.box((1, 1, 1))).tape
    x, y, z = _points(n, n, 3.0)
    with jit.use(True):
        fast = evaluate_xyz(tape, x, y, z)
        lo, hi = evaluate_interval(tape, x, x, y, y, 0.5, 0.5)
        slo, shi = evaluate_interval(tape, 0.1, 0.2, 0.1, 0.2, 0.0, 0.0)
    with jit.use(False):
        ref = evaluate_xyz(tape, x, y, z)
        rlo, rhi = evaluate_interval(tape, x, x, y, y, 0.5, 0.5)
        rslo, rshi = evaluate_interval(tape, 0.1, 0.2, 0.1, 0.2, 0.0, 0.0)
    _same(fast, ref)
    _same(lo, rlo)
    _same(hi, rhi)
    assert slo.shape == rslo.shape == () and slo == rslo and shi == rshi


@needs_numba
def test_constant_and_variable_outputs() -> None:
    for expr in (X, binary(BinOp.ADD, 2.0, 3.0), binary(BinOp.POW, 2.0, 3.0), X * 0.0 + Z):
        tape = compile_expr(expr)
        x, y, z = _points(1, 100, 2.0)
        with jit.use(True):
            fast = evaluate_xyz(tape, x, y, z)
        with jit.use(False):
            ref = evaluate_xyz(tape, x, y, z)
        _same(fast, ref)


def test_extern_tapes_fall_back_to_numpy() -> None:
    tape = compile_expr(NODES["extern_bounded"] + Y)
    from frep.jit.encode import encode

    assert encode(tape) is None
    x, y, z = _points(2, 50, 1.0)
    with jit.use(jit.AVAILABLE):
        v = evaluate_xyz(tape, x, y, z)
        lo, hi = evaluate_interval(tape, x, x + 0.1, y, y, z, z)
    assert np.allclose(v, np.sinh(x) + y)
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
