"""Mend a loaded triangle mesh: merge, drop bad faces, fix winding, fill small holes."""

from __future__ import annotations

from typing import Any

import numpy as np

from frep.mesh.shape import MAX_OPEN_EDGES, MeshError, MeshRepair

__all__ = ["boundary_loops", "open_edge_count", "repair_mesh"]


def open_edge_count(faces: np.ndarray) -> int:
    """How many edges of ``faces`` (F, 3) belong to one face only."""
    return len(_lone_edges(faces))


def _lone_edges(faces: np.ndarray) -> np.ndarray:
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    nv = int(faces.max()) + 1 if len(faces) else 0
    und = np.minimum(edges[:, 0], edges[:, 1]) * nv + np.maximum(edges[:, 0], edges[:, 1])
    _, inv, counts = np.unique(und, return_inverse=True, return_counts=True)
    return edges[counts[inv.reshape(-1)] == 1]


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Loops of edges used by one face only, as vertex indices in face-winding order.

    Parameters
    ----------
    faces : (F, 3) int

    Returns
    -------
    list of (k,) int64
        Each loop's vertices; the edge ``loop[i] -> loop[i + 1]`` runs as in its face.
    """
    lone = _lone_edges(faces)
    if len(lone) == 0:
        return []
    nxt: dict[int, list[int]] = {}
    for a, b in lone.tolist():
        nxt.setdefault(a, []).append(b)
    loops = []
    # Start vertices in a fixed list: taking the next key of a dict that is being
    # emptied rescans its deleted slots each time (quadratic in the loop count).
    for start in list(nxt):
        while start in nxt:  # a vertex on two loops starts both
            loops.append(_walk_loop(nxt, start))
    return loops


def _walk_loop(nxt: dict[int, list[int]], start: int) -> np.ndarray:
    """Follow lone edges from ``start`` until back at it (or stuck), using them up."""
    loop = [start]
    v = start
    while True:
        outs = nxt.get(v)
        if not outs:
            break
        w = outs.pop()
        if not outs:
            del nxt[v]
        if w == start:
            break
        loop.append(w)
        v = w
    return np.array(loop, dtype=np.int64)


def _fill(mesh: Any, loops: list[np.ndarray], max_hole: float) -> tuple[int, list[np.ndarray]]:
    """Close loops with a perimeter up to ``max_hole`` by a fan from their centroid."""
    v = np.asarray(mesh.vertices)
    new_v, new_f, left = [], [], []
    n = len(v)
    for loop in loops:
        pts = v[loop]
        perim = float(np.linalg.norm(pts - np.roll(pts, -1, axis=0), axis=1).sum())
        if len(loop) < 3 or perim > max_hole:
            left.append(loop)
            continue
        c = n + len(new_v)
        new_v.append(pts.mean(axis=0))
        a, b = loop, np.roll(loop, -1)
        # The boundary edge a -> b is wound by its face; the patch runs it back.
        new_f.append(np.column_stack((b, a, np.full(len(loop), c))))
    if new_f:
        mesh.vertices = np.vstack((v, np.array(new_v)))
        mesh.faces = np.vstack((np.asarray(mesh.faces), *new_f))
    return len(new_f), left


def repair_mesh(mesh: Any, name: str, *, max_hole: float | None = None,
                enabled: bool = True) -> MeshRepair:
    """Repair ``mesh`` (trimesh.Trimesh) in place and say what was done.

    Coincident vertices are always merged (sections chain on shared vertices);
    with ``enabled`` also: degenerate and duplicate faces dropped, winding made
    consistent, holes up to ``max_hole`` mm of perimeter filled (default: a
    fifth of the bounding-box diagonal), every closed body turned outward.
    """
    import trimesh

    n0 = len(mesh.vertices)
    mesh.merge_vertices()
    merged = n0 - len(mesh.vertices)
    lone = open_edge_count(np.asarray(mesh.faces))
    if lone > MAX_OPEN_EDGES:  # before walking (and trying to fill) every one of its holes
        raise MeshError(f"{name}: {lone} edges belong to one triangle only (at most "
                        f"{MAX_OPEN_EDGES}): not a closed surface (a triangle soup?)")
    if not enabled:
        loops = boundary_loops(np.asarray(mesh.faces))
        return _report(mesh, name, merged, 0, 0, False, 0, loops)
    f0 = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    removed = f0 - len(mesh.faces)
    if len(mesh.faces) == 0:
        return _report(mesh, name, merged, removed, 0, False, 0, [])
    before = np.asarray(mesh.faces).copy()
    trimesh.repair.fix_winding(mesh)
    flipped = int(np.count_nonzero(np.any(np.asarray(mesh.faces) != before, axis=1)))
    diag = float(np.linalg.norm(mesh.extents))
    filled, left = _fill(mesh, boundary_loops(np.asarray(mesh.faces)),
                         0.2 * diag if max_hole is None else max_hole)
    inverted = False
    with np.errstate(all="ignore"):  # a flat mesh has zero volume: refused by the caller
        volume = float(mesh.volume)
    if mesh.is_winding_consistent and volume < 0:
        mesh.invert()
        inverted = True
    return _report(mesh, name, merged, removed, flipped, inverted, filled, left)


def _report(mesh: Any, name: str, merged: int, removed: int, flipped: int, inverted: bool,
            filled: int, left: list[np.ndarray]) -> MeshRepair:
    vz = np.asarray(mesh.vertices)[:, 2]
    open_z = tuple((float(vz[loop].min()), float(vz[loop].max())) for loop in left)
    consistent = bool(mesh.is_winding_consistent) if len(mesh.faces) else True
    return MeshRepair(name, int(len(mesh.faces)), merged, removed, flipped, inverted, filled,
                      open_z, consistent, int(mesh.body_count) if len(mesh.faces) else 0)
