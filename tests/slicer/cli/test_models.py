"""Mesh files as models: every format, repairs and their reports, bad input, the CLI."""

from __future__ import annotations

import logging
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from frep.errors import FrepError
from frep.mesh import MeshError, MeshShape, load_mesh
from slicer.cli.models import ModelError, load_model
from slicer.gcode.read import read_moves
from slicer.pipeline import slice_notes
from slicer.sample.layers import slice_layers

BED = (250.0, 210.0, 210.0)


def write_3mf(path: Path, mesh: trimesh.Trimesh, offset=(0.0, 0.0, 0.0)) -> None:
    """A minimal 3MF: one mesh object used through a component, placed by a transform."""
    v = "".join(f'<vertex x="{x}" y="{y}" z="{z}"/>' for x, y, z in mesh.vertices)
    t = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in mesh.faces)
    model = (
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<model unit="millimeter" xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
        f'<resources><object id="1" type="model"><mesh><vertices>{v}</vertices>'
        f'<triangles>{t}</triangles></mesh></object>'
        '<object id="2" type="model"><components><component objectid="1"/></components></object>'
        '</resources><build>'
        f'<item objectid="2" transform="1 0 0 0 1 0 0 0 1 {offset[0]} {offset[1]} {offset[2]}"/>'
        '</build></model>')
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("[Content_Types].xml", '<?xml version="1.0"?><Types/>')
        z.writestr("3D/3dmodel.model", model)


def cube(size: float = 20.0) -> trimesh.Trimesh:
    return trimesh.creation.box((size, size, size))


def write(mesh: trimesh.Trimesh, path: Path, kind: str) -> Path:
    if kind == "3mf":
        write_3mf(path, mesh)
    elif kind == "stl-ascii":
        path.write_text(trimesh.exchange.stl.export_stl_ascii(mesh))
    elif kind == "ply-ascii":
        path.write_bytes(trimesh.exchange.ply.export_ply(mesh, encoding="ascii"))
    else:
        data = mesh.export(file_type=kind)
        path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


FORMATS = [("stl", "stl"), ("stl-ascii", "stl"), ("obj", "obj"), ("ply", "ply"),
           ("ply-ascii", "ply"), ("off", "off"), ("3mf", "3mf")]


@pytest.mark.parametrize(("kind", "suffix"), FORMATS)
def test_every_format_loads_to_the_same_cube(tmp_path, kind, suffix):
    path = write(cube(), tmp_path / f"part.{suffix}", kind)
    shape, name = load_model(str(path))
    assert isinstance(shape, MeshShape) and name == f"part.{suffix}"
    assert shape.repair.watertight and shape.repair.notes() == []
    assert shape.bbox.lo == pytest.approx((-10, -10, -10)) and shape.bbox.hi == pytest.approx((10,) * 3)
    stack = slice_layers(shape, layer_height=0.2, pitch=0.05, bed=BED, workers=1)
    assert len(stack.layers) == 100
    for layer in stack.layers[::33]:
        (p,) = layer.regions
        assert p.area == pytest.approx(400.0, abs=1e-9)
        assert p.bounds == pytest.approx((115, 95, 135, 115))  # centred on the bed


def test_3mf_build_transform_is_applied(tmp_path):
    path = tmp_path / "moved.3mf"
    write_3mf(path, cube(10), offset=(40, 0, 5))
    shape = load_mesh(path)
    assert shape.bbox.lo == pytest.approx((35, -5, 0)) and shape.bbox.hi == pytest.approx((45, 5, 10))


def test_small_hole_is_filled(tmp_path, caplog):
    mesh = trimesh.creation.icosphere(3, radius=10)
    mesh.update_faces(np.arange(len(mesh.faces)) != 7)  # drop one triangle
    path = write(mesh, tmp_path / "holed.stl", "stl")
    with caplog.at_level(logging.WARNING, logger="frep.mesh"):
        shape = load_mesh(path)
    assert shape.repair.holes_filled == 1 and shape.repair.watertight
    assert shape.mesh.is_watertight
    assert "holed.stl: filled 1 small hole" in caplog.text


def test_large_hole_is_reported_with_the_layers_it_affects(tmp_path, caplog):
    mesh = trimesh.creation.icosphere(3, radius=10)
    mesh.update_faces(mesh.triangles_center[:, 0] < 9.0)  # a big opening on the +x side
    path = write(mesh, tmp_path / "open.stl", "stl")
    with caplog.at_level(logging.WARNING, logger="frep.mesh"):
        shape = load_mesh(path, max_hole=5.0)
    (lo, hi), = shape.repair.open_z
    assert -5 < lo < -3 and 3 < hi < 5  # the opening's rim: x = 9 on a radius-10 ball
    assert "open.stl: 1 hole could not be filled" in caplog.text
    stack = slice_layers(shape, layer_height=0.5, pitch=0.05, bed=BED, workers=1)
    layers = [layer.index for layer in stack.layers if layer.open_hole]
    assert layers and all(lo <= stack.layers[i].z - 0.25 - stack.placement.offset[2] <= hi
                          for i in layers)
    notes = slice_notes(shape, stack.layers, [], 0.45)
    assert any(n.startswith("open.stl: layers ") and n.endswith("cross holes left open")
               for n in notes)
    assert len(layers) == pytest.approx((hi - lo) / 0.5, abs=1)
    # The sections there are still closed regions, cut straight across the opening.
    assert all(len(stack.layers[i].regions) == 1 for i in layers)


def test_inconsistent_winding_and_inside_out_are_fixed(tmp_path):
    mesh = trimesh.creation.icosphere(2, radius=10)
    faces = mesh.faces.copy()
    faces[::5] = faces[::5, ::-1]
    flipped = trimesh.Trimesh(mesh.vertices, faces, process=False)
    shape = load_mesh(write(flipped, tmp_path / "mixed.stl", "stl"))
    assert shape.repair.flipped_faces > 0 and shape.mesh.volume > 0
    inverted = trimesh.Trimesh(mesh.vertices, mesh.faces[:, ::-1], process=False)
    shape = load_mesh(write(inverted, tmp_path / "inverted.obj", "obj"))
    assert shape.repair.inverted and shape.mesh.volume > 0
    (p,) = shape.section_polygons(0.0)
    assert p.exterior.is_ccw and p.area > 300


@pytest.mark.parametrize(("name", "content", "message"), [
    ("empty.stl", b"", "empty.stl: the file is empty"),
    ("junk.stl", b"solid x\nthis is not an stl\n", "junk.stl: "),
    ("junk.3mf", b"PK not a zip", "junk.3mf: not a readable 3MF file"),
    ("nofaces.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "nofaces.obj: no triangles"),
    ("flat.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n", "flat.obj: the mesh has no volume"),
])
def test_bad_files_are_clear_errors(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(MeshError) as err:
        load_model(str(path))
    assert str(err.value).startswith(message)
    assert isinstance(err.value, FrepError)


def test_unknown_format_is_a_model_error(tmp_path):
    (tmp_path / "part.xyz").write_text("1 2 3\n")
    with pytest.raises(ModelError, match=r"unknown model type '.xyz'.*\.stl"):
        load_model(str(tmp_path / "part.xyz"))
    with pytest.raises(MeshError, match="part.xyz: unknown mesh format"):
        load_mesh(tmp_path / "part.xyz")


def test_cli_slices_an_stl(tmp_path):
    write(cube(20), tmp_path / "part.stl", "stl")
    r = subprocess.run([sys.executable, "-m", "slicer", "slice", "part.stl", "-o", "part.gcode",
                        "--set", "perimeters=2", "--set", "infill_density=0.2"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "100 layers" in r.stdout
    moves = read_moves((tmp_path / "part.gcode").read_text())
    outer = [m for m in moves if m.feature == "External perimeter" and m.layer == 50 and m.de > 0]
    xs = np.array([m.x for m in outer])
    ys = np.array([m.y for m in outer])
    # The external perimeter runs half an extrusion width inside the 20 mm cube.
    assert xs.max() - xs.min() == pytest.approx(ys.max() - ys.min(), abs=1e-3)
    assert 19.0 < xs.max() - xs.min() < 20.0
    assert (xs.max() + xs.min()) / 2 == pytest.approx(125, abs=0.01)


def test_cli_reports_a_bad_mesh_in_one_line(tmp_path):
    (tmp_path / "empty.stl").write_bytes(b"")
    r = subprocess.run([sys.executable, "-m", "slicer", "slice", "empty.stl"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1
    assert r.stderr.strip() == "frepslice: error: empty.stl: the file is empty"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.stl"]
