"""Mesh export: closed meshes with the right volume, defect reports, the CLI command."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pytest
import trimesh

from frep.primitives import box, sphere, torus
from frep.shape import Shape
from slicer.cli.mesh import add_commands, export_mesh
from slicer.errors import SlicingError

CASES = {
    "sphere": (sphere(10.0), 4 / 3 * math.pi * 1000),
    "torus": (torus(15.0, 5.0), 2 * math.pi**2 * 15 * 25),
    "box": (box((20.0, 10.0, 6.0)), 1200.0 * 0.98),  # marching cubes chamfers the edges
}

#: A 20 mm cube less a ball of radius 13: 8000 minus the ball less its six caps of height 3.
CSG_VOLUME = 8000 - (4 / 3 * math.pi * 13**3 - 6 * math.pi * 9 * (39 - 3) / 3)


@pytest.mark.parametrize("name", sorted(CASES))
def test_export_is_watertight_with_the_right_volume(name: str, tmp_path: Path) -> None:
    shape, volume = CASES[name]
    out = tmp_path / f"{name}.stl"
    report = export_mesh(shape, out, 0.5)
    assert report.watertight and report.winding_consistent and not report.problems()
    assert report.components == 1 and report.degenerate == 0
    if volume is not None:
        assert report.volume == pytest.approx(volume, rel=0.02)
    loaded = trimesh.load(out)
    assert len(loaded.faces) == report.triangles
    assert loaded.volume > 0  # outward normals
    assert not list(tmp_path.glob(".*.tmp"))  # the temporary file was renamed


def test_a_mesh_that_loses_the_solids_thin_parts_is_a_defect(tmp_path: Path) -> None:
    csg = box((20.0, 20.0, 20.0)) - sphere(13.0)  # edges that taper to nothing
    coarse = export_mesh(csg, tmp_path / "coarse.stl", 0.5)
    assert coarse.solid_volume == pytest.approx(CSG_VOLUME, rel=0.015)
    assert coarse.watertight and coarse.volume < 0.9 * CSG_VOLUME
    assert any("of the solid's volume" in p and "finer --resolution" in p
               for p in coarse.problems())
    fine = export_mesh(csg, tmp_path / "fine.stl", 0.25)
    assert abs(fine.volume / CSG_VOLUME - 1) < 0.1 and not fine.problems()


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".off"])
def test_the_suffix_names_the_format_written(tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"ball{suffix}"
    report = export_mesh(sphere(5.0), out, 0.5)
    loaded = trimesh.load(out, file_type=suffix[1:])
    assert len(loaded.faces) == report.triangles


def test_an_unknown_suffix_is_refused_before_any_work(tmp_path: Path) -> None:
    with pytest.raises(SlicingError, match=r"unknown mesh format '\.xyz'"):
        export_mesh(sphere(5.0), tmp_path / "ball.xyz", 0.5)
    assert list(tmp_path.iterdir()) == []


def test_two_pieces_are_reported(tmp_path: Path) -> None:
    report = export_mesh(sphere(3.0) | sphere(3.0, (10, 0, 0)), tmp_path / "two.stl", 0.4)
    assert report.components == 2 and report.watertight


def test_errors(tmp_path: Path) -> None:
    with pytest.raises(SlicingError, match="unbounded"):
        export_mesh(Shape(sphere(1.0).field), tmp_path / "x.stl", 0.5)
    with pytest.raises(SlicingError, match="empty"):
        export_mesh(sphere(1.0).translate(50, 0, 0).bounded(((0, 0, 0), (5, 5, 5))),
                    tmp_path / "x.stl", 0.5)
    with pytest.raises(SlicingError, match="folder"):
        export_mesh(sphere(5.0), tmp_path / "missing" / "x.stl", 0.5)
    with pytest.raises(ValueError, match="resolution"):
        export_mesh(sphere(5.0), tmp_path / "x.stl", 0.0)


def test_mesh_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser(prog="frepslice")
    add_commands(parser.add_subparsers(dest="command"))
    out = tmp_path / "sphere.stl"
    args = parser.parse_args(["mesh", "gallery:sphere", "-o", str(out), "--resolution", "0.6"])
    assert args.func(args) == 0
    assert out.is_file() and "watertight" in capsys.readouterr().out
