"""Operations against their formulas at sample points and against set logic."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from frep import operations as ops
from frep.expr import Z
from frep.gradient import gradient
from frep.primitives import box, cylinder, ellipsoid, sphere, torus
from frep.shape import Shape
from frep.tape import compile_expr
from frep.eval_array import evaluate_tape

RNG = np.random.default_rng(1234)
PTS = RNG.uniform(-14, 14, (4000, 3))

PRIMS = {
    "sphere": sphere(8.0, (1, 2, 0)),
    "box": box((12, 9, 7), (-2, 0, 1)),
    "torus": torus(8.0, 3.0),
    "ellipsoid": ellipsoid((9, 5, 4)),
    "cylinder": cylinder(5.0, 12.0, (3, -1, 0)),
}
PAIRS = [("sphere", "box"), ("torus", "cylinder"), ("ellipsoid", "sphere"), ("box", "torus")]
SYSTEMS = [ops.System.R0, 0.5, -0.3, ops.System.MINMAX]


def ev(shape: Shape, pts: np.ndarray = PTS) -> np.ndarray:
    return shape.evaluate(pts)


def inside_box(shape: Shape, pts: np.ndarray) -> np.ndarray:
    b = shape.bbox
    assert b is not None
    return np.all((pts >= np.array(b.lo) - 1e-9) & (pts <= np.array(b.hi) + 1e-9), axis=1)


def assert_box_sound(shape: Shape, n: int = 40) -> None:
    """Every inside sample of a grid over the box grown by half lies inside the box."""
    b = shape.bbox
    assert b is not None
    big = b.expanded(0.5 * max(b.size))
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(big.lo, big.hi, strict=True)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    vals = shape.evaluate(g)
    assert np.all(inside_box(shape, g[vals >= 0]))


@pytest.mark.parametrize("system", SYSTEMS, ids=str)
@pytest.mark.parametrize("pair", PAIRS, ids="-".join)
def test_set_operations_follow_set_logic(pair: tuple[str, str], system: object) -> None:
    a, b = PRIMS[pair[0]], PRIMS[pair[1]]
    ia, ib = ev(a) >= 0, ev(b) >= 0
    va, vb = ev(a), ev(b)
    ok = (np.abs(va) > 1e-6) & (np.abs(vb) > 1e-6)  # away from either surface
    assert np.array_equal((ev(ops.union(a, b, system)) >= 0)[ok], (ia | ib)[ok])
    assert np.array_equal((ev(ops.intersection(a, b, system)) >= 0)[ok], (ia & ib)[ok])
    assert np.array_equal((ev(ops.difference(a, b, system)) >= 0)[ok], (ia & ~ib)[ok])


@pytest.mark.parametrize("alpha", [0.0, 0.5, -0.3, 1.0])
def test_r_alpha_formula(alpha: float) -> None:
    a, b = PRIMS["sphere"], PRIMS["box"]
    f1, f2 = ev(a), ev(b)
    if alpha == 1.0:
        want = np.maximum(f1, f2)
    else:
        want = (f1 + f2 + np.sqrt(f1**2 + f2**2 - 2 * alpha * f1 * f2)) / (1 + alpha)
    np.testing.assert_allclose(ev(ops.union(a, b, alpha)), want, rtol=1e-12, atol=1e-9)


def test_bad_system_is_rejected() -> None:
    with pytest.raises(ValueError, match="alpha"):
        ops.union(PRIMS["sphere"], PRIMS["box"], 1.5)


@pytest.mark.parametrize("pair", PAIRS, ids="-".join)
def test_blends_formula_and_box(pair: tuple[str, str]) -> None:
    a, b = PRIMS[pair[0]], PRIMS[pair[1]]
    f1, f2 = ev(a), ev(b)
    disp = 2.0 / (1 + (f1 / 3.0) ** 2 + (f2 / 4.0) ** 2)
    u = ops.blend_union(a, b, 2.0, 3.0, 4.0)
    i = ops.blend_intersection(a, b, 2.0, 3.0, 4.0)
    np.testing.assert_allclose(ev(u), f1 + f2 + np.sqrt(f1**2 + f2**2) + disp, rtol=1e-12)
    np.testing.assert_allclose(ev(i), f1 + f2 - np.sqrt(f1**2 + f2**2) + disp, rtol=1e-12)
    # A positive blend only adds material.
    assert np.all(ev(u)[ev(a | b) >= 0] >= 0)
    assert_box_sound(u)
    assert_box_sound(i)


def test_bounded_blend_is_local() -> None:
    a, b = sphere(5.0), sphere(5.0, (8, 0, 0))
    bound = sphere(4.0, (4, 0, 0))
    s = ops.bounded_blend(a, b, bound, a0=2.0, a1=2.0, a2=2.0, a3=2.0)
    outside = ev(bound) <= 0
    np.testing.assert_allclose(ev(s)[outside], ev(a | b)[outside], rtol=1e-12)
    p = np.array([[4.0, 3.1, 0.0]])  # in the neck: outside both balls, filled by the blend
    assert ev(a | b, p)[0] < 0 < ev(s, p)[0]
    assert_box_sound(s)


@pytest.mark.parametrize("name", sorted(PRIMS))
def test_offset_and_normalized_offset(name: str) -> None:
    s = PRIMS[name]
    np.testing.assert_allclose(ev(ops.offset(s, 1.5)), ev(s) + 1.5)
    n = ops.normalize(s).field
    f = ev(s)
    np.testing.assert_array_equal(evaluate_tape(compile_expr(n), PTS) >= 0, f >= 0)
    grown = ops.normalized_offset(s, 1.0)
    assert np.all(ev(grown)[f >= 0] > 0)
    assert_box_sound(grown)
    assert_box_sound(ops.offset(s, 1.0))


def test_normalized_offset_is_metric_on_a_box_face() -> None:
    s = box((10, 10, 10))
    g = ops.normalized_offset(s, 1.0)
    # First order: R0 boxes are distances only on their faces, so allow 20 %.
    v = g.evaluate([[0, 0, 5.8], [0, 0, 6.2], [0, 0, 4.0]])
    assert v[0] > 0 > v[1] and v[2] > 0
    sphere_off = ops.normalized_offset(sphere(10.0), -2.0)  # first order: r = -2 + sqrt(104)
    r = -2 + math.sqrt(104)
    w = sphere_off.evaluate([[r - 0.01, 0, 0], [r + 0.01, 0, 0]])
    assert w[0] > 0 > w[1]


@pytest.mark.parametrize("name", sorted(PRIMS))
def test_shell_lies_between_shape_and_inner_offset(name: str) -> None:
    s = PRIMS[name]
    sh = ops.shell(s, 1.0)
    inner = ops.normalized_offset(s, -1.0)
    vin = ev(sh) >= 0
    assert np.all(ev(s)[vin] >= 0)
    assert np.all(ev(inner)[vin] <= 1e-9)
    ok = (np.abs(ev(s)) > 1e-6) & (np.abs(ev(inner)) > 1e-6)
    assert np.array_equal(vin[ok], ((ev(s) >= 0) & (ev(inner) < 0))[ok])


def test_shell_thickness_of_a_slab() -> None:
    sh = ops.shell(box((40, 40, 10)), 2.0)
    v = sh.evaluate([[0, 0, 4.0], [0, 0, 3.4], [0, 0, 2.6], [0, 0, 0.0]])
    assert v[0] > 0 and v[1] > 0 and v[2] < 0 and v[3] < 0


@pytest.mark.parametrize("pair", PAIRS, ids="-".join)
def test_morph_ends_and_formula(pair: tuple[str, str]) -> None:
    a, b = PRIMS[pair[0]], PRIMS[pair[1]]
    np.testing.assert_array_equal(ev(ops.morph(a, b, 0.0)), ev(a))
    np.testing.assert_array_equal(ev(ops.morph(a, b, 1.0)), ev(b))
    np.testing.assert_allclose(ev(ops.morph(a, b, 0.3)), 0.7 * ev(a) + 0.3 * ev(b))
    m = ops.morph(a, b, 0.5, normalized=True)
    assert_box_sound(m)
    varying = ops.morph(a, b, (Z + 14) / 28)
    t = np.clip((PTS[:, 2] + 14) / 28, 0, 1)
    np.testing.assert_allclose(ev(varying), (1 - t) * ev(a) + t * ev(b), rtol=1e-12, atol=1e-12)


def _section_area(shape: Shape, z: float, half: float = 15.0, n: int = 301) -> float:
    # Cell centres, so no grid line falls on an axis-aligned edge.
    g = (np.arange(n) + 0.5) * (2 * half / n) - half
    gx, gy = np.meshgrid(g, g)
    v = shape.evaluate(np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, z)])
    return float((v >= 0).sum()) * (g[1] - g[0]) ** 2


@pytest.mark.parametrize("z", [-4.0, 0.0, 3.0])
def test_twist_preserves_section_area(z: float) -> None:
    s = box((12, 4, 12))
    t = ops.twist(s, -6, 6, 0, 120)
    assert _section_area(t, z, n=600) == pytest.approx(48.0, rel=0.01)
    ang = math.radians(60 * (z + 6) / 6)
    p = np.array([[5 * math.cos(ang), 5 * math.sin(ang), z]])
    assert t.evaluate(p)[0] == pytest.approx(s.evaluate([[5, 0, z]])[0])
    assert_box_sound(t)


@pytest.mark.parametrize("z", [-6.0, 0.0, 5.0])
def test_taper_scales_section_area(z: float) -> None:
    s = box((10, 8, 14))
    t = ops.taper(s, -5, 5, 1.0, 0.5)
    k = 1.0 - 0.5 * min(max((z + 5) / 10, 0), 1)
    assert _section_area(t, z, n=600) == pytest.approx(k * k * 80.0, rel=0.02)
    assert_box_sound(t)


def test_bend_keeps_neutral_length_and_box() -> None:
    s = box((30, 4, 2))
    b = ops.bend(s, 20.0)
    # The end of the neutral line (x = 15, z = 0) lands at angle 15 / 20 on the circle.
    a = 15 / 20
    p = np.array([[20 * math.sin(a) - 0.01, 0, 20 - 20 * math.cos(a)]])
    assert b.evaluate(p)[0] > 0
    assert_box_sound(b)


def test_repeat_copies_and_errors() -> None:
    s = sphere(2.0)
    r = ops.repeat(s, (6, 6, 1), (3, 2, 1))
    centres = [(6 * i, 6 * j, 0) for i in range(3) for j in range(2)]
    assert np.all(r.evaluate(centres) == pytest.approx(4.0))
    assert np.all(r.evaluate([[3, 0, 0], [-6, 0, 0], [18, 0, 0], [0, 12, 0]]) < 0)
    assert_box_sound(r)
    with pytest.raises(ValueError, match="cell"):
        ops.repeat(s, (3, 1, 1), (2, 1, 1))


def test_extrude_and_revolve() -> None:
    plate = ops.extrude([(0, 0), (10, 0), (10, 10), (0, 10)], 1.0, 3.0)
    v = plate.evaluate([[5, 5, 2], [5, 5, 3.5], [5, 5, 0.5], [11, 5, 2]])
    assert v[0] > 0 and np.all(v[1:] < 0)
    assert_box_sound(plate)
    cup = ops.revolve([(0, 0), (6, 0), (6, 8), (5, 8), (5, 1), (0, 1)])
    r = cup.evaluate([[0.5, 0, 0.5], [3, 3, 4], [0, 5.5, 4], [0, 0, 4]])
    assert r[0] > 0 and r[1] < 0 and r[2] > 0 and r[3] < 0
    assert_box_sound(cup)
    with pytest.raises(ValueError, match="bounds"):
        ops.extrude(Shape(Z), 0, 1)


@pytest.mark.parametrize("kind", [ops.gyroid, ops.schwarz_p, ops.diamond])
def test_periodic_sheets(kind) -> None:  # type: ignore[no-untyped-def]
    sheet = kind(10.0, 1.0)
    v = sheet.evaluate(PTS)
    shifted = sheet.evaluate(PTS + np.array([10.0, -10.0, 20.0]))
    np.testing.assert_allclose(v, shifted, atol=1e-9)
    frac = float((v >= 0).mean())
    assert 0.05 < frac < 0.4  # a thin sheet: a small share of space
    filled = ops.lattice(box((20, 20, 20)), sheet)
    assert filled.bbox == box((20, 20, 20)).bbox


@settings(max_examples=30, deadline=None, derandomize=True)
@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10))
def test_gradient_matches_central_differences(x: float, y: float, z: float) -> None:
    assume(math.hypot(x, y) > 1e-3)  # the torus field is not differentiable on its axis
    # Smooth operands (a box's slabs have kinks that central differences straddle).
    f = ops.blend_union(torus(8, 3), ops.twist(ellipsoid((6, 3, 5)), -5, 5, 0, 45)).field
    g = gradient(f)
    p = np.array([[x, y, z]])
    h = 1e-5
    tape = compile_expr(f)
    for axis in range(3):
        e = np.zeros((1, 3))
        e[0, axis] = h
        num = (evaluate_tape(tape, p + e) - evaluate_tape(tape, p - e)) / (2 * h)
        sym = evaluate_tape(compile_expr(g[axis]), p)
        assert sym[0] == pytest.approx(num[0], rel=1e-4, abs=1e-5)


@pytest.mark.parametrize("name", sorted(set(PRIMS) - {"torus"}))  # rays from the centre
def test_normalized_field_has_unit_gradient_on_the_surface(name: str) -> None:
    s = PRIMS[name]
    n = ops.normalize(s, 5.0)
    g = gradient(n.field)
    # Points near the surface: bisect along rays from the shape's centre.
    c = np.array(s.bbox.center)
    dirs = RNG.normal(size=(50, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    lo, hi = np.zeros(50), np.full(50, 30.0)
    for _ in range(50):
        mid = (lo + hi) / 2
        inside = s.evaluate(c + mid[:, None] * dirs) >= 0
        lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
    p = c + lo[:, None] * dirs
    mag = np.sqrt(sum(evaluate_tape(compile_expr(gi), p) ** 2 for gi in g))
    ok = np.isfinite(mag)
    assert ok.mean() > 0.9
    np.testing.assert_allclose(np.median(mag[ok]), 1.0, rtol=1e-3)
