"""Exact mesh sections: cubes, vertices on the plane, convex hulls, gaps, and agreement with FRep."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import trimesh
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import MultiPoint, Polygon, box

import frep
from frep.mesh import from_trimesh
from frep.mesh.section import MeshSlicer, chain_segments, close_gaps, cut_segments
from slicer.sample.extent import find_z_range
from slicer.sample.layers import slice_layers
from slicer.sample.section import section

BED = (250.0, 210.0, 210.0)


def slicer_of(mesh: trimesh.Trimesh) -> MeshSlicer:
    return MeshSlicer(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64))


def only(polys: list[Polygon]) -> Polygon:
    assert len(polys) == 1
    return polys[0]


@pytest.mark.parametrize("z", [-4.9, -1.0, 0.0, 2.5, 4.999999])
@pytest.mark.parametrize("subdivide", [0, 1, 2])
def test_cube_section_is_exact(z, subdivide):
    # Subdivided cubes have vertices and edges lying exactly on z = 0 and 2.5.
    mesh = trimesh.creation.box((10, 10, 10))
    for _ in range(subdivide):
        mesh = mesh.subdivide()
    p = only(slicer_of(mesh).section(z).polygons)
    assert p.exterior.is_ccw and not p.interiors
    assert p.symmetric_difference(box(-5, -5, 5, 5)).area < 1e-9
    assert p.area == pytest.approx(100.0, abs=1e-9)


def test_plane_through_top_face_counts_it_and_bottom_face_does_not():
    # On-plane vertices count as above: the plane at a face is taken just below it.
    sl = slicer_of(trimesh.creation.box((10, 10, 10)))
    assert only(sl.section(5.0).polygons).area == pytest.approx(100.0)
    assert sl.section(-5.0).polygons == []
    assert sl.section(7.0).polygons == []


@pytest.mark.parametrize("angle", [0.0, 30.0, 45.0])
def test_rotated_frame_has_its_hole(angle):
    # Four touching boxes around a 6 mm square hole: the hole comes out CW.
    parts = []
    for size, at in (((7, 20, 10), (-6.5, 0)), ((7, 20, 10), (6.5, 0)),
                     ((6, 7, 10), (0, -6.5)), ((6, 7, 10), (0, 6.5))):
        part = trimesh.creation.box(size)
        part.apply_translation((*at, 0))
        parts.append(part)
    mesh = trimesh.util.concatenate(parts)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(math.radians(angle), (0, 0, 1)))
    p = only(slicer_of(mesh).section(1.0).polygons)
    assert len(p.interiors) == 1 and not p.interiors[0].is_ccw
    assert p.area == pytest.approx(400 - 36, abs=1e-9)


@seed(11)
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.05, 0.95))
def test_convex_hull_section_is_the_hull_of_edge_crossings(rs, frac):
    # The section of conv(P) is the convex hull of where segments between
    # points of P cross the plane: an independent answer for any hull.
    pts = np.random.default_rng(rs).normal(size=(30, 3)) * (8, 5, 6)
    hull = trimesh.convex.convex_hull(pts)
    z = float(hull.bounds[0][2] + frac * (hull.bounds[1][2] - hull.bounds[0][2]))
    below, above = pts[pts[:, 2] < z], pts[pts[:, 2] >= z]
    a, b = np.repeat(below, len(above), axis=0), np.tile(above, (len(below), 1))
    t = (z - a[:, 2]) / (b[:, 2] - a[:, 2])
    cross = a[:, :2] + t[:, None] * (b[:, :2] - a[:, :2])
    expect = MultiPoint(cross).convex_hull
    got = only(slicer_of(hull).section(z).polygons)
    assert got.symmetric_difference(expect).area < 1e-6 * expect.area


def test_segments_are_vectorised_and_oriented():
    mesh = trimesh.creation.icosphere(3, radius=10)
    pts, keys, faces = cut_segments(np.asarray(mesh.vertices), np.asarray(mesh.faces), 1.0)
    assert pts.shape == (len(keys), 2, 2) and len(faces) == len(keys)
    # Solid on the left: each segment's left normal points away from the axis.
    mid = pts.mean(axis=1)
    d = pts[:, 1] - pts[:, 0]
    left = np.column_stack((-d[:, 1], d[:, 0]))
    assert np.all(np.einsum("ij,ij->i", left, mid) < 0)


def test_small_gaps_close_and_large_ones_are_counted():
    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]], float)
    segs = np.stack((square[:-1], square[1:]), axis=1)
    segs[2, 0] += (0.03, 0.0)  # a 0.03 mm gap where segments 1 and 2 should meet
    keys = np.array([[0, 1], [1, 2], [9, 3], [3, 0]])
    chains = chain_segments(segs, keys)
    assert not chains.rings and len(chains.open) == 1
    closed, gaps, chords = close_gaps(chains, tol=0.1)
    assert (gaps, chords) == (1, 0)
    assert Polygon(closed.rings[0]).area == pytest.approx(100, abs=0.01)
    _, gaps, chords = close_gaps(chains, tol=0.01)
    assert (gaps, chords) == (0, 1)


def test_overlapping_shells_unite():
    # Two boxes overlapping in space, concatenated without a boolean: a
    # self-intersecting mesh. Nonzero winding gives their union, not a hole.
    a = trimesh.creation.box((10, 10, 10))
    b = trimesh.creation.box((10, 10, 10))
    b.apply_translation((5, 5, 0))
    p = only(slicer_of(trimesh.util.concatenate([a, b])).section(0.5).polygons)
    assert p.area == pytest.approx(175.0, abs=1e-9) and not p.interiors


def test_mesh_sphere_layers_agree_with_function_sphere_within_chordal_error():
    r = 10.0
    mesh = trimesh.creation.icosphere(4, radius=r)
    # Chordal error: how far the flat faces sink below the sphere.
    tri = mesh.triangles
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    inner = np.abs(np.einsum("ij,ij->i", n / np.linalg.norm(n, axis=1)[:, None], tri[:, 0]))
    chord = r - inner.min()
    shape = from_trimesh(mesh, "sphere")
    kw = dict(layer_height=0.4, pitch=0.05, bed=BED, workers=1)
    m_stack = slice_layers(shape, **kw)
    f_stack = slice_layers(frep.sphere(r), **kw)
    assert len(m_stack.layers) == len(f_stack.layers) == 50
    sample_err = 0.01  # the function path refines crossings to 1% of the pitch, thins 0.005
    for lm, lf in zip(m_stack.layers, f_stack.layers, strict=True):
        # Back to model coordinates (each stack is centred on its own bounds).
        pm, pf = (affinity.translate(shapely.union_all(layer.regions), -st.placement.offset[0],
                                     -st.placement.offset[1])
                  for layer, st in ((lm, m_stack), (lf, f_stack)))
        # Faces sink ``chord`` along the normal; in the plane that is
        # chord / sin(polar angle), larger near the poles.
        z = lm.z - lm.height / 2 - r
        within = chord * r / math.sqrt(r * r - z * z) + sample_err
        assert pm.difference(pf.buffer(sample_err)).is_empty
        assert pf.difference(pm.buffer(within)).is_empty
        assert 0 <= pf.area - pm.area <= pf.length * within


def test_find_z_range_is_the_exact_mesh_extent():
    mesh = trimesh.creation.icosphere(3, radius=7.3)
    shape = from_trimesh(mesh, "ball")
    assert find_z_range(shape, shape.bbox, 0.05, 0.2) == (mesh.bounds[0][2], mesh.bounds[1][2])


def test_section_dispatches_to_the_mesh_and_thins_to_the_pitch():
    shape = from_trimesh(trimesh.creation.box((10, 10, 10)), "cube")
    polys = section(shape, shape.bbox, 0.0, 0.1)
    assert only(polys).area == pytest.approx(100.0)
    assert len(polys[0].exterior.coords) == 5


def test_overlapping_shells_are_reported_with_their_layers(tmp_path):
    import trimesh

    from frep.mesh import load_mesh
    from slicer.pipeline import slice_notes
    from slicer.sample.layers import slice_layers

    a = trimesh.creation.box((10, 10, 10))
    b = trimesh.creation.box((10, 10, 10))
    b.apply_translation((5, 5, 5))
    path = tmp_path / "overlap.stl"
    trimesh.util.concatenate([a, b]).export(path)
    shape = load_mesh(path)
    stack = slice_layers(shape, layer_height=0.2, pitch=0.1, bed=(250, 210, 210))
    crossed = [layer.index for layer in stack.layers if layer.crossings]
    # The shells overlap from z = 5 to z = 10 above the bed's lowest point (5 mm up).
    assert crossed == list(range(25, 50))
    notes = slice_notes(shape, stack.layers, [], 0.45)
    assert any("self-intersecting" in n and "25-49" in n for n in notes)
    # The union is printed: two 10 x 10 squares overlapping in a 5 x 5 corner.
    assert sum(p.area for p in stack.layers[30].regions) == pytest.approx(175.0, rel=1e-6)


def test_a_clean_mesh_reports_no_crossings(tmp_path):
    import trimesh

    from frep.mesh import load_mesh
    from slicer.sample.layers import slice_layers

    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=8).export(path)
    shape = load_mesh(path)
    stack = slice_layers(shape, layer_height=0.4, pitch=0.1, bed=(250, 210, 210))
    assert not any(layer.crossings for layer in stack.layers)
