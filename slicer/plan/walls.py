"""Walls: perimeter loops by inward offsets, thin walls and gap fill on medial lines, seams."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from frep.contours import polygons_of
from slicer.plan.flow import ROUND_LOSS, bead_spacing
from slicer.plan.toolpaths import Feature, Path

__all__ = ["Walls", "centerlines", "loops_of", "opening", "place_seam", "plan_walls"]

# Styles as enums, not names: shapely looks a name up on every call, which was an
# eighth of the planner's time spent in offsets.
_MITRE = {"cap_style": shapely.BufferCapStyle.round, "join_style": shapely.BufferJoinStyle.mitre,
          "mitre_limit": 3.0}


def loops_of(geom: BaseGeometry, feature: Feature, width: float) -> list[Path]:
    """Every ring of ``geom`` as a closed path: outer rings CCW, holes CW."""
    out = []
    for poly in polygons_of(geom):
        poly = orient(poly, sign=1.0)
        for ring in (poly.exterior, *poly.interiors):
            pts = np.asarray(ring.coords)[:-1, :2]
            if len(pts) >= 3:
                out.append(Path(feature, pts, True, width))
    return out


def opening(geom: BaseGeometry, radius: float) -> BaseGeometry:
    """``geom`` without its parts narrower than ``2 radius`` (erode, then dilate)."""
    if geom.is_empty or radius <= 0:
        return geom
    return geom.buffer(-radius, **_MITRE).buffer(radius, **_MITRE)


def _shared_edges(c: np.ndarray) -> np.ndarray:
    """(t, 3) bool: which edges (01, 12, 20) of the triangles ``c`` (t, 3, 2) another
    triangle shares, i.e. which are not on the boundary."""
    # Points as complex numbers: a plain sort finds the equal ones (unique rows sort
    # as records, several times slower).
    z = np.ascontiguousarray(c.reshape(-1, 2)).view(np.complex128).ravel()
    _, ids = np.unique(z, return_inverse=True)
    ids = ids.reshape(-1, 3)
    a, b = ids, np.roll(ids, -1, axis=1)
    keys = (np.minimum(a, b).astype(np.int64) * (int(ids.max()) + 1) + np.maximum(a, b)).ravel()
    # An edge is shared when its key has an equal neighbour once sorted.
    order = np.argsort(keys)
    same = keys[order[1:]] == keys[order[:-1]]
    shared = np.zeros(len(keys), dtype=bool)
    shared[order[1:]] = same
    shared[order[:-1]] |= same
    return shared.reshape(-1, 3)


def _medians(values: np.ndarray, group: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """The median of ``values`` (n,) in each run of equal ``group`` (n,, ascending) that
    begins at ``starts`` (g,), as :func:`numpy.median` gives it: (g,)."""
    ordered = values[np.lexsort((values, group))]
    counts = np.diff(np.r_[starts, len(values)])
    return (ordered[starts + (counts - 1) // 2] + ordered[starts + counts // 2]) / 2


def _segments(segs: np.ndarray) -> BaseGeometry:
    """The (s, 2, 2) segments as one MultiLineString, made in one call."""
    n = len(segs)
    return shapely.from_ragged_array(shapely.GeometryType.MULTILINESTRING,
                                     segs.reshape(-1, 2),
                                     (np.arange(0, 2 * n + 1, 2), np.array([0, n])))[0]


#: Point-segment pairs above which distances to a boundary are found through a tree.
_TREE_PAIRS = 400_000


def _boundary_distance(poly: Polygon, xy: np.ndarray) -> np.ndarray:
    """Distance (n,) of the points ``xy`` (n, 2) to the boundary of ``poly``, mm.

    GEOS measures a point against every segment of a line; on long boundaries a
    tree of the segments finds the nearest one instead, with the same numbers (the
    distance to the nearest segment is that to the line).
    """
    boundary = poly.boundary
    rings = shapely.get_parts(boundary)
    if len(xy) * (shapely.get_num_coordinates(boundary) - len(rings)) <= _TREE_PAIRS:
        return shapely.distance(boundary, shapely.points(xy))
    c, r = shapely.get_coordinates(rings, return_index=True)
    keep = r[1:] == r[:-1]  # segments within one ring
    pairs = np.stack((c[:-1][keep], c[1:][keep]), axis=1)
    tree = shapely.STRtree(_segment_lines(pairs))
    (i, _), d = tree.query_nearest(shapely.points(xy), return_distance=True)
    out = np.full(len(xy), np.inf)
    np.minimum.at(out, i, d)
    return out


def _segment_lines(pairs: np.ndarray) -> np.ndarray:
    """(s,) two-point lines of the (s, 2, 2) segments."""
    n = len(pairs)
    return shapely.from_ragged_array(shapely.GeometryType.LINESTRING, pairs.reshape(-1, 2),
                                     (np.arange(0, 2 * n + 1, 2),))


def centerlines(area: BaseGeometry, min_width: float, max_width: float,
                feature: Feature, extra: float = 0.0) -> list[Path]:
    """Medial lines of a thin ``area``, each as a path as wide as the area around it.

    The centre line is traced through a constrained Delaunay triangulation (the
    midpoints of the edges between triangles); each line's width is twice the
    median distance of its points to the area's boundary, plus ``extra`` (mm:
    what a bead loses to its round sides where it abuts other beads, see
    :mod:`slicer.plan.flow`), clamped to ``[min_width, max_width]``. Lines
    narrower than ``min_width`` are dropped.
    """
    out: list[Path] = []
    for poly in polygons_of(area):
        if poly.area < min_width * min_width:
            continue
        dense = shapely.segmentize(poly, max(min_width / 2, 0.05))
        tris = shapely.get_parts(shapely.constrained_delaunay_triangles(dense))
        if len(tris) == 0:
            continue
        c = shapely.get_coordinates(tris).reshape(len(tris), 4, 2)[:, :3]
        mids = (c + np.roll(c, -1, axis=1)) / 2  # (t, 3, 2): edges 01, 12, 20
        inner = _shared_edges(c)
        n_in = inner.sum(axis=1)
        two = mids[n_in == 2][inner[n_in == 2]].reshape(-1, 2, 2)
        three = mids[n_in == 3]
        centre = c[n_in == 3].mean(axis=1, keepdims=True)
        spokes = np.stack([three, np.broadcast_to(centre, three.shape)], axis=2).reshape(-1, 2, 2)
        segs = np.concatenate((two, spokes))
        if not len(segs):
            continue
        merged = shapely.get_parts(shapely.line_merge(_segments(segs)))
        coords, which = shapely.get_coordinates(merged, return_index=True)
        starts = np.flatnonzero(np.r_[True, which[1:] != which[:-1]])
        widths = list(2.0 * _medians(_boundary_distance(dense, coords), which, starts)
                      + extra)
        lengths = list(shapely.length(merged))
        # Branches towards corners are shorter than the strip is wide: not worth a line,
        # unless nothing else would print the area.
        main = max(widths)
        keep = [i for i in range(len(lengths)) if lengths[i] >= main and widths[i] >= min_width]
        if not keep and main >= min_width:
            keep = [int(np.argmax(lengths))]
        if not keep:
            continue
        simple = shapely.simplify(merged[keep], 0.01)
        pts, at = shapely.get_coordinates(simple, return_index=True)
        cuts = np.searchsorted(at, np.arange(len(keep) + 1))
        for j, i in enumerate(keep):
            out.append(Path(feature, pts[cuts[j]:cuts[j + 1]], False,
                            max(min(widths[i], max_width), min_width)))
    return out


@dataclass(frozen=True)
class Walls:
    """The walls of one region.

    ``paths`` are the loops in print order, then thin walls and gap fill;
    ``inner`` is the area inside the innermost loop's extrusion (for infill),
    ``infill_edge`` the inner edge of the innermost loop's centre line (infill
    may overlap up to there).
    """

    paths: list[Path]
    inner: BaseGeometry
    infill_edge: BaseGeometry


def plan_walls(region: Polygon, count: int, width: float, outer_width: float | None = None, *,
               height: float, first_inset: float | None = None,
               external_first: bool = False, thin_walls: bool = True, gap_fill: bool = True,
               min_width: float = 0.2, max_width: float | None = None) -> Walls:
    """Perimeter loops of ``region``, its thin walls and gaps, and the area left inside.

    The first loop's centre runs ``first_inset`` inside the contour: by default
    half its width, so the printed edge lies on the model's surface (a skin
    inside other walls passes half its bead spacing instead, so its band abuts
    theirs). Each further loop lies one bead spacing (:func:`bead_spacing` at
    ``height``) further in, so the loops' material abuts with no gap. A loop is
    laid only where the band it would print is at least its width (an
    opening), so no loop doubles back on itself; what is left, where the region
    is too narrow for a loop (a thin wall) or between loops (a gap), is printed
    as medial lines as wide as the space they fill, within ``[min_width,
    max_width]``.
    """
    we = outer_width or width
    wmax = max_width if max_width is not None else 2.0 * width
    inset = we / 2 if first_inset is None else first_inset
    round_loss = height * ROUND_LOSS  # a bead abutting others fills its width less this
    loops_by_depth: list[list[Path]] = []
    areas: list[BaseGeometry] = []
    edges: list[BaseGeometry] = []  # the inner edge of each loop's band
    edge = region  # the inner edge of the material printed so far
    for k in range(count):
        wk = we if k == 0 else width
        sk = bead_spacing(wk, height)
        raw = edge.buffer(-(inset if k == 0 else sk / 2), **_MITRE)
        area = opening(raw, 0.45 * wk)
        if area.is_empty:
            break
        feature = Feature.EXTERNAL_PERIMETER if k == 0 else Feature.PERIMETER
        loops_by_depth.append(loops_of(area, feature, wk))
        areas.append(area)
        edge = area.buffer(-sk / 2, **_MITRE)
        edges.append(edge)
    extra: list[Path] = []
    if areas:
        inner = edge
        infill_edge = areas[-1]
        small = min_width * min_width  # less left over than this: no line fits
        if thin_walls:
            printed = areas[0].buffer(inset, **_MITRE)
            if region.area - printed.area > small:
                thin = region.difference(printed)
                # As wide as the first loop would be there: the same gap to the contour.
                extra += centerlines(opening(thin, min_width / 2), min_width, wmax,
                                     Feature.GAP_FILL, we - 2 * inset)
        if gap_fill:
            for k in range(1, len(areas)):
                inside_prev = edges[k - 1]
                printed = areas[k].buffer(bead_spacing(width, height) / 2, **_MITRE)
                if inside_prev.area - printed.area <= small:
                    continue
                gap = inside_prev.difference(printed)
                extra += centerlines(opening(gap, min_width / 2), min_width, wmax,
                                     Feature.GAP_FILL, round_loss)
            if len(areas) < count:
                # The loops ran out: the rest is too narrow for a loop.
                leftover = opening(inner, min_width / 2)
                extra += centerlines(leftover, min_width, wmax, Feature.GAP_FILL, round_loss)
                inner = shapely.Polygon()
                infill_edge = shapely.Polygon()
    else:
        inner = shapely.Polygon()
        infill_edge = shapely.Polygon()
        if thin_walls:
            extra += centerlines(opening(region, min_width / 2), min_width, wmax,
                                 Feature.GAP_FILL, we - 2 * inset)
    depths = loops_by_depth if external_first else list(reversed(loops_by_depth))
    paths = [p for depth in depths for p in depth] + extra
    return Walls(paths, inner, infill_edge)


def place_seam(points: np.ndarray, mode: str, nozzle: tuple[float, float],
               previous: np.ndarray | None, rng: np.random.Generator) -> np.ndarray:
    """``points`` (n, 2) of a closed loop rolled to start at its seam.

    ``aligned`` starts at the vertex nearest to the seams of the layer below
    (``previous``, (m, 2)), else at the rear, so seams line up in a column;
    ``nearest`` at the vertex nearest the nozzle; ``rear`` at the
    vertex of largest y; ``random`` anywhere.
    """
    n = len(points)
    if mode == "nearest":
        k = int(np.argmin(np.hypot(*(points - np.asarray(nozzle)).T)))
    elif mode == "rear":
        k = int(np.argmax(points[:, 1] - 1e-3 * np.abs(points[:, 0] - points[:, 0].mean())))
    elif mode == "random":
        k = int(rng.integers(n))
    elif previous is not None and len(previous):
        d = np.hypot(points[:, None, 0] - previous[None, :, 0],
                     points[:, None, 1] - previous[None, :, 1]).min(axis=1)
        k = int(np.argmin(d))
    else:
        k = int(np.argmax(points[:, 1]))
    return np.roll(points, -k, axis=0)
