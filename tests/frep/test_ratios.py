"""Divisions bounded by their form: which are marked, same values, tighter sound bounds."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frep
from frep import gallery, jit
from frep.escher.day_and_night import NORMALISATION, _bird_and_square
from frep.eval_array import evaluate_xyz
from frep.eval_interval import evaluate_interval
from frep.expr import BinOp, Expr, RFunc, RKind, UnOp, X, Y, Z, binary, unary
from frep.gradient import gradient
from frep.operations import morph, normalize
from frep.tape import Instr, Tape, compile_expr
from tests.frep.test_eval_interval import _check_contains


@pytest.fixture(autouse=True, scope="module", params=[
    "numpy", pytest.param("numba", marks=pytest.mark.skipif(not jit.AVAILABLE,
                                                            reason="numba is not installed"))])
def backend(request: pytest.FixtureRequest) -> Iterator[str]:
    with jit.use(request.param == "numba"):
        yield request.param


def sq(e: Expr) -> Expr:
    return unary(UnOp.SQUARE, e)


def root(e: Expr) -> Expr:
    return unary(UnOp.SQRT, e)


def plain(tape: Tape) -> Tape:
    """The same program with every ``ndiv`` back to a plain division."""
    return Tape(tuple(Instr("div", i.args[:2]) if i.op == "ndiv" else i for i in tape.instrs))


def ndivs(expr: Expr) -> list[tuple[float, bool]]:
    """(L, whether the rest of the sum is known) of each marked division."""
    return [(abs(i.value), i.value > 0) for i in compile_expr(expr).instrs if i.op == "ndiv"]


@pytest.mark.parametrize(("expr", "want"), [
    (X / root(sq(X / 4.0) + (sq(Y) + sq(Z))), [(4.0, True)]),
    (X / root(sq(X * 0.5) + sq(Y)), [(2.0, True)]),
    (X / root(sq(Y) + sq(X)), [(1.0, True)]),
    (X / root((sq(X / 3.0) + sq(Y)) + sq(Z)), [(3.0, False)]),  # the rest is two slots
    (X / root(sq(X) + unary(UnOp.ABS, Y) + 2.0), [(1.0, False)]),
    (X / root(sq(X)), [(1.0, False)]),
    (X / root(sq(Y) + sq(Z)), []),  # no square of the numerator
    (X / root(sq(X) + Y), []),  # a term of unknown sign
    (X / root(sq(X) - sq(Y)), []),  # a difference
    ((X + 1.0) / root(sq(X) + sq(Y)), []),  # another numerator
    (X / (sq(X) + sq(Y)), []),  # no root
])
def test_marked_forms(expr: Expr, want: list[tuple[float, bool]]) -> None:
    assert ndivs(expr) == want


def test_normalize_and_r0_derivative_are_marked() -> None:
    s = frep.sphere(5.0) | frep.sphere(3.0, (4.0, 0.0, 0.0))
    assert ndivs(normalize(s, 8.0).field)[-1] == (8.0, True)
    # R0's derivative (1 + a / sqrt(a^2 + b^2)) has one per argument and axis.
    assert len(ndivs(gradient(RFunc(RKind.UNION, X - Y * Y, 0.5 - X - Z))[0])) == 2


def test_values_are_those_of_the_plain_division() -> None:
    bird, square = _bird_and_square()
    tape = compile_expr(morph(bird, square, 0.4, normalized=True, scale=NORMALISATION).field)
    assert sum(i.op == "ndiv" for i in tape.instrs) > 50
    rng = np.random.default_rng(7)
    x, y = rng.uniform(-24.0, 24.0, (2, 20_000))
    z = np.full(x.size, 1.0)
    a, b = evaluate_xyz(tape, x, y, z), evaluate_xyz(plain(tape), x, y, z)
    assert np.array_equal(a, b, equal_nan=True)  # bit for bit


def _boxes(seed: int, n: int, half: float, size: float) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    x0, y0 = rng.uniform(-half, half, (2, n))
    return x0, x0 + size, y0, y0 + size, np.full(n, 1.0), np.full(n, 1.05)


@pytest.mark.parametrize("size", [0.05, 0.1, 0.5])
def test_bounds_are_inside_the_plain_ones_and_leave_fewer_open(size: float) -> None:
    bird, square = _bird_and_square()
    tape = compile_expr(morph(bird, square, 0.5, normalized=True, scale=NORMALISATION).field)
    boxes = _boxes(3, 4000, 24.0, size)
    lo, hi = evaluate_interval(tape, *boxes)
    plo, phi = evaluate_interval(plain(tape), *boxes)
    assert np.all(lo >= plo) and np.all(hi <= phi)
    open_, plain_open = (lo < 0) & (hi >= 0), (plo < 0) & (phi >= 0)
    assert open_.sum() < 0.8 * plain_open.sum()
    # The normalised bird is within +-L, as the formula says, wherever its gradient's
    # bounds are numbers (where they are not, as at a corner, it may be NaN).
    n_lo, n_hi = evaluate_interval(compile_expr(normalize(bird, NORMALISATION).field), *boxes)
    known = np.isfinite(n_hi)
    assert known.mean() > 0.99
    assert np.all(n_hi[known] <= NORMALISATION * (1 + 1e-9))


def test_underflow_beyond_the_bound_is_nan_and_not_proven_inside() -> None:
    # (1e-170)^2 underflows to 0: the quotient would be inf, far beyond its bound 1.
    expr = (X * 1e-170) / root(sq(X * 1e-170) + sq(Y))
    tape = compile_expr(expr)
    v = evaluate_xyz(tape, np.array([1.0, 1.0]), np.array([0.0, 1e-150]), np.zeros(2))
    assert np.isnan(v[0])
    assert np.isfinite(v[1]) and abs(v[1]) <= 1.0  # with y = 1e-150 it is the formula's
    lo, hi = evaluate_interval(tape, 0.5, 1.5, -1.0, 1.0, 0.0, 0.0)
    assert float(lo) <= -1.0  # a point may be NaN: never proven inside
    assert np.isinf(evaluate_xyz(plain(tape), np.array([1.0]), np.array([0.0]), np.zeros(1))[0])


@pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed")
@pytest.mark.parametrize("sign_mode", [False, True])
def test_compiled_tile_tree_gives_the_dense_signs(sign_mode: bool) -> None:
    from frep.jit.render import render_signs
    from frep.jit.ssa import encode_ssa

    tape = gallery.get("day-and-night-solid").build().tape
    assert sum(i.op == "ndiv" for i in tape.instrs) > 50
    i0, j0, n, pitch, z = -230, -230, 460, 0.1, 10.0
    img = render_signs(encode_ssa(tape), i0, j0, n, n, pitch, z, sign_mode)
    gx, gy = np.meshgrid((i0 + np.arange(n)) * pitch, (j0 + np.arange(n)) * pitch)
    want = evaluate_xyz(tape, gx.ravel(), gy.ravel(), np.full(gx.size, z)).reshape(n, n) >= 0
    assert want.sum() > 10_000
    assert np.array_equal(img, want)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), scale=st.sampled_from([0.05, 0.7, 5.0]))
def test_random_bounded_ratios_contain_dense_samples(seed: int, scale: float) -> None:
    # a / sqrt((a / L)^2 + rest) over random a (any sign, poles, NaN) and rest (squares,
    # abs, roots of random terms, sometimes one slot, sometimes several).
    rng = np.random.default_rng(seed)
    pool: list[Expr] = [X, Y, Z, X * 1.7 - 0.3, Y + Z, X * Y]
    for _ in range(6):
        a, b = pool[rng.integers(len(pool))], pool[rng.integers(len(pool))]
        op = [BinOp.ADD, BinOp.SUB, BinOp.MUL, BinOp.DIV, BinOp.MIN][rng.integers(5)]
        pool.append(binary(op, a, b))
    a = pool[rng.integers(len(pool))]
    lscale = float(rng.choice([1.0, 0.3, 8.0]))
    q = sq(a) if lscale == 1.0 else sq(a / lscale)
    kinds = [UnOp.SQUARE, UnOp.ABS, UnOp.SQRT]
    terms = [unary(kinds[rng.integers(3)], pool[rng.integers(len(pool))])
             for _ in range(int(rng.integers(0, 3)))]
    if terms and rng.integers(2):
        rest = terms[0]
        for t in terms[1:]:
            rest = rest + t
        den = q + rest
    else:
        den = q
        for t in terms:
            den = den + t
    expr = a / root(den)
    assert ndivs(expr)
    _check_contains(expr, seed, scale)
