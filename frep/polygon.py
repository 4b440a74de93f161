"""Polygon to function: Rvachev's monotone formula on the convex-deficiency tree.

A simple polygon (convex or not, with holes) becomes a field ``f(x, y)``:
positive inside, zero exactly on the edges, negative outside, and the signed
distance to the nearest edge line close to each edge (away from vertices).

Construction (after Pasko, Savchenko & Savchenko, "Polygon-to-function conversion
for sweeping", 1996; Dobkin et al., Algorithmica 10, 1993):

1. Clean the vertex list (drop repeated and collinear vertices), orient it
   counter-clockwise; edge ``i`` gets the half-plane ``h_i = n_i . (p - p_i)``
   with ``n_i`` the unit inward normal.
2. ``node(chain, level)``: the convex hull of the chain's vertices. A hull edge
   that is a polygon edge contributes its ``h_i``; the sub-chain under a hull
   edge that is not a polygon edge (a *lid*) is a *pocket* and becomes a child
   node one level down.
   A lid contributes nothing: a point just beyond a lid is on the pocket side
   of every pocket edge that is not the lid, so the pocket's formula excludes
   it, and a point inside the parent hull but outside the pocket's hull lies
   beyond some pocket-hull edge and is included.
3. Odd levels (the root is level 1) intersect their terms, even levels unite
   them, with R0 functions kept as :class:`~frep.expr.RFunc` nodes. Each edge's
   half-plane is used exactly once and no other half-plane is used, so an
   ``n``-gon's field has ``n`` linear terms and ``n - 1`` R-functions.

Holes are subtracted: ``outer AND NOT hole``, with ``NOT f = -f``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from shapely.geometry import LinearRing
from shapely.geometry import Polygon as ShapelyPolygon

from frep.errors import FrepError
from frep.expr import Expr, RFunc, RKind, UnOp, X, Y, as_expr, unary
from frep.shape import Shape

__all__ = ["PolygonError", "PolygonField", "clean_ring", "polygon", "polygon_field"]

#: Relative tolerance (of the polygon's size) for repeated and collinear vertices.
TOLERANCE = 1e-9

Point = tuple[float, float]


class PolygonError(FrepError):
    """A polygon that cannot be converted: self-intersecting, or with too few vertices."""


@dataclass(frozen=True)
class PolygonField:
    """A polygon's field in ``x, y`` with what is known about it.

    ``bounds`` is ``(xmin, ymin, xmax, ymax)`` of the polygon; ``top`` is an upper
    bound of the field over that rectangle (from the corners of each half-plane
    and the monotonicity of R0), for height fields that need a bounded range.
    """

    field: Expr
    bounds: tuple[float, float, float, float]
    top: float
    ring: tuple[Point, ...]
    holes: tuple[tuple[Point, ...], ...] = ()

    def shape(self) -> Shape:
        """The infinite prism over the polygon (unbounded in z, so no bounding box)."""
        return Shape(self.field, None)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def clean_ring(points: Sequence[Sequence[float]], tol: float | None = None) -> np.ndarray:
    """Vertices without repeats, collinear runs or a closing duplicate, counter-clockwise.

    Returns
    -------
    (n, 2) float64
        At least three vertices; :class:`PolygonError` otherwise or when the
        ring intersects itself.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise PolygonError(f"polygon vertices must be (x, y) pairs, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise PolygonError("polygon vertices must be finite numbers")
    size = float(np.ptp(pts, axis=0).max()) if len(pts) else 0.0
    eps = (TOLERANCE * max(size, 1.0)) if tol is None else tol
    ring = [p for p in pts]
    changed = True
    while changed and len(ring) >= 3:
        changed = False
        out: list[np.ndarray] = []
        for p in ring:  # repeated vertices (including the closing one)
            if not out or np.hypot(*(p - out[-1])) > eps:
                out.append(p)
        if len(out) > 1 and np.hypot(*(out[0] - out[-1])) <= eps:
            out.pop()
        n = len(out)
        keep = []
        for i in range(n):  # collinear (or spike) vertices
            a, b, c = out[i - 1], out[i], out[(i + 1) % n]
            span = max(np.hypot(*(c - a)), eps)
            if abs(_cross(a, b, c)) / span > eps:
                keep.append(b)
        changed = len(keep) != len(ring)
        ring = keep
    if len(ring) < 3:
        raise PolygonError("a polygon needs at least three distinct, non-collinear vertices")
    arr = np.array(ring)
    lr = LinearRing(arr)
    if not lr.is_simple:
        raise PolygonError("the polygon intersects itself; split it into simple polygons")
    if not lr.is_ccw:
        arr = arr[::-1].copy()
    return arr


def _hull(pts: np.ndarray, idx: list[int], eps: float) -> list[int]:
    """Indices (into ``pts``) of the hull of ``pts[idx]``, with vertices on hull edges kept."""
    order = sorted(idx, key=lambda i: (pts[i][0], pts[i][1]))

    def half(seq: list[int]) -> list[int]:
        h: list[int] = []
        for i in seq:
            while len(h) >= 2 and _cross(pts[h[-2]], pts[h[-1]], pts[i]) <= 0:
                h.pop()
            h.append(i)
        return h

    strict = half(order)[:-1] + half(order[::-1])[:-1]
    hull = set(strict)
    m = len(strict)
    for k in range(m):  # points on a hull edge count as hull vertices
        a, b = pts[strict[k]], pts[strict[(k + 1) % m]]
        length = float(np.hypot(*(b - a)))
        for i in idx:
            if i in hull:
                continue
            p = pts[i]
            t = float(np.dot(p - a, b - a)) / (length * length)
            if -1e-12 <= t <= 1 + 1e-12 and abs(_cross(a, b, p)) / length <= eps:
                hull.add(i)
    return sorted(hull)


@dataclass
class _Builder:
    pts: np.ndarray
    eps: float

    def half_plane(self, i: int, j: int) -> tuple[Expr, float]:
        """The half-plane left of ``p_i -> p_j`` and its maximum over the bounding rectangle."""
        a, b = self.pts[i], self.pts[j]
        d = b - a
        length = float(np.hypot(*d))
        nx, ny = -d[1] / length, d[0] / length  # inward (left) normal of a CCW ring
        c = -(nx * a[0] + ny * a[1])
        lo, hi = self.pts.min(axis=0), self.pts.max(axis=0)
        top = max(nx * x + ny * y + c for x in (lo[0], hi[0]) for y in (lo[1], hi[1]))
        return float(nx) * X + float(ny) * Y + float(c), float(top)

    def node(self, chain: list[int], level: int) -> tuple[Expr, float]:
        """The formula of ``chain`` (a closed ring at level 1, else an open pocket chain)."""
        pos = {v: k for k, v in enumerate(chain)}
        hull = sorted(_hull(self.pts, chain, self.eps), key=lambda v: pos[v])
        terms: list[tuple[Expr, float]] = []
        closed = level == 1
        pairs = list(zip(hull, hull[1:] + ([hull[0]] if closed else []), strict=False))
        gaps = [(pos[w] - pos[u]) % len(chain) if closed else pos[w] - pos[u] for u, w in pairs]
        for (u, w), gap in zip(pairs, gaps, strict=True):
            if gap == 1:  # a real hull edge
                terms.append(self.half_plane(u, w))
                continue
            start = pos[u]  # a lid: its pocket, one level down, and no half-plane
            sub = [chain[(start + j) % len(chain)] for j in range(gap + 1)]
            terms.append(self.node(sub, level + 1))
        kind = RKind.INTERSECTION if level % 2 == 1 else RKind.UNION
        return _combine(kind, terms)


def _combine(kind: RKind, terms: list[tuple[Expr, float]]) -> tuple[Expr, float]:
    """Balanced R0 reduction; R0 is increasing in both arguments, so tops combine too."""
    while len(terms) > 1:
        nxt = []
        for k in range(0, len(terms) - 1, 2):
            (a, ta), (b, tb) = terms[k], terms[k + 1]
            root = float(np.hypot(ta, tb))
            top = ta + tb + root if kind is RKind.UNION else ta + tb - root
            nxt.append((RFunc(kind, a, b, 0.0), top))
        if len(terms) % 2:
            nxt.append(terms[-1])
        terms = nxt
    return terms[0]


def _ring_field(points: Sequence[Sequence[float]]) -> tuple[Expr, float, np.ndarray]:
    pts = clean_ring(points)
    eps = TOLERANCE * max(float(np.ptp(pts, axis=0).max()), 1.0)
    expr, top = _Builder(pts, eps).node(list(range(len(pts))), 1)
    return expr, top, pts


def polygon_field(points: Sequence[Sequence[float]],
                  holes: Sequence[Sequence[Sequence[float]]] = ()) -> PolygonField:
    """The monotone-formula field of a simple polygon with optional holes.

    Parameters
    ----------
    points : (n, 2) float
        Outer ring in any orientation, without or with a closing vertex.
    holes : sequence of (m, 2) float
        Rings strictly inside the outer ring, disjoint from each other.
    """
    field, top, ring = _ring_field(points)
    hole_rings = []
    for h in holes:
        hf, _, hring = _ring_field(h)
        hole_rings.append(hring)
        # outer AND NOT hole; R0's AND never exceeds its first argument, so ``top`` holds.
        field = RFunc(RKind.INTERSECTION, field, unary(UnOp.NEG, hf), 0.0)
    if hole_rings:
        poly = ShapelyPolygon(ring, [h for h in hole_rings])
        if not poly.is_valid:
            raise PolygonError("holes must lie inside the outer ring without touching it "
                               "or each other")
    lo, hi = ring.min(axis=0), ring.max(axis=0)
    bounds = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    return PolygonField(as_expr(field), bounds, top,
                        tuple(map(tuple, ring)), tuple(tuple(map(tuple, h)) for h in hole_rings))


def polygon(points: Sequence[Sequence[float]],
            holes: Sequence[Sequence[Sequence[float]]] = ()) -> Shape:
    """The infinite prism (along z) over a simple polygon: a 2D field in x, y.

    Use :func:`frep.operations.extrude` for a bounded slab. The shape has no
    bounding box, since it is unbounded in z.

    Examples
    --------
    >>> square = polygon([(0, 0), (10, 0), (10, 10), (0, 10)])
    >>> [bool(v >= 0) for v in square.evaluate([[5, 5, 0], [15, 5, 0]])]
    [True, False]
    """
    return polygon_field(points, holes).shape()
