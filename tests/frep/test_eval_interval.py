"""Interval evaluator: bounds contain every dense sample, for every opcode."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frep
from frep import jit
from frep.eval_array import evaluate_xyz
from frep.eval_interval import evaluate_interval, interval_sign
from frep.expr import X, Y, Z, BinOp, Expr, RFunc, RKind, Select, UnOp, binary, unary
from frep.tape import compile_expr
from tests.helpers.nodes import NODES, random_boxes


@pytest.fixture(autouse=True, scope="module", params=[
    "numpy", pytest.param("numba", marks=pytest.mark.skipif(not jit.AVAILABLE,
                                                            reason="numba is not installed"))])
def backend(request: pytest.FixtureRequest) -> Iterator[str]:
    """Every test runs on the numpy evaluators and, when installed, on the compiled ones."""
    with jit.use(request.param == "numba"):
        yield request.param


U = UnOp
B = BinOp


def _check_contains(expr: Expr, seed: int, scale: float) -> None:
    tape = compile_expr(expr)
    n, m = 24, 40
    xl, xh, yl, yh, zl, zh = random_boxes(seed, n, scale)
    lo, hi = evaluate_interval(tape, xl, xh, yl, yh, zl, zh)
    assert lo.shape == hi.shape == (n,)
    rng = np.random.default_rng(seed + 1)
    t = rng.uniform(0, 1, size=(3, n, m))
    t[:, :, :8] = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)]).T[:, None, :]
    px = np.minimum(xl[:, None] + t[0] * (xh - xl)[:, None], xh[:, None])
    py = np.minimum(yl[:, None] + t[1] * (yh - yl)[:, None], yh[:, None])
    pz = np.minimum(zl[:, None] + t[2] * (zh - zl)[:, None], zh[:, None])
    v = evaluate_xyz(tape, px.ravel(), py.ravel(), pz.ravel()).reshape(n, m)
    fin = np.isfinite(v)
    assert np.all((lo[:, None] <= v) | ~fin), f"lower bound violated for {expr}"
    assert np.all((v <= hi[:, None]) | ~fin), f"upper bound violated for {expr}"
    # Non-finite samples read as outside: such a box must not be proven inside.
    assert np.all(fin | (lo[:, None] <= -1.0))


@pytest.mark.parametrize("name", sorted(NODES))
@settings(max_examples=12, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), scale=st.sampled_from([0.05, 0.7, 4.0, 30.0]))
def test_bounds_contain_dense_samples(name: str, seed: int, scale: float) -> None:
    _check_contains(NODES[name], seed, scale)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), depth=st.integers(1, 4), scale=st.sampled_from([0.1, 1.0, 5.0]))
def test_random_compositions_contain_dense_samples(seed: int, depth: int, scale: float) -> None:
    rng = np.random.default_rng(seed)
    leaves: list[Expr] = [X, Y, Z, X * 1.7 - 0.3, Y + Z]
    pool = list(leaves)
    ops_u = [u for u in UnOp]
    ops_b = [b for b in BinOp]
    for _ in range(depth * 3):
        k = rng.integers(4)
        a = pool[rng.integers(len(pool))]
        b = pool[rng.integers(len(pool))]
        if k == 0:
            e = unary(ops_u[rng.integers(len(ops_u))], a)
        elif k == 1:
            e = binary(ops_b[rng.integers(len(ops_b))], a, b)
        elif k == 2:
            e = RFunc(RKind.UNION if rng.integers(2) else RKind.INTERSECTION, a, b,
                      float(rng.choice([0.0, 1.0, 0.3])))
        else:
            e = Select(binary(B.LT, a, b), a, b)
        pool.append(e)
    _check_contains(pool[-1], seed, scale)


def test_r0_monotone_rule_is_tight() -> None:
    # Over a box where both arguments are negative, the R0 union is proven outside;
    # naive interval arithmetic on a + b + sqrt(a^2 + b^2) cannot prove it.
    s = frep.sphere(1.0, (-3, 0, 0)) | frep.sphere(1.0, (3, 0, 0))
    sign = interval_sign(s.tape, np.array([-0.5]), np.array([0.5]), -0.5, 0.5, 0.0, 0.0)
    assert sign.tolist() == [-1]
    lo, hi = evaluate_interval(s.tape, -3.1, -2.9, -0.1, 0.1, 0.0, 0.0)
    assert lo[()] > 0 if np.ndim(lo) == 0 else lo[0] > 0


def test_decided_signs() -> None:
    tape = frep.sphere(10.0).tape
    sign = interval_sign(tape, np.array([-1.0, 20.0, 9.0]), np.array([1.0, 21.0, 11.0]),
                         -1.0, 1.0, 0.0, 0.0)
    assert sign.tolist() == [1, -1, 0]


def test_division_by_interval_holding_zero_is_unbounded() -> None:
    tape = compile_expr(1.0 / X)
    lo, hi = evaluate_interval(tape, np.array([-1.0, 1.0]), np.array([1.0, 2.0]), 0, 0, 0, 0)
    assert lo[0] == -math.inf and hi[0] == math.inf
    assert lo[1] == pytest.approx(0.5) and hi[1] == pytest.approx(1.0)


def test_periodic_bounds_are_tight_on_small_boxes() -> None:
    tape = compile_expr(unary(U.COS, X))
    lo, hi = evaluate_interval(tape, np.array([0.1, 3.0]), np.array([0.2, 3.3]), 0, 0, 0, 0)
    assert lo[0] == pytest.approx(math.cos(0.2)) and hi[0] == pytest.approx(math.cos(0.1))
    assert lo[1] == -1.0 and hi[1] == pytest.approx(max(math.cos(3.0), math.cos(3.3)))
