"""Triangle meshes as shapes: loading, repair, and a sparse signed-distance field."""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from frep.box import Box
from frep.errors import FrepError
from frep.shape import Shape
from frep.tape import Extern

__all__ = ["FORMATS", "MeshError", "MeshRepair", "MeshShape", "from_trimesh", "load_mesh"]

log = logging.getLogger("frep.mesh")
log.addHandler(logging.NullHandler())  # silent unless the application configures logging

#: File suffixes read as meshes (trimesh, or the built-in 3MF reader).
FORMATS = (".stl", ".obj", ".ply", ".off", ".3mf")

#: Largest mesh file read, bytes.
MAX_BYTES = 1 << 30


class MeshError(FrepError):
    """A mesh file cannot be read or holds no solid; the message starts with the file name."""


@dataclass(frozen=True)
class MeshRepair:
    """What loading changed in the mesh, and what it could not fix.

    ``open_z`` holds the z-range (model mm) of each boundary loop left open:
    sections there are closed across the gap and may be wrong.
    """

    name: str
    triangles: int
    merged_vertices: int = 0
    removed_faces: int = 0
    flipped_faces: int = 0
    inverted: bool = False
    holes_filled: int = 0
    open_z: tuple[tuple[float, float], ...] = ()
    winding_consistent: bool = True
    components: int = 1

    @property
    def watertight(self) -> bool:
        """True when no boundary loop is left open."""
        return not self.open_z

    def notes(self) -> list[str]:
        """One line per repair or remaining defect (empty for a clean mesh)."""
        out = []
        if self.removed_faces:
            faces = _count(self.removed_faces, "degenerate or duplicate face")
            out.append(f"{self.name}: removed {faces}")
        if self.flipped_faces:
            out.append(f"{self.name}: flipped {_count(self.flipped_faces, 'face')} to consistent "
                       "winding")
        if self.inverted:
            out.append(f"{self.name}: the mesh was inside out; turned it outward")
        if self.holes_filled:
            out.append(f"{self.name}: filled {_count(self.holes_filled, 'small hole')}")
        if self.open_z:
            spans = ", ".join(f"z {a:.2f}..{b:.2f}" for a, b in self.open_z)
            holes = _count(len(self.open_z), "hole")
            out.append(f"{self.name}: {holes} could not be filled ({spans} mm); "
                       "sections there are closed across the gap")
        if not self.winding_consistent:
            out.append(f"{self.name}: face winding is inconsistent; solid and holes are told "
                       "apart by nesting")
        return out


def _field(holder: MeshShape) -> Extern:
    def fn(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        return holder.distance_grid.evaluate(x, y, z)

    def bounds(xb: Any, yb: Any, zb: Any) -> tuple[np.ndarray, np.ndarray]:
        return holder.distance_grid.bounds(xb, yb, zb)

    return Extern(fn, name=f"mesh:{holder.name}", bounds=bounds)


def _count(n: int, noun: str) -> str:
    """``1 hole``, ``2 holes``: a count with its noun."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


@dataclass(frozen=True, eq=False)
class MeshShape(Shape):
    """A solid bounded by a triangle mesh.

    ``field`` estimates the signed distance (mm, positive inside) from a sparse
    grid of exact distances near the surface, built on first use; ``bbox`` is
    the mesh's exact bounds. :meth:`section_polygons` cuts the triangles
    exactly, which the slicer uses instead of sampling the field.
    Transforms give a transformed mesh; set operations give ordinary shapes.
    """

    mesh: Any = None  # trimesh.Trimesh
    name: str = "mesh"
    repair: MeshRepair | None = None
    resolution: float | None = None
    gap: float = 0.1

    @classmethod
    def of(cls, mesh: Any, name: str, repair: MeshRepair, *, resolution: float | None = None,
           gap: float = 0.1) -> MeshShape:
        """A shape for an already repaired ``mesh`` (trimesh.Trimesh)."""
        box = Box.of(mesh.bounds[0], mesh.bounds[1])
        shape = cls(None, box, mesh=mesh, name=name, repair=repair,  # type: ignore[arg-type]
                    resolution=resolution, gap=gap)
        object.__setattr__(shape, "field", _field(shape))
        return shape

    @cached_property
    def distance_grid(self) -> Any:
        """The sparse signed-distance grid (built on first evaluation)."""
        from frep.mesh.grid import SurfaceGrid

        return SurfaceGrid.build(np.asarray(self.mesh.vertices, dtype=np.float64),
                                 np.asarray(self.mesh.faces, dtype=np.int64), self.resolution)

    @cached_property
    def slicer(self) -> Any:
        """The mesh prepared for plane sections (:class:`frep.mesh.section.MeshSlicer`)."""
        from frep.mesh.section import MeshSlicer  # the slicer's geometry, needed only here

        oriented = self.repair is None or self.repair.winding_consistent
        return MeshSlicer(np.asarray(self.mesh.vertices, dtype=np.float64),
                          np.asarray(self.mesh.faces, dtype=np.int64), oriented, self.gap)

    def section_polygons(self, z: float) -> list[Any]:
        """Exact section at height ``z`` (model mm): shapely polygons, outer CCW, holes CW."""
        return self.section_at(z).polygons

    def section_at(self, z: float) -> Any:
        """Exact section at height ``z`` (model mm): a :class:`frep.mesh.section.MeshSection`
        with the polygons and the crossings of its rings (self-intersections)."""
        return self.slicer.section(z)

    def open_at(self, z: float) -> bool:
        """Whether the plane at ``z`` (model mm) crosses a hole the repair left open."""
        return self.repair is not None and any(lo <= z <= hi for lo, hi in self.repair.open_z)

    def affine(self, matrix: np.ndarray, offset: Sequence[float]) -> MeshShape:
        """The mesh moved by ``p -> matrix @ p + offset`` (winding kept outward)."""
        t = np.eye(4)
        t[:3, :3] = np.asarray(matrix, dtype=float).reshape(3, 3)
        t[:3, 3] = np.asarray(offset, dtype=float).reshape(3)
        moved = self.mesh.copy()
        moved.apply_transform(t)
        res = None if self.resolution is None else self.resolution * abs(
            np.linalg.det(t[:3, :3])) ** (1 / 3)
        return MeshShape.of(moved, self.name, self.repair or _clean(self.name, moved),
                            resolution=res, gap=self.gap)

    def bounded(self, box: Box | Sequence[Sequence[float]]) -> Shape:
        """The field alone with another box: sampled like any shape, not cut exactly."""
        return Shape(self.field, box if isinstance(box, Box) else Box.of(box[0], box[1]))


def _clean(name: str, mesh: Any) -> MeshRepair:
    return MeshRepair(name, int(len(mesh.faces)))


def load_mesh(path: str | os.PathLike[str], *, repair: bool = True, max_hole: float | None = None,
              resolution: float | None = None, gap: float = 0.1) -> MeshShape:
    """Read a mesh file (STL binary or ASCII, OBJ, PLY, OFF, 3MF) as a shape.

    Vertices are merged, degenerate and duplicate faces dropped, winding made
    consistent and outward, and holes with a perimeter up to ``max_hole`` mm
    (default: a fifth of the bounding-box diagonal) filled; what was done and
    what is left is in ``shape.repair`` and logged on ``frep.mesh``.

    Parameters
    ----------
    resolution : float, optional
        Cell size (mm) of the distance grid; default: the largest extent / 128.
    gap : float
        Gaps up to this size (mm) between section segments are closed.

    Raises
    ------
    MeshError
        Missing, empty, unreadable or unknown files, and meshes with no volume.
    """
    p = Path(path)
    name = p.name
    suffix = p.suffix.lower()
    if suffix not in FORMATS:
        raise MeshError(f"{name}: unknown mesh format {p.suffix!r} (expected "
                        f"{', '.join(FORMATS)})")
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise MeshError(f"{name}: cannot read: {exc.strerror}") from None
    if size == 0:
        raise MeshError(f"{name}: the file is empty")
    if size > MAX_BYTES:
        raise MeshError(f"{name}: the file is larger than {MAX_BYTES >> 20} MiB")
    vertices, faces = _read_3mf(p) if suffix == ".3mf" else _read_trimesh(p, suffix)
    return from_trimesh(_as_trimesh(vertices, faces), name, repair=repair, max_hole=max_hole,
                        resolution=resolution, gap=gap)


def from_trimesh(mesh: Any, name: str = "mesh", *, repair: bool = True,
                 max_hole: float | None = None, resolution: float | None = None,
                 gap: float = 0.1) -> MeshShape:
    """A shape for an in-memory ``trimesh.Trimesh`` (copied, then repaired as in load_mesh)."""
    mesh = _as_trimesh(np.asarray(mesh.vertices, dtype=np.float64),
                       np.asarray(mesh.faces, dtype=np.int64))
    if len(mesh.faces) == 0:
        raise MeshError(f"{name}: the mesh has no triangles")
    if not np.all(np.isfinite(mesh.vertices)):
        raise MeshError(f"{name}: the mesh has vertices that are not finite numbers")
    from frep.mesh.repair import repair_mesh

    report = repair_mesh(mesh, name, max_hole=max_hole, enabled=repair)
    _check_volume(mesh, name)
    for line in report.notes():
        log.warning("%s", line)
    return MeshShape.of(mesh, name, report, resolution=resolution, gap=gap)


def _check_volume(mesh: Any, name: str) -> None:
    if len(mesh.faces) == 0:
        raise MeshError(f"{name}: the mesh has no volume (every face is degenerate)")
    ext = mesh.extents
    if float(min(ext)) <= 1e-9 * max(float(max(ext)), 1e-300):
        raise MeshError(f"{name}: the mesh has no volume (it is flat: extents "
                        f"{ext[0]:g} x {ext[1]:g} x {ext[2]:g} mm)")
    with np.errstate(all="ignore"):
        volume = abs(float(mesh.volume))
    if mesh.is_watertight and not volume > 1e-9 * float(np.prod(ext)):
        raise MeshError(f"{name}: the mesh has no volume (its faces enclose nothing)")


def _as_trimesh(vertices: np.ndarray, faces: np.ndarray) -> Any:
    import trimesh

    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False, validate=False)


def _read_trimesh(p: Path, suffix: str) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    from frep.mesh.stl import StlError, is_binary_stl, read_stl

    if suffix == ".stl":
        try:
            return read_stl(p)
        except StlError as exc:
            raise MeshError(str(exc)) from None
    with p.open("rb") as f:
        head = f.read(1 << 16)
    if suffix in (".obj", ".off") and b"\0" in head:
        hint = " (it is a binary STL: name it .stl)" if is_binary_stl(p.read_bytes()) else ""
        raise MeshError(f"{p.name}: not a text {suffix[1:].upper()} file: it holds binary "
                        f"data{hint}")
    try:
        loaded = trimesh.load_mesh(str(p), file_type=suffix[1:], process=False)
    except Exception as exc:  # noqa: BLE001 - trimesh's readers raise anything on bad input
        raise MeshError(f"{p.name}: not a readable {suffix[1:].upper()} mesh "
                        f"({type(exc).__name__}: {exc})") from None
    vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64)
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64)
    if len(faces) == 0:
        raise MeshError(f"{p.name}: no triangles in the file")
    return vertices, faces


_NS = "{http://schemas.microsoft.com/3dmanufacturing/core/2015/02}"


def _read_3mf(p: Path) -> tuple[np.ndarray, np.ndarray]:
    """The triangles of a 3MF file's build items (core spec: meshes, components, transforms).

    Read with the standard library (zip and XML), so no extra dependency.
    """
    import xml.etree.ElementTree as ET
    import zipfile

    try:
        with zipfile.ZipFile(p) as z:
            model = next((n for n in z.namelist() if n.lower().endswith(".model")), None)
            if model is None:
                raise MeshError(f"{p.name}: a 3MF file needs a 3D model part (*.model)")
            root = ET.fromstring(z.read(model))
    except (zipfile.BadZipFile, ET.ParseError, OSError) as exc:
        raise MeshError(f"{p.name}: not a readable 3MF file ({exc})") from None
    objects = {o.get("id"): o for o in root.iter(f"{_NS}object")}
    verts: list[np.ndarray] = []
    tris: list[np.ndarray] = []
    count = 0

    def emit(obj_id: str | None, t: np.ndarray, depth: int) -> None:
        nonlocal count
        obj = objects.get(obj_id)
        if obj is None or depth > 32:
            raise MeshError(f"{p.name}: build refers to a missing object {obj_id!r}")
        mesh = obj.find(f"{_NS}mesh")
        if mesh is not None:
            v = np.array([[float(e.get(k, "nan")) for k in "xyz"]
                          for e in mesh.iter(f"{_NS}vertex")], dtype=np.float64).reshape(-1, 3)
            f = np.array([[int(e.get(k, "-1")) for k in ("v1", "v2", "v3")]
                          for e in mesh.iter(f"{_NS}triangle")], dtype=np.int64).reshape(-1, 3)
            if len(f) and (f.min() < 0 or f.max() >= len(v)):
                raise MeshError(f"{p.name}: object {obj_id} has a triangle with a bad vertex index")
            verts.append(v @ t[:3, :3].T + t[:3, 3])
            tris.append(f + count)
            count += len(v)
        for comp in obj.iter(f"{_NS}component"):
            emit(comp.get("objectid"), t @ _transform(comp.get("transform")), depth + 1)

    build = root.find(f"{_NS}build")
    for item in (build if build is not None else []):
        emit(item.get("objectid"), _transform(item.get("transform")), 0)
    if not tris or count == 0:
        raise MeshError(f"{p.name}: no triangles in the file")
    return np.concatenate(verts), np.concatenate(tris)


def _transform(text: str | None) -> np.ndarray:
    """A 3MF transform: 12 numbers, a 3x4 matrix stored column by column of its rows."""
    t = np.eye(4)
    if text:
        v = [float(s) for s in text.split()]
        if len(v) != 12 or not all(math.isfinite(x) for x in v):
            raise MeshError(f"bad 3MF transform {text!r}")
        t[:3, :3] = np.array(v[:9]).reshape(3, 3).T
        t[:3, 3] = v[9:]
    return t

