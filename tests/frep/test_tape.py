"""The compiled program: sharing, remap substitution, deep trees, evaluation in blocks."""

from __future__ import annotations

import numpy as np

import frep
from frep.eval_array import BLOCK
from frep.expr import X, Y, Z, Remap
from frep.tape import compile_expr


def test_equal_subtrees_share_slots():
    a = (X * X + Y * Y) + (X * X + Y * Y)
    tape = compile_expr(a)
    ops = [i.op for i in tape.instrs]
    assert ops.count("mul") == 2 and ops.count("add") == 2


def test_remap_is_substituted():
    e = Remap(X + 2 * Y, Z, X, Y)  # (x, y, z) -> z + 2x
    tape = compile_expr(e)
    assert all(i.op != "remap" for i in tape.instrs)
    s = frep.Shape(e)
    assert np.allclose(s.evaluate([[1, 2, 3]]), [5.0])


def test_deep_trees_compile_without_recursion():
    s = frep.sphere(1)
    for k in range(3000):
        s = s | frep.sphere(1, (k * 0.001, 0, 0))
    tape = s.tape
    assert len(tape) > 3000
    assert s.evaluate([[0, 0, 0]])[0] > 0


def test_many_points_evaluated_in_blocks_match():
    rng = np.random.default_rng(7)
    pts = rng.uniform(-15, 15, size=(BLOCK * 3 + 17, 3))
    s = frep.torus(10, 3) - frep.sphere(6)
    whole = s.evaluate(pts)
    parts = np.concatenate([s.evaluate(pts[i:i + 1000]) for i in range(0, len(pts), 1000)])
    assert np.array_equal(whole, parts)
