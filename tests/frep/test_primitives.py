"""Primitives against their formulas, set operations against set logic, transforms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import frep
from frep.expr import X, Y, Z
from frep.shape import Shape

RNG = np.random.default_rng(1234)
PTS = RNG.uniform(-30, 30, size=(2000, 3))


def _formula_sphere(p):
    return 100 - (p ** 2).sum(axis=1)


PRIMITIVES = {
    "sphere": (frep.sphere(10), _formula_sphere),
    "ellipsoid": (frep.ellipsoid((10, 5, 3), (1, 2, 3)),
                  lambda p: 1 - ((p[:, 0] - 1) / 10) ** 2 - ((p[:, 1] - 2) / 5) ** 2
                  - ((p[:, 2] - 3) / 3) ** 2),
    "torus": (frep.torus(15, 5),
              lambda p: 25 - (np.hypot(p[:, 0], p[:, 1]) - 15) ** 2 - p[:, 2] ** 2),
    "half_space": (frep.half_space((0, 0, 2), 1.0), lambda p: 1.0 - p[:, 2]),
}


@pytest.mark.parametrize("name", sorted(PRIMITIVES))
def test_primitive_matches_formula(name):
    shape, formula = PRIMITIVES[name]
    assert np.allclose(shape.evaluate(PTS), formula(PTS), rtol=1e-12, atol=1e-9)


INSIDE_TESTS = {
    "box": (frep.box((10, 20, 30), (1, 1, 1)),
            lambda p: (np.abs(p[:, 0] - 1) <= 5) & (np.abs(p[:, 1] - 1) <= 10)
            & (np.abs(p[:, 2] - 1) <= 15)),
    "cylinder": (frep.cylinder(8, 20), lambda p: (np.hypot(p[:, 0], p[:, 1]) <= 8)
                 & (np.abs(p[:, 2]) <= 10)),
    "cone": (frep.cone(10, 20), lambda p: (np.hypot(p[:, 0], p[:, 1]) <= 10 * (10 - p[:, 2]) / 20)
             & (np.abs(p[:, 2]) <= 10)),
}
ALL = {**{k: v[0] for k, v in PRIMITIVES.items()}, **{k: v[0] for k, v in INSIDE_TESTS.items()}}


@pytest.mark.parametrize("name", sorted(INSIDE_TESTS))
def test_primitive_sign_matches_membership(name):
    shape, member = INSIDE_TESTS[name]
    f = shape.evaluate(PTS)
    m = member(PTS)
    clear = np.abs(f) > 1e-6
    assert np.array_equal((f >= 0)[clear], m[clear])


def test_sign_convention_inside_is_positive():
    assert frep.sphere(1).evaluate([[0, 0, 0]])[0] > 0
    assert frep.sphere(1).evaluate([[2, 0, 0]])[0] < 0
    assert frep.sphere(1).evaluate([[1, 0, 0]])[0] == 0
    assert frep.inside(frep.sphere(1).evaluate([[0, 0, 0]]))[0]


@pytest.mark.parametrize("name", sorted(ALL))
def test_bounding_box_holds_the_solid(name):
    shape = ALL[name]
    if shape.bbox is None:
        pytest.skip("unbounded")
    inside = PTS[shape.evaluate(PTS) >= 0]
    lo, hi = np.array(shape.bbox.lo), np.array(shape.bbox.hi)
    assert np.all(inside >= lo - 1e-9) and np.all(inside <= hi + 1e-9)


PAIRS = [("sphere", "box"), ("torus", "cylinder"), ("cone", "ellipsoid"), ("box", "torus")]


@pytest.mark.parametrize(("an", "bn"), PAIRS)
@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0])
def test_set_operations_follow_set_logic(an, bn, alpha):
    a, b = ALL[an], ALL[bn]
    fa, fb = a.evaluate(PTS) >= 0, b.evaluate(PTS) >= 0
    cases = {
        "union": (frep.union(a, b, alpha), fa | fb),
        "intersection": (frep.intersection(a, b, alpha), fa & fb),
        "difference": (frep.difference(a, b, alpha), fa & ~fb),
    }
    for label, (shape, expected) in cases.items():
        assert np.array_equal(shape.evaluate(PTS) >= 0, expected), label


def test_operators_are_r0():
    a, b = frep.sphere(10), frep.box((10, 10, 10), (5, 0, 0))
    fa, fb = a.evaluate(PTS), b.evaluate(PTS)
    assert np.allclose((a | b).evaluate(PTS), fa + fb + np.sqrt(fa ** 2 + fb ** 2))
    assert np.allclose((a & b).evaluate(PTS), fa + fb - np.sqrt(fa ** 2 + fb ** 2))
    assert np.allclose((a - b).evaluate(PTS), fa - fb - np.sqrt(fa ** 2 + fb ** 2))
    assert np.allclose((~a).evaluate(PTS), -fa)


@settings(max_examples=50, derandomize=True, deadline=None)
@given(dx=st.floats(-20, 20), dy=st.floats(-20, 20), dz=st.floats(-20, 20),
       angle=st.floats(-180, 180), s=st.floats(0.2, 5))
def test_transforms_move_points_with_the_solid(dx, dy, dz, angle, s):
    base = frep.ellipsoid((6, 3, 2))
    moved = base.rotate_z(angle).scale(s).translate(dx, dy, dz)
    a = math.radians(angle)
    rot = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    img = (PTS[:200] @ rot.T) * s + (dx, dy, dz)
    assert np.allclose(moved.evaluate(img), base.evaluate(PTS[:200]), atol=1e-9)
    inside = img[moved.evaluate(img) >= 0]
    assert np.all(inside >= np.array(moved.bbox.lo) - 1e-9)
    assert np.all(inside <= np.array(moved.bbox.hi) + 1e-9)


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_quarter_turns(axis):
    s = frep.box((10, 4, 2), (5, 0, 0))
    r = getattr(s, f"rotate_{axis}")(90)
    lo, hi = r.bbox.lo, r.bbox.hi
    size = tuple(round(h - l, 9) for l, h in zip(lo, hi))
    assert sorted(size) == [2, 4, 10]


def test_shapes_are_immutable_and_have_no_truth_value():
    s = frep.sphere(3)
    with pytest.raises(AttributeError):
        s.field = X  # type: ignore[misc]
    with pytest.raises(TypeError):
        bool(s)
    with pytest.raises(TypeError):
        bool(X + 1)


def test_custom_expression_shape():
    gyroid_like = Shape(100 - (X * X + Y * Y + Z * Z), frep.Box.of((-10,) * 3, (10,) * 3))
    assert np.allclose(gyroid_like.evaluate(PTS), _formula_sphere(PTS))


@pytest.mark.parametrize("bad", [lambda: frep.sphere(0), lambda: frep.torus(2, 3),
                                 lambda: frep.box((1, -1, 1)), lambda: frep.half_space((0, 0, 0)),
                                 lambda: frep.sphere(1).scale(0)])
def test_bad_parameters_raise(bad):
    with pytest.raises(ValueError):
        bad()


INF, NAN = float("inf"), float("nan")


@pytest.mark.parametrize("bad, message", [
    (lambda: frep.sphere(INF), "radius must be a finite positive number, got inf"),
    (lambda: frep.sphere(NAN), "radius must be a finite positive number, got nan"),
    (lambda: frep.sphere(1, center=(INF, 0, 0)), "center must be three finite numbers"),
    (lambda: frep.box((1, NAN, 1)), "size must be a finite positive number"),
    (lambda: frep.cylinder(1, INF), "height must be a finite positive number"),
    (lambda: frep.torus(INF, 1), "major radius must be a finite positive number"),
    (lambda: frep.ellipsoid((1, 1, INF)), "radii must be a finite positive number"),
    (lambda: frep.half_space((NAN, 0, 1)), "normal must be three finite numbers"),
    (lambda: frep.half_space((0, 0, 1), INF), "finite offset"),
    (lambda: frep.sphere(1).translate(INF), "a transform needs finite numbers"),
    (lambda: frep.sphere(1).rotate_z(NAN), "a rotation needs a finite angle"),
    (lambda: frep.sphere(1e300), r"box corners must be finite numbers within"),
    (lambda: frep.sphere(1).translate(1e308), r"box corners must be finite numbers within"),
    (lambda: frep.Box.of((NAN, 0, 0), (1, 1, 1)), r"box corners must be finite numbers"),
])
def test_parameters_that_are_not_finite_raise_a_value_error(bad, message):
    with pytest.raises(ValueError, match=message):
        bad()
