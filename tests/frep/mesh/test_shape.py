"""A mesh as a frep shape: signed distance estimate, interval bounds, transforms, CSG."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, seed, settings
from hypothesis import strategies as st

import frep
from frep.eval_interval import evaluate_interval
from frep.mesh import MeshShape, from_trimesh
from frep.periodic import gyroid, lattice
from frep.shape import Shape
from slicer.sample.section import section


@pytest.fixture(scope="module")
def ball() -> MeshShape:
    return from_trimesh(trimesh.creation.icosphere(4, radius=10), "ball", resolution=0.3)


@pytest.fixture(scope="module")
def block() -> MeshShape:
    return from_trimesh(trimesh.creation.box((10, 8, 6)), "block", resolution=0.2)


def test_box_inside_outside_is_exact_and_distance_close(block):
    pts = np.random.default_rng(3).uniform(-8, 8, (20000, 3))
    v = block.evaluate(pts)
    half = np.array([5, 4, 3])
    inside = np.all(np.abs(pts) <= half, axis=1)
    assert np.array_equal(v >= 0, inside)
    depth = np.min(half - np.abs(pts), axis=1)  # exact distance inside a box
    h = block.distance_grid.h
    near = inside & (depth < 2 * h)
    assert np.max(np.abs(v[near] - depth[near])) < 1.5 * h


def test_sphere_distance_estimate(ball):
    pts = np.random.default_rng(4).uniform(-13, 13, (20000, 3))
    v = ball.evaluate(pts)
    true = 10 - np.linalg.norm(pts, axis=1)
    h = ball.distance_grid.h
    sure = np.abs(true) > 0.05  # beyond the mesh's chordal error
    assert np.array_equal((v >= 0)[sure], (true >= 0)[sure])
    band = np.abs(true) < h
    assert np.max(np.abs(v[band] - true[band])) < 0.5 * h
    assert np.max(np.abs(v - true)) < 0.2 * 10  # a rough estimate far away


@seed(5)
@settings(max_examples=60, deadline=None)
@given(st.tuples(*[st.floats(-14, 14)] * 3), st.floats(0.01, 6))
def test_interval_bounds_hold_the_field(ball, centre, half):
    lo = np.array(centre) - half
    hi = np.array(centre) + half
    blo, bhi = evaluate_interval(ball.tape, lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])
    pts = np.random.default_rng(0).uniform(lo, hi, (400, 3))
    v = ball.evaluate(pts)
    assert np.all(v >= float(np.squeeze(blo)) - 1e-9) and np.all(v <= float(np.squeeze(bhi)) + 1e-9)


def test_transforms_move_the_mesh(block):
    moved = block.translate(20, 0, 3).rotate_z(90)
    assert isinstance(moved, MeshShape)
    assert moved.bbox.lo == pytest.approx((-4, 15, 0)) and moved.bbox.hi == pytest.approx((4, 25, 6))
    assert moved.evaluate([[0, 20, 3]])[0] > 0 and moved.evaluate([[20, 0, 3]])[0] < 0
    (p,) = moved.section_polygons(1.0)
    assert p.area == pytest.approx(80.0)
    mirrored = block.scale(-1, 1, 1)
    assert mirrored.mesh.volume == pytest.approx(480.0)
    assert isinstance(block.bounded(((-9,) * 3, (9,) * 3)), Shape)


def test_mesh_in_csg_is_sampled_through_its_field(ball):
    # A relief-style edit of a "scanned" part: the ball minus a 4 mm bore.
    part = ball - frep.cylinder(4, 40)
    assert not isinstance(part, MeshShape)
    (p,) = section(part, part.bbox, 0.0, 0.1)
    assert len(p.interiors) == 1
    outer = math.pi * 10 ** 2
    assert p.area == pytest.approx(outer - math.pi * 16, rel=0.02)


def test_mesh_with_a_lattice_inside(ball):
    # Lattice infill of a "scanned" part: the gyroid sheet clipped to the mesh.
    part = lattice(ball, gyroid(5.0, 0.8))
    polys = section(part, ball.bbox, 0.3, 0.1)
    area = sum(p.area for p in polys)
    disc = ball.section_polygons(0.3)[0]
    assert 0.1 * disc.area < area < 0.6 * disc.area
    assert all(disc.buffer(0.1).contains(p) for p in polys)
