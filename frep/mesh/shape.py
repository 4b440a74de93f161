"""Triangle meshes as shapes: loading, repair, and a sparse signed-distance field."""

from __future__ import annotations

import array
import io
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

__all__ = ["FORMATS", "MAX_COORDINATE", "MAX_INSTANCES", "MAX_MODEL_BYTES", "MAX_OPEN_EDGES",
           "MAX_OPEN_HOLES", "MAX_TRIANGLES", "MeshError", "MeshRepair", "MeshShape",
           "from_trimesh", "load_mesh"]

log = logging.getLogger("frep.mesh")
log.addHandler(logging.NullHandler())  # silent unless the application configures logging

#: File suffixes read as meshes (trimesh, or the built-in 3MF reader).
FORMATS = (".stl", ".obj", ".ply", ".off", ".3mf")

#: Largest mesh file read, bytes.
MAX_BYTES = 1 << 30

#: Most triangles a mesh may have (after a 3MF build is expanded).
MAX_TRIANGLES = 5_000_000

#: Largest vertex coordinate, mm (a kilometre): beyond it a file is in the wrong units
#: or broken, and merging vertices on a fine grid would overflow its integers.
MAX_COORDINATE = 1e6

#: Edges used by one face only, and holes left open after repair, beyond which a mesh
#: is not a surface with holes but a triangle soup (sections could not be closed).
MAX_OPEN_EDGES = 100_000
MAX_OPEN_HOLES = 256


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
    _check_size(mesh, name)
    from frep.mesh.repair import repair_mesh

    report = repair_mesh(mesh, name, max_hole=max_hole, enabled=repair)
    if len(report.open_z) > MAX_OPEN_HOLES:
        raise MeshError(f"{name}: {len(report.open_z)} holes are left open after repair (at "
                        f"most {MAX_OPEN_HOLES}): not a closed surface (a triangle soup?)")
    _check_volume(mesh, name)
    for line in report.notes():
        log.warning("%s", line)
    return MeshShape.of(mesh, name, report, resolution=resolution, gap=gap)


def _check_size(mesh: Any, name: str) -> None:
    """Refuse meshes with no triangles, too many, or vertices that are not usable numbers."""
    n = len(mesh.faces)
    if n == 0:
        raise MeshError(f"{name}: the mesh has no triangles")
    if n > MAX_TRIANGLES:
        raise MeshError(f"{name}: {n} triangles, more than {MAX_TRIANGLES}")
    v = np.asarray(mesh.vertices)
    if not np.all(np.isfinite(v)):
        raise MeshError(f"{name}: the mesh has vertices that are not finite numbers")
    big = float(np.abs(v).max()) if v.size else 0.0
    if big > MAX_COORDINATE:
        raise MeshError(f"{name}: a vertex lies {big:.3g} mm from the origin, beyond "
                        f"{MAX_COORDINATE:g} mm (a kilometre): wrong units, or a broken file")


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

#: Largest 3D model part of a 3MF archive once inflated, bytes (checked as it inflates,
#: so a zip bomb stops there).
MAX_MODEL_BYTES = 512 << 20

#: Most mesh instances a 3MF build expands to (components may share sub-objects, so
#: a few levels of them reach millions).
MAX_INSTANCES = 10_000


def _read_3mf(p: Path) -> tuple[np.ndarray, np.ndarray]:
    """The triangles of a 3MF file's build items (core spec: meshes, components, transforms).

    Read with the standard library (zip and XML), streamed: the model part is
    inflated at most :data:`MAX_MODEL_BYTES`, vertices and triangles go into
    arrays as they are parsed, and the build expands to at most
    :data:`MAX_INSTANCES` meshes and :data:`MAX_TRIANGLES` triangles.
    """
    import zipfile

    try:
        with zipfile.ZipFile(p) as z:
            info = next((i for i in z.infolist() if i.filename.lower().endswith(".model")), None)
            if info is None:
                raise MeshError(f"{p.name}: a 3MF file needs a 3D model part (*.model)")
            if info.file_size > MAX_MODEL_BYTES:
                raise MeshError(f"{p.name}: the model part inflates to {info.file_size >> 20} "
                                f"MiB, more than {MAX_MODEL_BYTES >> 20} MiB")
            with z.open(info) as raw:
                model = _parse_3mf(p.name, _Bounded(raw, MAX_MODEL_BYTES, p.name))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError, RuntimeError,
            NotImplementedError, ValueError) as exc:
        # ValueError: zlib's "invalid stored block" and the like; RuntimeError: encrypted
        raise MeshError(f"{p.name}: not a readable 3MF file ({exc})") from None
    return model.expand()


class _Bounded(io.RawIOBase):
    """A stream that fails once more than ``limit`` bytes have been read from it."""

    def __init__(self, raw: Any, limit: int, name: str) -> None:
        self.raw, self.left, self.name = raw, limit, name

    def readable(self) -> bool:
        return True

    def readinto(self, buf: Any) -> int:
        data = self.raw.read(min(len(buf), self.left + 1))
        self.left -= len(data)
        if self.left < 0:
            raise MeshError(f"{self.name}: the model part inflates to more than "
                            f"{MAX_MODEL_BYTES >> 20} MiB")
        buf[:len(data)] = data
        return len(data)


@dataclass
class _Model3MF:
    """A 3MF model part: each object's mesh (vertices, triangles) and components, the build."""

    name: str
    meshes: dict[str, tuple[np.ndarray, np.ndarray]]
    components: dict[str, list[tuple[str, np.ndarray]]]
    build: list[tuple[str, np.ndarray]]

    def expand(self) -> tuple[np.ndarray, np.ndarray]:
        """All build items' triangles, components expanded, transforms applied."""
        todo = [(oid, t, 0) for oid, t in reversed(self.build)]
        parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        instances = triangles = 0
        while todo:
            oid, t, depth = todo.pop()
            if oid not in self.meshes and oid not in self.components:
                raise MeshError(f"{self.name}: the build refers to a missing object {oid!r}")
            if depth > 32:
                raise MeshError(f"{self.name}: components nest more than 32 levels deep "
                                "(an object that contains itself?)")
            if oid in self.meshes:
                instances += 1
                triangles += len(self.meshes[oid][1])
                if instances > MAX_INSTANCES or triangles > MAX_TRIANGLES:
                    raise MeshError(f"{self.name}: the build expands to more than "
                                    f"{MAX_INSTANCES} meshes or {MAX_TRIANGLES} triangles")
                v, f = self.meshes[oid]
                parts.append((v, f, t))
            for cid, ct in reversed(self.components.get(oid, [])):
                todo.append((cid, t @ ct, depth + 1))
        if not triangles:
            raise MeshError(f"{self.name}: no triangles in the file")
        verts, tris, count = [], [], 0
        for v, f, t in parts:
            verts.append(v @ t[:3, :3].T + t[:3, 3])
            tris.append(f + count)
            count += len(v)
        return np.concatenate(verts), np.concatenate(tris)


def _parse_3mf(name: str, stream: Any) -> _Model3MF:
    """Stream the XML of a 3MF model part into a :class:`_Model3MF`."""
    import xml.etree.ElementTree as ET

    meshes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    components: dict[str, list[tuple[str, np.ndarray]]] = {}
    build: list[tuple[str, np.ndarray]] = []
    verts: array.array = array.array("d")
    tris: array.array = array.array("q")
    obj: str | None = None
    open_elements: list[Any] = []
    try:
        for event, e in ET.iterparse(io.BufferedReader(stream, 1 << 16), ("start", "end")):
            tag = e.tag
            if event == "start":
                open_elements.append(e)
                if tag == f"{_NS}object":
                    obj = e.get("id", "")
                    verts, tris = array.array("d"), array.array("q")
                continue
            open_elements.pop()
            if tag == f"{_NS}vertex":
                verts.extend(_numbers(name, e, ("x", "y", "z"), float))
            elif tag == f"{_NS}triangle":
                tris.extend(_numbers(name, e, ("v1", "v2", "v3"), int))
                if len(tris) > 3 * MAX_TRIANGLES:
                    raise MeshError(f"{name}: more than {MAX_TRIANGLES} triangles")
            elif tag == f"{_NS}mesh" and obj is not None:
                v = np.frombuffer(verts, dtype=np.float64).reshape(-1, 3)
                f = np.frombuffer(tris, dtype=np.int64).reshape(-1, 3)
                if len(f) and (f.min() < 0 or f.max() >= len(v)):
                    raise MeshError(f"{name}: object {obj} has a triangle with a bad vertex "
                                    "index")
                meshes[obj] = (v, f)
            elif tag == f"{_NS}component" and obj is not None:
                components.setdefault(obj, []).append(
                    (e.get("objectid", ""), _transform(name, e.get("transform"))))
            elif tag == f"{_NS}item":
                build.append((e.get("objectid", ""), _transform(name, e.get("transform"))))
            elif tag == f"{_NS}object":
                obj = None
            if tag != f"{_NS}object":
                e.clear()  # parsed: drop it, so memory holds the arrays, not the tree
                parent = open_elements[-1] if open_elements else None
                if parent is not None and len(parent) and parent[-1] is e:
                    del parent[-1]
    except ET.ParseError as exc:
        raise MeshError(f"{name}: not a readable 3MF file ({exc})") from None
    return _Model3MF(name, meshes, components, build)


def _numbers(name: str, e: Any, keys: tuple[str, ...], kind: type) -> list[Any]:
    """The attributes ``keys`` of element ``e`` as numbers of ``kind`` (int or float)."""
    try:
        values = [kind(e.get(k, "")) for k in keys]
    except ValueError:
        got = " ".join(f'{k}="{(e.get(k) or "")[:20]}"' for k in keys)
        what = "integers" if kind is int else "numbers"
        raise MeshError(f"{name}: a {e.tag.rsplit('}', 1)[-1]} needs {', '.join(keys)} as "
                        f"{what} (got {got})") from None
    return values


def _transform(name: str, text: str | None) -> np.ndarray:
    """A 3MF transform: 12 numbers, a 3x4 matrix stored column by column of its rows."""
    t = np.eye(4)
    if text:
        try:
            v = [float(s) for s in text.split()]
        except ValueError:
            v = []
        if len(v) != 12 or not all(math.isfinite(x) for x in v):
            raise MeshError(f"{name}: a transform needs 12 finite numbers (got "
                            f"{text[:60]!r})")
        t[:3, :3] = np.array(v[:9]).reshape(3, 3).T
        t[:3, 3] = v[9:]
    return t
