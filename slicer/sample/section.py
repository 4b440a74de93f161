"""One plane of the model into oriented polygons: sampled (dense or adaptive) or cut exactly."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import unary_union
from skimage import measure

from frep.box import Box
from frep.contours import polygons_of, rings_to_polygons
from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.sample.adaptive import GridSpec, refine_crossings, sample_adaptive
from slicer.sample.plane import Sampler, SelfSectioning, lattice, sample_plane

__all__ = ["SIMPLIFY", "Section", "cut_section", "section"]

#: Largest deviation (mm) allowed when thinning contour vertices.
SIMPLIFY = 0.005




def _border_error(z: float) -> SlicingError:
    return SlicingError(
        f"the solid reaches its bounding box at z = {z:.3f} mm: give the model a "
        "larger bounding box (Shape.bounded)")


def _check_border(vals: np.ndarray, z: float) -> None:
    border = np.concatenate((vals[0], vals[-1], vals[:, 0], vals[:, -1]))
    if np.any(border >= 0):
        raise _border_error(z)


def _dense_rings(shape: Shape, grid: GridSpec, vals: np.ndarray) -> list[np.ndarray]:
    """scikit-image rings over the whole lattice, crossings refined along their edges."""
    # scikit-image counts a sample equal to the level as outside; FRep counts it inside.
    tiny = np.where(vals == 0, np.finfo(np.float64).tiny, vals)
    found = [c for c in measure.find_contours(tiny, 0.0, fully_connected="high") if len(c) >= 4]
    if not found:
        return []
    rc = np.concatenate(found)
    r, c = rc[:, 0], rc[:, 1]
    fr, fc = np.floor(r), np.floor(c)
    horiz = (r == fr) & (c != fc)
    vert = (c == fc) & (r != fr)
    on = horiz | vert
    i = fc[on].astype(np.int64)
    j = fr[on].astype(np.int64)
    h = horiz[on]
    edge = 2 * (j * grid.nx + i) + np.where(h, 0, 1)
    v0 = vals[j, i]
    v1 = np.where(h, vals[j, np.minimum(i + 1, grid.nx - 1)], vals[np.minimum(j + 1, grid.ny - 1), i])
    xy = np.column_stack((grid.x(c), grid.y(r)))  # vertices on samples stay put
    xy[on] = refine_crossings(shape.tape, grid, edge, v0, v1)
    return np.split(xy, np.cumsum([len(f) for f in found])[:-1])


def _canonical(ring: np.ndarray) -> np.ndarray:
    """The ring without repeated points, starting at its lowest-leftmost vertex.

    Simplification depends on where a ring starts; a fixed start makes both
    samplers' polygons identical, not merely close.
    """
    pts = ring[:-1] if len(ring) > 1 and np.array_equal(ring[0], ring[-1]) else ring
    while len(pts) > 3:
        keep = np.any(pts != np.roll(pts, 1, axis=0), axis=1)
        pts = pts[keep]
        # Zero-width spikes (out and back along a row of samples exactly on the
        # surface) carry no area; drop their tips.
        tip = np.all(np.roll(pts, 1, axis=0) == np.roll(pts, -1, axis=0), axis=1)
        if len(pts) <= 3 or not tip.any():
            break
        pts = pts[~tip]
    if len(pts) == 0:
        return ring[:1]
    k = int(np.lexsort((pts[:, 1], pts[:, 0]))[0])
    pts = np.roll(pts, -k, axis=0)
    return np.vstack((pts, pts[:1]))


@dataclass(frozen=True)
class Section:
    """One plane's regions and what cutting it found.

    ``crossings`` counts mesh section rings that cross themselves or another
    (the mesh self-intersects there; overlapping shells are united);
    ``open_hole`` says the plane crosses a hole the mesh repair left open (the
    section was closed straight across it). Both stay 0 / False for functions.
    """

    polygons: list[Polygon]
    crossings: int = 0
    open_hole: bool = False


def cut_section(shape: Shape, bbox: Box, z: float, pitch: float, *,
                sampler: Sampler = "adaptive", subpitch: bool = True) -> Section:
    """:func:`section` with what the cut found (mesh self-intersections, open holes)."""
    if isinstance(shape, SelfSectioning):
        cut = shape.section_at(z)
        return Section(_thin(cut.polygons, min(SIMPLIFY, pitch / 4)), cut.crossings,
                       shape.open_at(z))
    return Section(section(shape, bbox, z, pitch, sampler=sampler, subpitch=subpitch))


def section(shape: Shape, bbox: Box, z: float, pitch: float, *,
            sampler: Sampler = "adaptive", subpitch: bool = True) -> list[Polygon]:
    """The model's section at height ``z`` (model coordinates) as oriented polygons.

    Both samplers give the same contours: marching squares on the lattice of
    multiples of ``pitch``, crossings refined to 1% of the pitch along cell edges.
    The adaptive sampler with ``subpitch`` also keeps features thinner than the
    pitch that fall between samples (found by intervals, contoured finer).
    A :class:`SelfSectioning` shape (a mesh) is cut exactly instead, and only
    thinned to the same tolerance.
    """
    tol = min(SIMPLIFY, pitch / 4)
    if isinstance(shape, SelfSectioning):
        return _thin(shape.section_at(z).polygons, tol)
    grid = lattice(bbox, z, pitch)
    add: tuple[Polygon, ...] = ()
    cut: tuple[Polygon, ...] = ()
    if sampler == "dense":
        vals, _, _ = sample_plane(shape, bbox, z, pitch)
        _check_border(vals, z)
        rings = _dense_rings(shape, grid, vals)
    elif sampler == "adaptive":
        plane = sample_adaptive(shape.tape, grid, subpitch=subpitch)
        if plane.border_inside:
            raise _border_error(z)
        rings, add, cut = plane.rings, plane.add, plane.cut
    else:
        raise ValueError(f"unknown sampler {sampler!r}")
    polys = rings_to_polygons([c for c in map(_canonical, rings) if len(c) >= 4])
    if add or cut:
        polys = _merge_subpitch(polys, add, cut, pitch)
    # Drop the vertices that marching squares leaves every half pitch on
    # smooth curves; the tolerance is far below what a nozzle resolves.
    return _thin(polys, tol)


def _thin(polys: list[Polygon], tol: float) -> list[Polygon]:
    """Polygons with vertices closer than ``tol`` to their neighbours' chord removed.

    Plain Douglas-Peucker on all polygons at once is several times faster than the
    topology-preserving kind; the few it makes invalid (a ring pinched shut or
    crossing a hole) are redone the careful way.
    """
    if not polys:
        return []
    fast = shapely.simplify(np.asarray(polys, dtype=object), tol, preserve_topology=False)
    ok = shapely.is_valid(fast) & ~shapely.is_empty(fast)
    out = []
    for p, q, good in zip(polys, fast, ok, strict=True):
        out.extend(polygons_of(q if good else p.simplify(tol)))
    return [q for q in out if q.area > 0]


def _merge_subpitch(polys: list[Polygon], add: tuple[Polygon, ...], cut: tuple[Polygon, ...],
                    pitch: float) -> list[Polygon]:
    """Add (cut) the sub-pitch pieces that the lattice contours do not already hold.

    Slivers between a curved surface and its chords are not features: pieces
    whose area outside the lattice polygons is below a tenth of a cell are dropped.
    """
    base = unary_union(polys) if polys else MultiPolygon()
    small = 0.1 * pitch * pitch
    grow = [g for p in polygons_of(unary_union(list(add)).difference(base))
            for g in [p] if g.area > small]
    hollow = [g for p in polygons_of(unary_union(list(cut)).intersection(base))
              for g in [p] if g.area > small]
    if not grow and not hollow:
        return polys
    merged = unary_union([base, *grow]).difference(unary_union(hollow) if hollow else MultiPolygon())
    return [orient(p, sign=1.0) for p in polygons_of(merged)]
