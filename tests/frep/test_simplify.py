"""Shortened programs never change a sign, and both back ends agree on them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frep import jit, simplify
from frep.eval_array import evaluate_xyz
from frep.expr import BinOp, Const, Expr, RFunc, RKind, Select, UnOp, X, Y, binary, unary
from frep.tape import compile_expr

_LEAVES = st.one_of(st.just(X), st.just(Y),
                    st.floats(-2, 2, allow_nan=False).map(lambda v: Const(round(v, 3))))


def _extend(kids: st.SearchStrategy[Expr]) -> st.SearchStrategy[Expr]:
    disc = st.tuples(kids, st.floats(0.05, 1.0)).map(
        lambda t: binary(BinOp.SUB, unary(UnOp.SQUARE, t[0]), round(t[1], 3)))
    return st.one_of(
        st.tuples(kids, kids).map(lambda t: binary(BinOp.MIN, *t)),
        st.tuples(kids, kids).map(lambda t: binary(BinOp.MAX, *t)),
        st.tuples(kids, kids).map(lambda t: binary(BinOp.ADD, *t)),
        st.tuples(kids, kids, st.sampled_from([0.0, 0.5, 1.0]), st.booleans()).map(
            lambda t: RFunc(RKind.UNION if t[3] else RKind.INTERSECTION, t[0], t[1], t[2])),
        st.tuples(kids, kids, kids).map(lambda t: Select(binary(BinOp.GT, t[0], 0.0), t[1], t[2])),
        kids.map(lambda k: unary(UnOp.NEG, k)),
        disc)


TREES = st.recursive(_LEAVES, _extend, max_leaves=24)


def _boxes(n: int = 16):
    edges = np.linspace(-2.0, 2.0, n + 1)
    xl, yl = np.meshgrid(edges[:-1], edges[:-1])
    xh, yh = np.meshgrid(edges[1:], edges[1:])
    return xl.ravel(), xh.ravel(), yl.ravel(), yh.ravel()


@settings(max_examples=60, deadline=None)
@given(TREES, st.sampled_from(["exact", "sign"]))
def test_shortened_programs_keep_every_sign(tree: Expr, mode: str) -> None:
    tape = compile_expr(tree)
    xl, xh, yl, yh = _boxes()
    lo, hi, choice = simplify.interval_choices(tape, xl, xh, yl, yh, 0.0, 0.0)
    tapes, index = simplify.group(tape, choice, mode)  # type: ignore[arg-type]
    rng = np.random.default_rng(7)
    k = np.repeat(np.arange(xl.size), 12)
    x = xl[k] + rng.random(k.size) * (xh - xl)[k]
    y = yl[k] + rng.random(k.size) * (yh - yl)[k]
    z = np.zeros(k.size)
    full = evaluate_xyz(tape, x, y, z)
    for g, t in enumerate(tapes):
        at = np.flatnonzero(index[k] == g)
        short = evaluate_xyz(t, x[at], y[at], z[at])
        if mode == "exact":
            np.testing.assert_array_equal(short, full[at])
        else:
            np.testing.assert_array_equal(np.sign(short), np.sign(full[at]))


@pytest.mark.skipif(not jit.AVAILABLE, reason="numba not installed")
@settings(max_examples=30, deadline=None)
@given(TREES)
def test_numba_and_numpy_agree_on_choices_and_programs(tree: Expr) -> None:
    tape = compile_expr(tree)
    xl, xh, yl, yh = _boxes(8)
    with jit.use(True):
        fast = simplify.interval_choices(tape, xl, xh, yl, yh, 0.0, 0.0)
        tapes, _ = simplify.group(tape, fast[2], "sign")
        pts = np.linspace(-2, 2, 41)
        px, py = np.meshgrid(pts, pts)
        on_numba = [evaluate_xyz(t, px.ravel(), py.ravel(), np.zeros(px.size)) for t in tapes]
    with jit.use(False):
        slow = simplify.interval_choices(tape, xl, xh, yl, yh, 0.0, 0.0)
        on_numpy = [evaluate_xyz(t, px.ravel(), py.ravel(), np.zeros(px.size)) for t in tapes]
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(on_numba, on_numpy, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_a_decided_min_drops_the_other_side() -> None:
    far = binary(BinOp.SUB, unary(UnOp.SQUARE, binary(BinOp.SUB, X, 10.0)), 1.0)
    tape = compile_expr(binary(BinOp.MIN, binary(BinOp.SUB, X, 0.0 + 1e-9), far))
    _, _, choice = simplify.interval_choices(tape, -1.0, 1.0, -1.0, 1.0, 0.0, 0.0)
    tapes, _ = simplify.group(tape, choice, "exact")
    assert len(tapes[0]) < len(tape)
    assert not any(i.op in ("square", "min") for i in tapes[0].instrs)


@pytest.mark.skipif(not jit.AVAILABLE, reason="numba not installed")
@settings(max_examples=40, deadline=None)
@given(TREES, st.booleans())
def test_compiled_tile_tree_keeps_every_sign(tree: Expr, sign_mode: bool) -> None:
    from frep.jit.render import render_signs
    from frep.jit.ssa import encode_ssa

    tape = compile_expr(tree)
    n, pitch = 40, 0.1
    gi, gj = np.meshgrid(np.arange(n) - 20, np.arange(n) - 20)
    with jit.use(True):
        img = render_signs(encode_ssa(tape), -20, -20, n, n, pitch, 0.0, sign_mode, leaf=4,
                           split=2)
        dense = evaluate_xyz(tape, gi.ravel() * pitch, gj.ravel() * pitch, np.zeros(gi.size))
    want = (dense >= 0) & (dense < np.inf)
    np.testing.assert_array_equal(img.ravel(), want)
