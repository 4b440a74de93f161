"""STL files read exactly, binary or ASCII, with errors that say what is wrong and where."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from frep.errors import FrepError

__all__ = ["StlError", "is_binary_stl", "read_stl"]

_HEADER = 84  # 80 bytes of header, then the triangle count (uint32)
_RECORD = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_VERTEX = re.compile(rf"^\s*vertex\s+({_NUMBER})\s+({_NUMBER})\s+({_NUMBER})\s*$")


class StlError(FrepError):
    """An STL file that cannot be read; the message names the file and the place."""


def is_binary_stl(data: bytes) -> bool:
    """Whether ``data`` is exactly a binary STL: its size matches its triangle count."""
    if len(data) < _HEADER:
        return False
    count = int.from_bytes(data[80:84], "little")
    return len(data) == _HEADER + count * _RECORD.itemsize


def read_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The triangles of an STL file as (vertices (3n, 3) float64, faces (n, 3) int64).

    A binary file must hold as many triangles as its header says; an ASCII file
    (starting with ``solid``) must end each facet it begins. Vertices are not
    merged here (repair does that).
    """
    data = path.read_bytes()
    if is_binary_stl(data):
        return _triangles(np.frombuffer(data, _RECORD, offset=_HEADER)["v"], path.name)
    if data.lstrip()[:5].lower() == b"solid" and b"\0" not in data[:4096]:
        return _read_ascii(data.decode("ascii", errors="replace"), path.name)
    if len(data) >= _HEADER:
        count = int.from_bytes(data[80:84], "little")
        held = (len(data) - _HEADER) // _RECORD.itemsize
        raise StlError(f"{path.name}: truncated binary STL: the header says {count} triangles, "
                       f"the file holds {held} complete ones ({len(data)} bytes, "
                       f"{_HEADER + count * _RECORD.itemsize} expected)")
    raise StlError(f"{path.name}: not an STL file ({len(data)} bytes, shorter than a binary "
                   "STL header, and not ASCII 'solid ...')")


def _read_ascii(text: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    verts: list[tuple[float, float, float]] = []
    in_facet, line_no, facets, start = False, 0, 0, 0
    for line_no, line in enumerate(text.splitlines(), 1):
        word = line.split(None, 1)[0].lower() if line.strip() else ""
        if word == "facet":
            if in_facet and len(verts) > start:  # those vertices would join no triangle
                raise StlError(f"{name}:{line_no}: a facet starts inside facet {facets + 1}, "
                               f"after {len(verts) - start} of its vertices")
            in_facet, start = True, len(verts)
        elif word == "vertex":
            m = _VERTEX.match(line)
            if m is None or not in_facet:
                raise StlError(f"{name}:{line_no}: expected 'vertex X Y Z' inside a facet")
            verts.append((float(m.group(1)), float(m.group(2)), float(m.group(3))))
        elif word == "endfacet":
            if len(verts) - start != 3:
                raise StlError(f"{name}:{line_no}: a facet has {len(verts) - start} vertices, "
                               "not 3")
            in_facet, facets = False, facets + 1
    if in_facet:
        raise StlError(f"{name}:{line_no}: the file ends inside facet {facets + 1} (after "
                       f"{facets} complete ones): it is truncated")
    if not facets:
        raise StlError(f"{name}: an ASCII STL with no facets")
    return _triangles(np.asarray(verts, dtype=np.float64).reshape(-1, 3, 3), name)


def _triangles(tri: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    if len(tri) == 0:
        raise StlError(f"{name}: no triangles in the file")
    vertices = np.asarray(tri, dtype=np.float64).reshape(-1, 3)
    return vertices, np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)
