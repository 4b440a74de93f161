"""Adaptive sampling: equal to the dense sampler, analytic sections, thin features, threads."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPolygon

import frep
from frep import jit
from frep.eval_array import evaluate_xyz
from frep.eval_interval import prepare
from frep.expr import BinOp, UnOp, X, Y, binary, unary
from frep.shape import Shape
from frep.values import finite_field
from slicer.sample.adaptive import (
    LEAF,
    SUB,
    GridSpec,
    _subpitch_leaves,
    link_rings,
    refine_crossings,
    sample_adaptive,
)
from slicer.sample.layers import narrow_features, slice_layers
from slicer.sample.plane import lattice
from slicer.sample.section import section


@pytest.fixture(autouse=True, scope="module", params=[
    "numpy", pytest.param("numba", marks=pytest.mark.skipif(not jit.AVAILABLE,
                                                            reason="numba is not installed"))])
def backend(request: pytest.FixtureRequest) -> Iterator[str]:
    """Every test runs on the numpy evaluators and, when installed, on the compiled ones."""
    with jit.use(request.param == "numba"):
        yield request.param


BED = (250.0, 210.0, 210.0)


def _blobs(n: int) -> Shape:
    rng = np.random.default_rng(3)
    s = frep.ellipsoid(rng.uniform(1, 3, 3), rng.uniform(-6, 6, 3))
    for _ in range(n - 1):
        s = s | frep.ellipsoid(rng.uniform(1, 3, 3), rng.uniform(-6, 6, 3))
    return s


SHAPES = {
    "sphere": (frep.sphere(5.0), 1.3),
    "torus": (frep.torus(5.0, 1.5), 0.4),
    "box_minus_sphere": (frep.box((8, 8, 8)) - frep.sphere(5.2), 1.0),
    "thin_wall": (frep.box((0.1, 6, 6), (0.013, 0, 0)), 0.0),
    "pin": (frep.cylinder(0.15, 6, (0.021, -0.007, 0)), 0.0),
    "blobs": (_blobs(12), 0.3),
}


def _close(a: list, b: list, tol: float) -> None:
    assert len(a) == len(b)
    ga, gb = MultiPolygon(a), MultiPolygon(b)
    assert shapely.hausdorff_distance(ga.boundary, gb.boundary) <= tol
    assert ga.area == pytest.approx(gb.area, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("name", sorted(SHAPES))
@pytest.mark.parametrize("pitch", [0.05, 0.1])
def test_adaptive_equals_dense(name: str, pitch: float) -> None:
    shape, z = SHAPES[name]
    a = section(shape, shape.bbox, z, pitch)
    d = section(shape, shape.bbox, z, pitch, sampler="dense")
    assert a, "the section is empty"
    _close(a, d, 0.01 * pitch)


def test_adaptive_evaluates_few_samples() -> None:
    s = frep.sphere(10.0)
    grid = lattice(s.bbox, 0.0, 0.02)
    plane = sample_adaptive(s.tape, grid)
    assert plane.evaluated < 0.05 * grid.nx * grid.ny


@pytest.mark.parametrize("z", [-4.5, -2.0, 0.0, 3.3])
def test_sphere_section_radius_within_a_fifth_percent_of_pitch(z: float) -> None:
    pitch = 0.05
    s = frep.sphere(5.0)
    grid = lattice(s.bbox, z, pitch)
    rings = sample_adaptive(s.tape, grid).rings
    assert len(rings) == 1
    r = np.hypot(rings[0][:, 0], rings[0][:, 1])
    assert np.max(np.abs(r - math.sqrt(25 - z * z))) < 0.002 * pitch


def test_torus_area() -> None:
    polys = section(frep.torus(5.0, 1.5), frep.torus(5.0, 1.5).bbox, 0.0, 0.05)
    assert len(polys) == 1 and len(polys[0].interiors) == 1
    assert polys[0].area == pytest.approx(math.pi * (6.5 ** 2 - 3.5 ** 2), rel=2e-4)


@pytest.mark.parametrize(("shape", "width"), [
    (frep.box((0.1, 6, 6), (0.013, 0, 0)), 0.1),
    (frep.cylinder(0.15, 6, (0.021, -0.007, 0)), 0.3),
])
def test_thin_features_survive_at_half_their_width(shape: Shape, width: float) -> None:
    polys = section(shape, shape.bbox, 0.0, 0.05)
    assert len(polys) == 1
    minx, miny, maxx, maxy = polys[0].bounds
    assert min(maxx - minx, maxy - miny) == pytest.approx(width, abs=0.005)


def test_narrow_features_are_reported() -> None:
    s = frep.box((0.2, 6, 6), (-3, 0, 0)) | frep.box((3, 3, 6), (2, 0, 0))
    polys = section(s, s.bbox, 0.0, 0.05)
    narrow = narrow_features(polys, 0.4)
    assert len(narrow) == 1
    assert narrow[0].bounds[0] == pytest.approx(-3.1, abs=0.01)


def test_subpitch_wall_found_below_the_pitch() -> None:
    # 0.03 mm wall between the 0.05 mm samples: no sample is inside.
    s = frep.box((0.03, 4, 4), (0.01, 0, 0))
    polys = section(s, s.bbox, 0.0, 0.05)
    assert polys and MultiPolygon(polys).area == pytest.approx(0.03 * 4, rel=0.2)


@settings(max_examples=20, deadline=None, derandomize=True)
@given(width=st.floats(0.004, 0.045), offset=st.floats(-1.0, 1.0), angle=st.floats(0.0, 180.0),
       sign=st.sampled_from([-1, 1]))
def test_subpitch_search_finds_what_the_fine_lattice_shows(width: float, offset: float,
                                                           angle: float, sign: int) -> None:
    # A slab thinner than the pitch (sign -1: searching outside leaves for it) or a slot
    # of that width (sign 1: searching inside leaves): the leaves found are those where a
    # centre of the pitch / SUB lattice has the other sign, as a brute-force search says.
    slab = frep.box((width, 20.0, 4.0), (offset, 0.0, 0.0)).rotate_z(angle)
    shape = slab if sign < 0 else frep.box((20.0, 20.0, 4.0)) - slab
    grid = GridSpec(-40, -40, 81, 81, 0.05, 0.0)
    tj, ti = (a.ravel() * LEAF for a in np.mgrid[0:10, 0:10])
    found, _ = _subpitch_leaves(prepare(shape.tape), grid, ti, tj, sign)
    n = LEAF * SUB
    c = (np.arange(n) + 0.5) * grid.pitch / SUB
    want = []
    for k, (i, j) in enumerate(zip(ti.tolist(), tj.tolist(), strict=True)):
        gx, gy = np.meshgrid(grid.x(i) + c, grid.y(j) + c)
        v = finite_field(evaluate_xyz(shape.tape, gx.ravel(), gy.ravel(), np.zeros(gx.size)))
        if np.any((v >= 0) != (sign > 0)):
            want.append(k)
    assert found.tolist() == want


def test_refined_crossings_hit_the_surface() -> None:
    s = frep.sphere(3.0)
    grid = GridSpec(-70, -70, 141, 141, 0.05, 0.0)
    edge = np.array([2 * (70 * 141 + 70 + 59)])  # horizontal edge on the x axis, x 2.95..3.0
    v0 = s.evaluate([[2.95, 0, 0]])
    v1 = s.evaluate([[3.0 + 1e-9, 0, 0]]) * 0 - 0.3
    pt = refine_crossings(s.tape, grid, edge, v0, v1)
    assert pt[0, 0] == pytest.approx(3.0, abs=5e-4) and pt[0, 1] == 0.0


def test_link_rings_orders_cycles() -> None:
    start = np.array([5, 1, 3, 10, 12])
    end = np.array([1, 3, 5, 12, 10])
    pos = np.arange(10.0).reshape(5, 2)
    rings = link_rings(start, end, pos)
    assert len(rings) == 1  # the two-segment cycle is too short for a ring
    assert rings[0].shape == (4, 2) and np.array_equal(rings[0][0], rings[0][-1])


def test_threads_give_the_serial_result() -> None:
    s = frep.torus(5.0, 1.5) - frep.sphere(2.0, (5, 0, 1))
    one = slice_layers(s, layer_height=0.5, pitch=0.1, bed=BED, workers=1)
    two = slice_layers(s, layer_height=0.5, pitch=0.1, bed=BED, workers=2)
    assert len(one.layers) == len(two.layers)
    for a, b in zip(one.layers, two.layers, strict=True):
        assert [p.wkb for p in a.regions] == [p.wkb for p in b.regions]


def test_dense_and_adaptive_stacks_agree() -> None:
    s = frep.sphere(3.0) - frep.box((1, 1, 10))
    a = slice_layers(s, layer_height=0.5, pitch=0.1, bed=BED)
    d = slice_layers(s, layer_height=0.5, pitch=0.1, bed=BED, sampler="dense")
    assert a.bounds == pytest.approx(d.bounds, abs=1e-3)
    for la, ld in zip(a.layers, d.layers, strict=True):
        _close(list(la.regions), list(ld.regions), 0.001)


def test_field_with_undefined_points() -> None:
    # sqrt of a negative number is NaN outside the disc: read as outside.
    f = unary(UnOp.SQRT, 4.0 - (X * X + Y * Y)) - binary(BinOp.MUL, 0.5, 1.0)
    s = Shape(f, frep.Box.of((-2.5, -2.5, -1), (2.5, 2.5, 1)))
    a = section(s, s.bbox, 0.0, 0.05)
    d = section(s, s.bbox, 0.0, 0.05, sampler="dense")
    _close(a, d, 0.0005)
    assert a[0].area == pytest.approx(math.pi * (4 - 0.25), rel=5e-3)
