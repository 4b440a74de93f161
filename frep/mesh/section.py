"""Exact plane sections of triangle meshes: vectorised cuts, segments chained into rings."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import unary_union

from frep.contours import rings_to_polygons

__all__ = ["MeshSection", "MeshSlicer", "chain_segments", "close_gaps", "cut_segments",
           "ring_crossings", "rings_by_winding"]

log = logging.getLogger("frep.mesh")

#: Triangle z-intervals are bucketed in this many bins, so a plane only looks
#: at the triangles of its bin instead of the whole mesh.
BINS = 512
#: Grid (mm) an overlay of section rings falls back to when GEOS cannot decide the exact
#: one (slivers of 1e-30 mm): far below any printer's resolution.
OVERLAY_GRID = 1e-6


def cut_segments(vertices: np.ndarray, faces: np.ndarray, z: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments where the plane ``z`` cuts the triangles ``faces``, all at once.

    A vertex exactly on the plane counts as above it (the plane is moved down
    by an infinitesimal), so every crossing triangle gives one segment and
    neighbours share the crossing bit for bit: a closed mesh gives closed loops
    whatever lies on the plane. Segments run with the solid on their left for
    outward-wound faces.

    Parameters
    ----------
    vertices : (V, 3) float64
    faces : (F, 3) int
        Triangles to cut (any subset of the mesh).
    z : float

    Returns
    -------
    points : (m, 2, 2) float64
        Start and end of each segment (zero-length ones dropped).
    keys : (m, 2) int64
        Identity of each end: the cut edge (below, above vertex) or the vertex on
        the plane; equal keys are the same point.
    faces_cut : (m,) int
        Row of ``faces`` each segment came from.
    """
    nv = len(vertices)
    vz = vertices[:, 2]
    above = vz[faces] >= z  # (F, 3)
    count = above.sum(axis=1)
    sel = np.flatnonzero((count == 1) | (count == 2))
    tri = faces[sel]
    a = above[sel]
    a_next = np.roll(a, -1, axis=1)
    # Walking the face's winding, the edge that goes down through the plane
    # starts the segment and the edge that comes back up ends it.
    k_down = np.argmax(a & ~a_next, axis=1)
    k_up = np.argmax(~a & a_next, axis=1)
    rows = np.arange(len(sel))
    ends = []
    keys = []
    for k, down in ((k_down, True), (k_up, False)):
        v0 = tri[rows, k]
        v1 = tri[rows, (k + 1) % 3]
        lo, hi = (v1, v0) if down else (v0, v1)  # lo below, hi above (or on) the plane
        p_lo, p_hi = vertices[lo], vertices[hi]
        t = (z - p_lo[:, 2]) / (p_hi[:, 2] - p_lo[:, 2])
        xy = p_lo[:, :2] + t[:, None] * (p_hi[:, :2] - p_lo[:, :2])
        on = p_hi[:, 2] == z
        xy[on] = p_hi[on, :2]  # exactly the vertex, not a rounded interpolation
        ends.append(xy)
        keys.append(np.where(on, hi.astype(np.int64),
                             nv + lo.astype(np.int64) * nv + hi.astype(np.int64)))
    pts = np.stack(ends, axis=1)
    key = np.stack(keys, axis=1)
    keep = key[:, 0] != key[:, 1]
    return pts[keep], key[keep], sel[keep]


@dataclass(frozen=True)
class Chains:
    """Segments chained: closed rings, and open chains whose ends met nothing.

    ``forward`` tells, per ring, whether it runs along its segments' direction
    (solid on the left) for most of its length.
    """

    rings: list[np.ndarray]
    forward: list[bool]
    open: list[np.ndarray]
    open_forward: list[int] = field(default_factory=list)  # segments along minus against


def chain_segments(points: np.ndarray, keys: np.ndarray) -> Chains:
    """Chain segments that share end keys into rings (and open chains).

    Ends are matched without regard to direction, so inconsistent winding
    still chains; where more than two segments meet at a point they are paired
    in key order.

    Parameters
    ----------
    points : (m, 2, 2) float64
    keys : (m, 2) int64
    """
    m = len(points)
    if m == 0:
        return Chains([], [], [], [])
    flat = np.concatenate((keys[:, 0], keys[:, 1]))  # end e: segment e % m, side e // m
    order = np.argsort(flat, kind="stable")
    sk = flat[order]
    partner = np.full(2 * m, -1, dtype=np.int64)
    same = sk[1:] == sk[:-1]
    # Pair runs of equal keys two by two: positions 0-1, 2-3, ... within a run.
    run_start = np.concatenate(([True], ~same))
    first = np.flatnonzero(run_start)
    pos = np.arange(2 * m) - first[np.cumsum(run_start) - 1]
    lead = pos % 2 == 0
    lead[:-1] &= same
    lead[-1] = False
    i = np.flatnonzero(lead)
    partner[order[i]] = order[i + 1]
    partner[order[i + 1]] = order[i]
    xy = np.concatenate((points[:, 0], points[:, 1]))
    return _walk(m, partner.tolist(), xy)


def _walk(m: int, partner: list[int], xy: np.ndarray) -> Chains:
    """Follow ``partner`` links end to end; one pass over the segments."""
    seen = bytearray(m)
    rings: list[np.ndarray] = []
    forward: list[bool] = []
    opened: list[np.ndarray] = []
    opened_fwd: list[int] = []
    for s0 in range(m):
        if seen[s0]:
            continue
        seen[s0] = 1
        path = [s0, s0 + m]  # ends visited in order
        fwd = 1
        e = s0 + m
        closed = False
        while True:
            p = partner[e]
            if p < 0:
                break
            s = p % m
            if s == s0:
                closed = True
                break
            seen[s] = 1
            out = p + m if p < m else p - m
            fwd += 1 if p < m else -1
            path.append(out)
            e = out
        if closed:
            ring = xy[path[1:]]
            rings.append(np.vstack((ring, ring[:1])))
            forward.append(fwd >= 0)
            continue
        back: list[int] = []  # the chain's other half, from the first segment's start
        e = s0
        while True:
            p = partner[e]
            if p < 0 or seen[p % m]:
                break
            s = p % m
            seen[s] = 1
            out = p + m if p < m else p - m
            fwd += 1 if p >= m else -1
            back.append(out)
            e = out
        opened.append(xy[back[::-1] + path])
        opened_fwd.append(fwd)
    return Chains(rings, forward, opened, opened_fwd)


def close_gaps(chains: Chains, tol: float) -> tuple[Chains, int, int]:
    """Join open chains end to end: across gaps up to ``tol`` mm, then across openings.

    Ends closer than ``tol`` are joined nearest first (gaps). Ends still free
    are then joined nearest first between different groups of chains, and each
    group's last two ends to each other (chords: straight cuts across a hole
    the mesh left open, so the layer keeps a closed region; the caller reports
    them). Returns the chains, all closed, and the counts of gaps and chords.
    """
    if not chains.open:
        return chains, 0, 0
    parts = chains.open
    ends = np.array([[c[0], c[-1]] for c in parts]).reshape(-1, 2)  # end 2i: head of i
    d = np.linalg.norm(ends[:, None] - ends[None], axis=2)
    np.fill_diagonal(d, np.inf)
    link = [-1] * len(ends)
    group = list(range(len(parts)))

    def find(i: int) -> int:
        while group[i] != i:
            group[i] = group[group[i]]
            i = group[i]
        return i

    # Every pair of ends, nearest first (ties in row order): sorted by numpy, walked
    # only as far as needed.
    ia, ib = np.triu_indices(len(ends), 1)
    order = np.argsort(d[ia, ib], kind="stable")
    pairs = np.column_stack((ia[order], ib[order])).tolist()
    near = int(np.searchsorted(d[ia, ib][order], tol, side="right"))
    gaps = chords = 0
    groups = len(parts)
    for a, b in pairs[:near]:  # gaps first, any chains
        if link[a] < 0 and link[b] < 0:
            link[a], link[b] = b, a
            if find(a // 2) != find(b // 2):
                groups -= 1
            group[find(a // 2)] = find(b // 2)
            gaps += 1
    for a, b in pairs:  # then across openings, joining separate groups
        if groups == 1:
            break
        if link[a] < 0 and link[b] < 0 and find(a // 2) != find(b // 2):
            link[a], link[b] = b, a
            group[find(a // 2)] = find(b // 2)
            groups -= 1
            chords += 1
    free = [e for e in range(len(ends)) if link[e] < 0]
    for a, b in zip(free[::2], free[1::2], strict=True):  # one group left: close it
        link[a], link[b] = b, a
        chords += 1
    rings, fwd = list(chains.rings), list(chains.forward)
    used = [False] * len(parts)
    for start in range(len(parts)):
        if used[start]:
            continue
        e = 2 * start
        seq: list[np.ndarray] = []
        along = 0
        while not used[e // 2]:
            c = e // 2
            used[c] = True
            seq.append(parts[c] if e % 2 == 0 else parts[c][::-1])
            along += chains.open_forward[c] * (1 if e % 2 == 0 else -1)
            e = link[e ^ 1]
        ring = np.vstack(seq)
        rings.append(np.vstack((ring, ring[:1])))
        fwd.append(along >= 0)
    return Chains(rings, fwd, [], []), gaps, chords


def rings_by_winding(rings: list[np.ndarray]) -> list[Polygon]:
    """Regions where the rings' winding number is positive, ring orientation kept.

    Rings are applied largest first: counter-clockwise ones add area, clockwise
    ones remove it. For disjoint nested rings this is the even-odd nesting;
    overlapping shells (a self-intersecting mesh) are united instead of
    cancelling.
    """
    polys = []
    for ring in rings:
        p = Polygon(ring)
        area = shapely.area(p)
        signed = _signed_area(ring)
        if area <= 0 or signed == 0:
            continue
        if not p.is_valid:
            p = shapely.make_valid(p)
        polys.append((abs(signed), signed > 0, p))
    polys.sort(key=lambda t: -t[0])
    acc = MultiPolygon()
    i = 0
    while i < len(polys):
        j = i
        while j < len(polys) and polys[j][1] == polys[i][1]:
            j += 1
        acc = _overlay(acc, [p for _, _, p in polys[i:j]], add=polys[i][1])
        i = j
    out = [g for g in getattr(acc, "geoms", [acc]) if isinstance(g, Polygon) and g.area > 0]
    return [orient(p, sign=1.0) for p in out]


def _overlay(acc: shapely.Geometry, group: list[Polygon], add: bool) -> shapely.Geometry:
    """``acc`` united with (``add``) or less the union of ``group``; on a grid of
    :data:`OVERLAY_GRID` if nearly degenerate rings defeat the exact overlay."""
    try:
        united = unary_union(group)
        return acc.union(united) if add else acc.difference(united)
    except shapely.errors.GEOSException:
        united = shapely.union_all(group, grid_size=OVERLAY_GRID)
        return (acc.union(united, grid_size=OVERLAY_GRID) if add
                else acc.difference(united, grid_size=OVERLAY_GRID))


def ring_crossings(rings: list[np.ndarray]) -> int:
    """How many rings cross themselves or another ring.

    Sections of a closed, non-self-intersecting mesh are disjoint simple rings;
    any crossing means overlapping or self-penetrating shells at that height.
    """
    lines = [shapely.LineString(r) for r in rings]
    if not lines:
        return 0
    bad = {i for i, ln in enumerate(lines) if not ln.is_simple}
    tree = shapely.STRtree(lines)
    a, b = tree.query(lines, predicate="intersects")
    bad.update(int(i) for i, j in zip(a, b, strict=True) if i != j)
    return len(bad)


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return float(0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


@dataclass(frozen=True)
class MeshSection:
    """One plane's section: regions, and what had to be mended to get them."""

    polygons: list[Polygon]
    gaps_closed: int = 0
    open_chains: int = 0
    crossings: int = 0  # rings that cross themselves or another: the mesh self-intersects


@dataclass(frozen=True, eq=False)
class MeshSlicer:
    """A mesh prepared for many plane sections: triangles bucketed by z.

    ``oriented``: faces are consistently wound outward, so ring direction
    tells solid from hole (overlapping shells unite); otherwise rings nest by
    even-odd containment.
    """

    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int64
    oriented: bool = True
    gap: float = 0.1
    _bins: tuple[float, float, np.ndarray, np.ndarray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        vz = self.vertices[:, 2][self.faces] if len(self.faces) else np.zeros((0, 3))
        zlo, zhi = vz.min(axis=1), vz.max(axis=1)
        z0 = float(zlo.min()) if len(zlo) else 0.0
        width = max((float(zhi.max()) - z0) / BINS, 1e-9) if len(zhi) else 1.0
        b0 = np.clip(((zlo - z0) / width).astype(np.int64), 0, BINS - 1)
        b1 = np.clip(((zhi - z0) / width).astype(np.int64), 0, BINS - 1)
        span = b1 - b0 + 1
        face = np.repeat(np.arange(len(self.faces)), span)
        offs = np.arange(len(face)) - np.repeat(np.cumsum(span) - span, span)
        b = np.repeat(b0, span) + offs
        order = np.argsort(b, kind="stable")
        starts = np.searchsorted(b[order], np.arange(BINS + 1))
        object.__setattr__(self, "_bins", (z0, width, starts, face[order]))

    def candidates(self, z: float) -> np.ndarray:
        """Indices of the faces whose z-interval may hold ``z``."""
        z0, width, starts, faces = self._bins
        k = int(np.clip((z - z0) // width, 0, BINS - 1))
        return faces[starts[k]:starts[k + 1]]

    def section(self, z: float) -> MeshSection:
        """The section at height ``z`` as oriented polygons with holes."""
        faces = self.faces[self.candidates(z)]
        pts, keys, _ = cut_segments(self.vertices, faces, z)
        chains = chain_segments(pts, keys)
        chains, gaps, chords = close_gaps(chains, self.gap)
        if gaps or chords:
            log.debug("z = %.4f: %d gaps closed, %d open chains closed by chords", z, gaps, chords)
        rings = [r if f else r[::-1] for r, f in zip(chains.rings, chains.forward, strict=True)
                 if len(r) >= 4]
        polys = rings_by_winding(rings) if self.oriented else rings_to_polygons(rings)
        return MeshSection(polys, gaps, chords, ring_crossings(rings))
