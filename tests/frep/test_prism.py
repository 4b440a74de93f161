"""Prisms found in the tree: the profile and caps give the field's sign, others are refused."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frep
from frep import vm
from frep.eval_array import evaluate_xyz
from frep.expr import BinOp, Expr, RFunc, RKind, Select, UnOp, X, Y, Z, binary, unary
from frep.operations import extrude
from frep.prism import axes_of, split_prism
from frep.shape import Shape
from frep.tape import compile_expr
from tests.helpers.nodes import COMPILED, EXTERNS

_PLATE = extrude([(0, 0), (10, 0), (10, 4), (3, 9), (0, 9)], 0.0, 2.0)


def _values(e: Expr, pts: np.ndarray) -> np.ndarray:
    return evaluate_xyz(compile_expr(e), pts[:, 0], pts[:, 1], pts[:, 2])


def _signs_agree(shape: Shape, n: int = 4000, seed: int = 0) -> tuple[int, int]:
    """Points tested, and of those inside every cap, the ones where the profile's sign
    and the field's differ (0 expected)."""
    prism = split_prism(shape.field)
    assert prism is not None
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(shape.bbox.lo) - 1.0, np.asarray(shape.bbox.hi) + 1.0
    pts = rng.uniform(lo, hi, (n, 3))
    ok = np.ones(n, dtype=bool)
    for cap in prism.caps:
        ok &= _values(cap, pts) > 0
    full = _values(shape.field, pts)[ok] >= 0
    prof = _values(prism.profile, pts)[ok] >= 0
    return int(ok.sum()), int(np.count_nonzero(full != prof))


@pytest.mark.parametrize("shape", [
    _PLATE,
    _PLATE.rotate_z(30.0).translate(5.0, -2.0, 1.0).scale(1.5),
    frep.box((4.0, 6.0, 3.0), (1.0, 2.0, 0.5)),
    frep.cylinder(3.0, 5.0, (1.0, 0.0, 2.0)),
    extrude(9.0 - X * X - Y * Y, 0.0, 1.0, bounds=(-3, -3, 3, 3)) & frep.box((4.0, 4.0, 9.0)),
    _PLATE - Shape(binary(BinOp.MIN, 1.0 - unary(UnOp.ABS, X - 5.0),
                          1.0 - unary(UnOp.ABS, Y - 3.0))),
    # A column through the plate: its cut is a union with a part in z alone.
    _PLATE - frep.box((2.0, 2.0, 9.0), (5.0, 3.0, 0.0)),
    _PLATE - frep.cylinder(1.0, 4.0, (4.0, 4.0, 0.0)).rotate_z(10.0),
    frep.shape.union(_PLATE, frep.cylinder(1.0, 2.0, (12.0, 4.0, 1.0)), 0.5),
], ids=["plate", "moved", "box", "cylinder", "and-box", "minus-column", "column-cut",
        "drilled", "r-alpha-union"])
def test_prism_sign_is_the_profile_sign_inside_the_caps(shape: Shape) -> None:
    tested, differ = _signs_agree(shape)
    assert tested > 500 and differ == 0
    assert 2 not in axes_of(split_prism(shape.field).profile)


@pytest.mark.parametrize("shape", [
    frep.sphere(3.0),
    frep.torus(5.0, 1.0),
    _PLATE.rotate_x(20.0),  # tilted: every part uses z
    _PLATE | frep.sphere(1.0, (0, 0, 5)),  # a union is no intersection
    _PLATE - frep.sphere(1.0, (2, 2, 1)),  # a cut that varies with z
], ids=["sphere", "torus", "tilted", "union", "ball-cut"])
def test_fields_that_vary_with_z_are_not_prisms(shape: Shape) -> None:
    assert split_prism(shape.field) is None


def test_a_constant_condition_picks_its_branch() -> None:
    f = Select(binary(BinOp.GT, 2.0, 3.0), unary(UnOp.NEG, 1.0 + X * X), _PLATE.field)
    prism = split_prism(f)
    assert prism is not None and len(prism.caps) == 1
    assert split_prism(Select(binary(BinOp.LT, 2.0, 3.0), frep.sphere(1.0).field,
                              _PLATE.field)) is None


def test_a_choice_in_the_plane_keeps_its_plain_branch() -> None:
    # Outside the unit disc the field is -1 whatever z; inside, the plate.
    f = Select(binary(BinOp.GT, X * X + Y * Y, 1.0), unary(UnOp.NEG, 1.0 + 0.0 * X),
               _PLATE.field)
    tested, differ = _signs_agree(Shape(f, _PLATE.bbox))
    assert tested > 500 and differ == 0
    # A choice that depends on z, or with z on both sides, is no prism.
    g = Select(binary(BinOp.GT, Z, 1.0), unary(UnOp.NEG, 1.0 + 0.0 * X), _PLATE.field)
    assert split_prism(g) is None
    h = Select(binary(BinOp.GT, X, 1.0), frep.sphere(2.0).field, _PLATE.field)
    assert split_prism(h) is None
    k = Select(binary(BinOp.GT, X, 1.0), _PLATE.rotate_z(5.0).field, _PLATE.field)
    assert split_prism(k) is None


def test_a_2d_vm_file_is_a_prism_with_one_cap() -> None:
    s = vm.loads("_0 var-x\n_1 var-y\n_2 square _0\n_3 square _1\n_4 add _2 _3\n"
                 "_5 const 0.25\n_6 sub _4 _5\n")
    prism = split_prism(s.field)
    assert prism is not None and len(prism.caps) == 1  # its slab, min of two planes
    tested, differ = _signs_agree(s)
    assert tested > 100 and differ == 0


_PLANAR = [k for k, e in {**COMPILED, **EXTERNS}.items() if 2 not in axes_of(e)]


@settings(max_examples=60, deadline=None, derandomize=True)
@given(names=st.lists(st.sampled_from(_PLANAR), min_size=1, max_size=3),
       joins=st.lists(st.sampled_from(["min", "r0", "ralpha", "max", "r0-or", "neg"]),
                      min_size=1, max_size=3),
       z0=st.floats(-1.5, 0.5), dz=st.floats(0.1, 2.0))
def test_random_profiles_between_caps(names: list[str], joins: list[str], z0: float,
                                      dz: float) -> None:
    # Profiles from every planar node kind, united; cut by slabs in z with min, R0 or
    # R_alpha: inside the caps the field's sign is the profile's, point by point.
    nodes = {**COMPILED, **EXTERNS}
    plane = Shape(nodes[names[0]])
    for name in names[1:]:
        plane = plane | Shape(nodes[name])
    join = {"min": lambda a, b: Shape(binary(BinOp.MIN, a.field, b.field)),
            "r0": lambda a, b: a & b,
            "ralpha": lambda a, b: frep.intersection(a, b, 0.5),
            "max": lambda a, b: Shape(binary(BinOp.MAX, a.field, b.field)),
            "r0-or": lambda a, b: a | b,
            "neg": lambda a, b: ~(~a & ~b)}
    for k, how in enumerate(joins):
        lo = z0 + 0.3 * k
        slab = binary(BinOp.SUB, dz / 2, unary(UnOp.ABS, Z - (lo + dz / 2)))
        # A union is joined with what lies outside a slab: the caps hold inside it.
        part = Shape(slab) if how in ("min", "r0", "ralpha") else ~Shape(slab)
        plane = join[how](plane, part)
    shape = Shape(plane.field, frep.box((2.0, 2.0, 2.0)).bbox)
    prism = split_prism(shape.field)
    assert prism is not None and len(prism.caps) == len(joins)
    _, differ = _signs_agree(shape, n=500, seed=len(names))
    assert differ == 0


_LEAVES = {
    "disc": 1.0 - X * X - Y * Y,
    "strip": 0.5 - unary(UnOp.ABS, X - 0.3 * Y),
    "wave": unary(UnOp.SIN, X * 3.0) + Y,
    "slab": 0.6 - unary(UnOp.ABS, Z - 0.2),
    "below": 0.4 - Z,
    "above": Z + 0.7,
    "ball": 1.0 - X * X - Y * Y - Z * Z,
    "tilted": X + Z - 0.1,
    "plate": RFunc(RKind.INTERSECTION, 1.0 - X * X - Y * Y, 0.6 - unary(UnOp.ABS, Z - 0.2)),
    "post": binary(BinOp.MIN, 0.3 - unary(UnOp.ABS, X - 0.4), 0.9 - Z),
}


def _tree(depth: int) -> st.SearchStrategy[Expr]:
    leaves = st.sampled_from(sorted(_LEAVES)).map(_LEAVES.__getitem__)

    def grow(kids: st.SearchStrategy[Expr]) -> st.SearchStrategy[Expr]:
        two = st.tuples(kids, kids)
        return st.one_of(
            two.map(lambda ab: RFunc(RKind.INTERSECTION, *ab)),
            two.map(lambda ab: RFunc(RKind.UNION, *ab, 0.5)),
            two.map(lambda ab: binary(BinOp.MIN, *ab)),
            two.map(lambda ab: binary(BinOp.MAX, *ab)),
            kids.map(lambda a: unary(UnOp.NEG, a)),
            two.map(lambda ab: Select(binary(BinOp.GT, X, 0.2), *ab)),
            two.map(lambda ab: Select(binary(BinOp.LT, 1.0, 2.0), *ab)),
            kids.map(lambda a: Shape(a).rotate_z(25.0).translate(0.1, -0.2, 0.3).field),
            kids.map(lambda a: Shape(a).rotate_x(15.0).field),
        )

    return st.recursive(leaves, grow, max_leaves=depth)


@settings(max_examples=500, deadline=None, derandomize=True)
@given(field=_tree(8))
def test_any_prism_found_has_the_field_sign_inside_its_caps(field: Expr) -> None:
    prism = split_prism(field)
    if prism is None:
        return
    assert 2 not in axes_of(prism.profile)
    assert all(axes_of(cap) <= {2} for cap in prism.caps)
    _, differ = _signs_agree(Shape(field, frep.box((2.0, 2.0, 2.0)).bbox), n=800, seed=1)
    assert differ == 0
