"""Mesh files written to break the reader: every one a MeshError naming the file, quickly."""

from __future__ import annotations

import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from frep.mesh import MeshError, load_mesh
from frep.mesh import shape as mesh_shape

NS = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
CUBE_V = [(0, 0, 0), (10, 0, 0), (10, 10, 0), (0, 10, 0),
          (0, 0, 10), (10, 0, 10), (10, 10, 10), (0, 10, 10)]
CUBE_F = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4),
          (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]


def cube(oid: int = 1, vertex: str = "", triangle: str = "") -> str:
    vs = "".join(f'<vertex x="{a}" y="{b}" z="{c}"/>' for a, b, c in CUBE_V)
    ts = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in CUBE_F)
    if vertex:
        vs = vs.replace('x="10"', vertex, 1)
    if triangle:
        ts = ts.replace('v1="0"', triangle, 1)
    return (f'<object id="{oid}" type="model"><mesh><vertices>{vs}</vertices>'
            f'<triangles>{ts}</triangles></mesh></object>')


def write_3mf(path: Path, objects: str, build: str) -> Path:
    xml = (f'<?xml version="1.0"?><model unit="millimeter" xmlns="{NS}"><resources>'
           f'{objects}</resources><build>{build}</build></model>')
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("3D/3dmodel.model", xml)
    return path


def load_fails(path: Path, message: str) -> None:
    start = time.monotonic()
    with pytest.raises(MeshError, match=message) as err:
        load_mesh(path)
    assert str(err.value).startswith(path.name) and "\n" not in str(err.value)
    assert time.monotonic() - start < 10


def test_a_good_3mf_still_loads(tmp_path: Path) -> None:
    shape = load_mesh(write_3mf(tmp_path / "cube.3mf", cube(), '<item objectid="1"/>'))
    assert shape.repair.triangles == 12 and shape.bbox.size == (10.0, 10.0, 10.0)


@pytest.mark.parametrize("vertex, triangle, message", [
    ('x="abc"', "", r'a vertex needs x, y, z as numbers \(got x="abc"'),
    ('q="1"', "", r'a vertex needs x, y, z as numbers \(got x=""'),
    ("", 'v1="x"', r'a triangle needs v1, v2, v3 as integers \(got v1="x"'),
    ("", 'v1="1.5"', r"a triangle needs v1, v2, v3 as integers"),
    ("", 'v1="99"', r"object 1 has a triangle with a bad vertex index"),
])
def test_3mf_attributes_that_are_not_numbers(tmp_path: Path, vertex: str, triangle: str,
                                             message: str) -> None:
    load_fails(write_3mf(tmp_path / "bad.3mf", cube(vertex=vertex, triangle=triangle),
                         '<item objectid="1"/>'), message)


@pytest.mark.parametrize("transform", ["1 0 0 0 1 0 0 0 1 abc 0 0", "1 0 0 0 1 0 0 0 1 nan 0 0",
                                       "1 0 0", "1 0 0 0 1 0 0 0 1 0 0 0 5"])
def test_3mf_bad_transforms(tmp_path: Path, transform: str) -> None:
    load_fails(write_3mf(tmp_path / "t.3mf", cube(), f'<item objectid="1" transform="{transform}"/>'),
               r"a transform needs 12 finite numbers")


def test_3mf_components_shared_thirty_levels_deep_are_capped(tmp_path: Path) -> None:
    levels = "".join(
        f'<object id="{i}" type="model"><components><component objectid="{i - 1}"/>'
        f'<component objectid="{i - 1}" transform="1 0 0 0 1 0 0 0 1 {10 * i} 0 0"/>'
        f"</components></object>" for i in range(2, 32))
    load_fails(write_3mf(tmp_path / "deep.3mf", cube() + levels, '<item objectid="31"/>'),
               r"the build expands to more than 10000 meshes")


def test_3mf_a_component_cycle(tmp_path: Path) -> None:
    cycle = '<object id="2" type="model"><components><component objectid="2"/></components></object>'
    load_fails(write_3mf(tmp_path / "cycle.3mf", cube() + cycle, '<item objectid="2"/>'),
               r"components nest more than 32 levels deep")


def test_3mf_missing_objects_and_parts(tmp_path: Path) -> None:
    load_fails(write_3mf(tmp_path / "m.3mf", cube(), '<item objectid="7"/>'),
               r"the build refers to a missing object '7'")
    empty = tmp_path / "e.3mf"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "no model here")
    load_fails(empty, r"needs a 3D model part")


def test_3mf_zip_bomb_is_refused_before_it_inflates(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(mesh_shape, "MAX_MODEL_BYTES", 1 << 20)
    objects = " " * (4 << 20) + cube()  # 4 MiB of padding, a few kB compressed
    path = write_3mf(tmp_path / "bomb.3mf", objects, '<item objectid="1"/>')
    assert path.stat().st_size < 64 << 10
    load_fails(path, r"the model part inflates to 4 MiB, more than 1 MiB")


def test_3mf_a_header_that_lies_about_the_size_inflates_no_further(tmp_path: Path) -> None:
    path = write_3mf(tmp_path / "liar.3mf", " " * (8 << 20) + cube(), '<item objectid="1"/>')
    data = bytearray(path.read_bytes())
    small = (1000).to_bytes(4, "little")
    local = data.find(b"PK\x03\x04")
    central = data.find(b"PK\x01\x02")
    data[local + 22:local + 26] = small  # uncompressed size, local header
    data[central + 24:central + 28] = small  # and central directory
    path.write_bytes(bytes(data))
    load_fails(path, r"liar.3mf: ")


def test_vertices_absurdly_far_are_refused(tmp_path: Path) -> None:
    ball = trimesh.creation.icosphere(3, 10)
    far = np.random.default_rng(1).uniform(0, 1, (10, 3, 3)) * 1e30
    v = np.vstack([ball.vertices, far.reshape(-1, 3)])
    f = np.vstack([ball.faces, np.arange(30).reshape(-1, 3) + len(ball.vertices)])
    path = tmp_path / "far.stl"
    trimesh.Trimesh(vertices=v, faces=f, process=False).export(path)
    load_fails(path, r"a vertex lies 9.\d+e\+29 mm from the origin, beyond 1e\+06 mm")


def test_a_triangle_soup_is_refused(tmp_path: Path) -> None:
    tri = np.random.default_rng(1).uniform(0, 20, (3000, 3, 3))
    path = tmp_path / "soup.stl"
    trimesh.Trimesh(vertices=tri.reshape(-1, 3), faces=np.arange(9000).reshape(-1, 3),
                    process=False).export(path)
    load_fails(path, r"3000 holes are left open after repair \(at most 256\): not a closed "
                     r"surface \(a triangle soup\?\)")


def test_a_large_soup_is_refused_before_its_holes_are_walked(tmp_path: Path) -> None:
    tri = np.random.default_rng(2).uniform(0, 50, (40_000, 3, 3))
    path = tmp_path / "soup.stl"
    trimesh.Trimesh(vertices=tri.reshape(-1, 3), faces=np.arange(120_000).reshape(-1, 3),
                    process=False).export(path)
    load_fails(path, r"120000 edges belong to one triangle only \(at most 100000\)")
