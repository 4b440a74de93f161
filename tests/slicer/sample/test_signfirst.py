"""Sign first: the signs of the whole program everywhere, its values where contours read them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frep import jit, simplify
from frep.eval_array import evaluate_xyz
from frep.expr import BinOp, Const, Expr, RFunc, RKind, UnOp, X, Y, binary, unary
from frep.jit.opcodes import SIGN_A, SIGN_B
from frep.tape import compile_expr
from frep.values import finite_field
from slicer.sample import adaptive
from slicer.sample.adaptive import GridSpec, sample_adaptive
from slicer.sample.section import _canonical
from slicer.sample.signfirst import sign_first_samples

pytestmark = pytest.mark.skipif(not jit.AVAILABLE, reason="numba not installed")

GRID = GridSpec(-20, -20, 41, 41, 0.1, 0.0)


def _disc(cx: float, cy: float, r: float, scale: float) -> Expr:
    d = binary(BinOp.ADD, unary(UnOp.SQUARE, binary(BinOp.SUB, X, cx)),
               unary(UnOp.SQUARE, binary(BinOp.SUB, Y, cy)))
    return binary(BinOp.MUL, binary(BinOp.SUB, r * r, d), scale)


# Parts of very different sizes, down to 1e-20, and constants: where R0 rounds to 0.
_SCALES = st.sampled_from([1.0, 3.0, 1e-3, 1e-12, 1e-20])
_PARTS = st.one_of(
    st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(0.1, 1.0), _SCALES).map(
        lambda t: _disc(round(t[0], 2), round(t[1], 2), round(t[2], 2), t[3])),
    st.sampled_from([-1.0, -1e-20, 1e-20, 0.0]).map(Const))


def _combine(kids: st.SearchStrategy[Expr]) -> st.SearchStrategy[Expr]:
    return st.tuples(kids, kids, st.sampled_from([0.0, 0.5]), st.booleans()).map(
        lambda t: RFunc(RKind.UNION if t[3] else RKind.INTERSECTION, t[0], t[1], t[2]))


TREES = st.recursive(_PARTS, _combine, max_leaves=12)


def _full(tape, si: np.ndarray, sj: np.ndarray) -> np.ndarray:
    return finite_field(evaluate_xyz(tape, GRID.x(si).ravel(), GRID.y(sj).ravel(),
                                     np.zeros(si.size))).reshape(si.shape)


@settings(max_examples=60, deadline=None)
@given(TREES)
def test_signs_and_straddling_values_are_the_whole_programs(tree: Expr) -> None:
    from frep.jit.ssa import encode_ssa

    tape = compile_expr(tree)
    with jit.use(True):
        got = sign_first_samples(tape, encode_ssa(tape), GRID, 4, 2)
        if got is None:  # bounds too loose for sign first: the caller samples value-exactly
            return
        ti, tj, vals, _, _ = got
        off = np.arange(5)
        si = np.broadcast_to(ti[:, None, None] + off[None, None, :], vals.shape)
        sj = np.broadcast_to(tj[:, None, None] + off[None, :, None], vals.shape)
        full = _full(tape, si, sj)
    real = (si < GRID.nx) & (sj < GRID.ny)
    np.testing.assert_array_equal((vals >= 0)[real], (full >= 0)[real])
    inside = (full >= 0) & real
    a, b, c, d = inside[:, :-1, :-1], inside[:, :-1, 1:], inside[:, 1:, 1:], inside[:, 1:, :-1]
    mixed = ((a != b) | (b != c) | (c != d)) & real[:, 1:, 1:]
    for rows, cols in ((slice(None, -1), slice(None, -1)), (slice(None, -1), slice(1, None)),
                       (slice(1, None), slice(1, None)), (slice(1, None), slice(None, -1))):
        np.testing.assert_array_equal(vals[:, rows, cols][mixed], full[:, rows, cols][mixed])


@settings(max_examples=40, deadline=None)
@given(TREES)
def test_sign_mode_tile_tree_gives_the_whole_programs_signs(tree: Expr) -> None:
    from frep.jit.render import render_signs
    from frep.jit.ssa import encode_ssa

    tape = compile_expr(tree)
    gi, gj = np.meshgrid(np.arange(GRID.nx), np.arange(GRID.ny))
    with jit.use(True):
        img = render_signs(encode_ssa(tape), GRID.i0, GRID.j0, GRID.nx, GRID.ny, GRID.pitch,
                           0.0, True, leaf=4, split=2, near=adaptive.near_zero(tape, GRID))
        full = _full(tape, gi, gj)
    np.testing.assert_array_equal(img, full >= 0)


@pytest.mark.parametrize("a, b, code", [
    (-1.0, -1e-20, SIGN_B),  # R0 rounds to 0 (inside): the tiny side is never dropped
    (-1e-20, -1.0, SIGN_A),  # the kept tiny side is left to the point test
    (-1.0, -0.5, SIGN_A),
    (0.5, 1e-20, 0),  # an intersection needs a positive side to drop: not this union
])
def test_a_side_too_close_to_zero_is_never_dropped(a: float, b: float, code: int) -> None:
    tape = compile_expr(RFunc(RKind.UNION, binary(BinOp.ADD, binary(BinOp.MUL, X, 0.0), a),
                              Const(b), 0.0))
    for flag in (False, True):
        with jit.use(flag):
            _, _, choice = simplify.interval_choices(tape, -1.0, 1.0, -1.0, 1.0, 0.0, 0.0)
        assert choice[tape.output, 0] == code


def _blobs(n: int) -> Expr:
    rng = np.random.default_rng(3)
    tree: Expr = _disc(0.0, 0.0, 0.5, 1.0)
    for cx, cy, r in zip(rng.uniform(-1.3, 1.3, n), rng.uniform(-1.3, 1.3, n),
                         rng.uniform(0.1, 0.4, n), strict=True):
        tree = RFunc(RKind.UNION, tree, _disc(float(cx), float(cy), float(r), 1.0), 0.0)
    return tree


def test_contours_equal_those_without_sign_first(monkeypatch: pytest.MonkeyPatch) -> None:
    tape = compile_expr(_blobs(40))
    grid = GridSpec(-40, -40, 81, 81, 0.05, 0.0)
    calls = []

    def spy(*args: object) -> object:
        calls.append(1)
        return sign_first_samples(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(adaptive, "sign_first_samples", spy)
    with jit.use(True):
        ours = sample_adaptive(tape, grid)
        assert calls, "the sign-first path was not taken"
        monkeypatch.setattr(adaptive, "SIGN_PROBE_RATIO", -1.0)
        monkeypatch.setattr(adaptive, "PROBE_RATIO", -1.0)
        theirs = sample_adaptive(tape, grid)
    assert len(ours.rings) == len(theirs.rings) > 3
    key = sorted(map(lambda r: _canonical(r).tobytes(), theirs.rings))
    assert sorted(map(lambda r: _canonical(r).tobytes(), ours.rings)) == key
