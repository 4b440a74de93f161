"""Polygon to function: sign against shapely, zero on edges, no stray zeros, errors."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from frep.errors import FrepError
from frep.escher.outlines import BIRD, LIZARD
from frep.expr import Expr, RFunc, RKind, Unary, UnOp
from frep.polygon import PolygonError, clean_ring, polygon, polygon_field

SQUARE = [(0, 0), (10, 0), (10, 10), (0, 10)]
# Nested concavities: a spiral-like hook and a comb, where edge-sequence rules fail.
HOOK = [(0, 0), (10, 0), (10, 10), (2, 10), (2, 4), (6, 4), (6, 7), (4, 7), (4, 8),
        (8, 8), (8, 2), (0, 2)]
COMB = [(0, 0), (12, 0), (12, 6), (10, 6), (10, 2), (8, 2), (8, 6), (6, 6), (6, 2),
        (4, 2), (4, 6), (2, 6), (2, 2), (0, 2)]
STAR = [(5 * np.cos(a) * (1 if k % 2 == 0 else 0.4), 5 * np.sin(a) * (1 if k % 2 == 0 else 0.4))
        for k, a in enumerate(np.linspace(0, 2 * np.pi, 10, endpoint=False))]
CASES = {"square": SQUARE, "hook": HOOK, "comb": COMB, "star": STAR}


def _values(field, xs, ys):  # type: ignore[no-untyped-def]
    from frep.shape import Shape

    return Shape(field).evaluate(np.c_[xs, ys, np.zeros_like(xs)])


def _check_polygon(ring, holes=(), n=161):  # type: ignore[no-untyped-def]
    pf = polygon_field(ring, holes)
    poly = Polygon(ring, holes)
    xmin, ymin, xmax, ymax = poly.bounds
    pad = 0.5 * max(xmax - xmin, ymax - ymin)
    gx, gy = np.meshgrid(np.linspace(xmin - pad, xmax + pad, n),
                         np.linspace(ymin - pad, ymax + pad, n))
    xs, ys = gx.ravel(), gy.ravel()
    v = _values(pf.field, xs, ys)
    dist = shapely.distance(poly.boundary, shapely.points(xs, ys))
    away = dist > 1e-9 * max(xmax - xmin, 1.0)
    inside = shapely.contains_xy(poly, xs, ys)
    assert np.array_equal((v >= 0)[away], inside[away])
    # No zero off the edges: strictly signed wherever the boundary is not close.
    assert np.all(np.abs(v[dist > 1e-6]) > 0)
    assert v.max() <= pf.top + 1e-9
    rng = np.random.default_rng(0)
    on_edges = []
    for r in [np.asarray(ring, float)] + [np.asarray(h, float) for h in holes]:
        for a, b in zip(r, np.roll(r, -1, axis=0), strict=True):
            t = rng.uniform(0, 1, 7)
            on_edges.append(a + t[:, None] * (b - a))
    p = np.vstack(on_edges)
    assert np.abs(_values(pf.field, p[:, 0], p[:, 1])).max() < 1e-9


@pytest.mark.parametrize("name", sorted(CASES))
def test_sign_edges_and_zeros(name: str) -> None:
    _check_polygon(CASES[name])


@pytest.mark.parametrize("name", sorted(CASES))
def test_clockwise_input_gives_the_same_field(name: str) -> None:
    ring = CASES[name]
    a = polygon(ring).evaluate([[1.0, 1.0, 0.0], [3.3, 5.1, 0.0], [20.0, 0.0, 0.0]])
    b = polygon(ring[::-1]).evaluate([[1.0, 1.0, 0.0], [3.3, 5.1, 0.0], [20.0, 0.0, 0.0]])
    np.testing.assert_allclose(a, b)


def test_hole() -> None:
    _check_polygon([(0, 0), (20, 0), (20, 20), (0, 20)],
                   holes=[[(5, 5), (15, 5), (10, 15)]])


def test_first_order_normalised_on_edges() -> None:
    # Near an edge's middle the field is the signed distance to it.
    v = polygon(COMB).evaluate([[1.0, 0.01, 0.0], [1.0, -0.01, 0.0]])
    np.testing.assert_allclose(v, [0.01, -0.01], rtol=0.02)


def _random_polygon(seed: int, npts: int, ratio: float) -> np.ndarray | None:
    rng = np.random.default_rng(seed)
    poly = shapely.concave_hull(shapely.MultiPoint(rng.uniform(-1, 1, (npts, 2))), ratio=ratio)
    if poly.geom_type != "Polygon" or not poly.is_valid or poly.interiors:
        return None
    return np.asarray(poly.exterior.coords)[:-1]


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.integers(8, 60), st.floats(0.05, 0.5))
def test_random_concave_polygons(seed: int, npts: int, ratio: float) -> None:
    ring = _random_polygon(seed, npts, ratio)
    if ring is not None:
        _check_polygon(ring, n=101)


def test_cleaning_repeated_and_collinear_vertices() -> None:
    dirty = [(0, 0), (0, 0), (5, 0), (10, 0), (10, 10), (10, 10), (0, 10), (0, 0)]
    assert len(clean_ring(dirty)) == 4
    _check_polygon(dirty)


def test_self_intersecting_polygon_is_an_error() -> None:
    with pytest.raises(PolygonError, match="intersects itself"):
        polygon([(0, 0), (10, 10), (10, 0), (0, 10)])
    assert issubclass(PolygonError, FrepError)


@pytest.mark.parametrize("ring", [[(0, 0), (1, 1)], [(0, 0), (1, 1), (2, 2)], [(0, 0)] * 5])
def test_degenerate_polygon_is_an_error(ring: list[tuple[float, float]]) -> None:
    with pytest.raises(PolygonError, match="at least three"):
        polygon(ring)


def test_hole_outside_is_an_error() -> None:
    with pytest.raises(PolygonError, match="holes"):
        polygon(SQUARE, holes=[[(20, 20), (30, 20), (25, 30)]])


def _half_planes(expr: Expr) -> list[Expr]:
    """The operands under the R-function tree (descending through negation): its half-planes."""
    if isinstance(expr, RFunc):
        return _half_planes(expr.a) + _half_planes(expr.b)
    if isinstance(expr, Unary) and expr.op is UnOp.NEG:
        return _half_planes(expr.a)
    return [expr]


def _spiral(turns: float = 3.0, n: int = 115) -> np.ndarray:
    """A two-armed spiral strip of ``2 n`` vertices: pockets nested ``2 turns`` deep."""
    t = np.linspace(0.0, 2 * np.pi * turns, n)
    outer = np.c_[(2 + t) * np.cos(t), (2 + t) * np.sin(t)]
    inner = np.c_[(1 + t) * np.cos(t), (1 + t) * np.sin(t)]
    return np.vstack([outer, inner[::-1]])


def _count_cases() -> dict[str, np.ndarray]:
    cases = {"bird": np.asarray(BIRD), "lizard": np.asarray(LIZARD), "spiral": _spiral(),
             **{k: np.asarray(v, float) for k, v in CASES.items()}}
    for seed in range(12):
        ring = _random_polygon(seed, 40, 0.1 + 0.03 * seed)
        if ring is not None:
            cases[f"random-{seed}"] = ring
    return cases


COUNT_CASES = _count_cases()


@pytest.mark.parametrize("name", sorted(COUNT_CASES))
def test_each_edge_half_plane_used_exactly_once(name: str) -> None:
    ring = clean_ring(COUNT_CASES[name])
    pf = polygon_field(ring)
    planes = _half_planes(pf.field)
    assert len(planes) == len(ring)
    # Each operand is an edge's half-plane a x + b y + c, inward unit normal (a, b):
    # the operands' coefficients are the edges' (collinear edges share a line, so
    # compare the sorted lists).
    got = [_values(plane, np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
           for plane in planes]
    got_abc = sorted(np.round((v[1] - v[0], v[2] - v[0], v[0]), 9).tolist() for v in got)
    d = np.roll(ring, -1, axis=0) - ring
    normal = np.c_[-d[:, 1], d[:, 0]] / np.hypot(d[:, 0], d[:, 1])[:, None]
    want = sorted(np.round(np.c_[normal, -(normal * ring).sum(axis=1)], 9).tolist())
    np.testing.assert_allclose(np.array(got_abc), np.array(want), atol=2e-9)
    _check_polygon(ring, n=201 if name in ("bird", "lizard") else 101)


def test_spiral_nests_deep() -> None:
    # The spiral's pockets nest, so the formula alternates AND and OR several levels deep.
    def depth(e: Expr) -> int:
        return 1 + max(depth(e.a), depth(e.b)) if isinstance(e, RFunc) else 0

    kinds = set()

    def walk(e: Expr) -> None:
        if isinstance(e, RFunc):
            kinds.add(e.kind)
            walk(e.a)
            walk(e.b)

    field = polygon_field(_spiral()).field
    walk(field)
    assert kinds == {RKind.UNION, RKind.INTERSECTION} and depth(field) > 12


def test_bounds() -> None:
    assert polygon_field(HOOK).bounds == (0.0, 0.0, 10.0, 10.0)
