"""STL files read exactly; broken ones say what is wrong and where."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from frep.mesh import MeshError, load_mesh
from frep.mesh.stl import StlError, is_binary_stl, read_stl


@pytest.fixture()
def ball(tmp_path):
    mesh = trimesh.creation.icosphere(2, radius=10)
    path = tmp_path / "ball.stl"
    mesh.export(path)
    return mesh, path


def test_binary_and_ascii_give_the_same_triangles(ball, tmp_path):
    mesh, path = ball
    ascii_path = tmp_path / "ascii.stl"
    ascii_path.write_text(trimesh.exchange.stl.export_stl_ascii(mesh))
    vb, fb = read_stl(path)
    va, fa = read_stl(ascii_path)
    assert len(fb) == len(mesh.faces) == len(fa)
    np.testing.assert_allclose(vb[fb], mesh.vertices[mesh.faces], atol=1e-5)  # float32 file
    np.testing.assert_allclose(va[fa], vb[fb], atol=1e-5)


def test_a_truncated_binary_stl_says_how_much_is_there(ball, tmp_path):
    _, path = ball
    data = path.read_bytes()
    cut = tmp_path / "cut.stl"
    cut.write_bytes(data[: 84 + 50 * 100 + 17])
    with pytest.raises(MeshError, match=r"truncated binary STL: the header says 320 triangles, "
                                         r"the file holds 100 complete ones"):
        load_mesh(cut)


def test_a_truncated_ascii_stl_names_the_line_and_facet(ball, tmp_path):
    mesh, _ = ball
    lines = trimesh.exchange.stl.export_stl_ascii(mesh).splitlines()
    cut = tmp_path / "cut.stl"
    cut.write_text("\n".join(lines[: 1 + 7 * 209 + 3]))  # 209 facets, then half of one
    with pytest.raises(StlError, match=r"cut.stl:\d+: the file ends inside facet 210 "
                                       r"\(after 209 complete ones\)"):
        read_stl(cut)


def test_a_binary_stl_named_obj_is_told_so(ball, tmp_path):
    _, path = ball
    assert is_binary_stl(path.read_bytes())
    wrong = tmp_path / "ball.obj"
    wrong.write_bytes(path.read_bytes())
    with pytest.raises(MeshError, match=r"not a text OBJ file.*binary STL: name it \.stl"):
        load_mesh(wrong)


def test_a_facet_with_four_vertices_is_refused(tmp_path):
    bad = tmp_path / "quad.stl"
    bad.write_text("solid q\nfacet normal 0 0 1\nouter loop\n" + "vertex 0 0 0\n" * 4
                   + "endloop\nendfacet\nendsolid q\n")
    with pytest.raises(StlError, match="quad.stl:9: a facet has 4 vertices, not 3"):
        read_stl(bad)
