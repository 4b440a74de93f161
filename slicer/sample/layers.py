"""Stage 1: sample the model per layer at the machine's pitch (or cut a mesh) into layer regions."""

from __future__ import annotations

import math
import multiprocessing as mp
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import unary_union
from skimage import measure

from frep.box import Box
from frep.contours import polygons_of, rings_to_polygons
from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.sample.adaptive import GridSpec, refine_crossings, sample_adaptive
from slicer.sample.extent import check_bbox, check_fits, check_size, find_z_range, section_bounds
from slicer.sample.plane import Sampler, SelfSectioning, lattice, sample_plane

__all__ = ["Layer", "LayerStack", "Placement", "Sampler", "SelfSectioning", "find_z_range",
           "format_ranges", "lattice", "narrow_features", "narrow_layers", "section", "slice_layers"]

Progress = Callable[[int, int], None]

#: Largest deviation (mm) allowed when thinning contour vertices.
SIMPLIFY = 0.005


@dataclass(frozen=True)
class Layer:
    """One layer's solid regions, in bed coordinates (mm).

    ``z`` is the top of the layer (the nozzle height), ``height`` its thickness;
    the model was sampled at ``z - height / 2``.
    """

    index: int
    z: float
    height: float
    regions: tuple[Polygon, ...]


@dataclass(frozen=True)
class Placement:
    """How model coordinates map to bed coordinates: ``bed = model + offset``."""

    offset: tuple[float, float, float]


@dataclass(frozen=True)
class LayerStack:
    """All layers of a model, bottom up, and where it sits on the bed."""

    layers: tuple[Layer, ...]
    placement: Placement
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax on the bed

    @property
    def height(self) -> float:
        """Height of the top layer, mm."""
        return self.layers[-1].z if self.layers else 0.0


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
        exact = shape.section_polygons(z)
        return _thin(exact, tol)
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


def narrow_features(polys: list[Polygon], width: float) -> list[Polygon]:
    """Parts of a layer's regions narrower than ``width`` (e.g. one extrusion width).

    A part is narrow where an inward offset by ``width / 2`` leaves nothing:
    the region minus its opening (inward then outward offset). Corner slivers
    that any opening trims (less than ``width**2 / 2``) are not reported.

    Returns
    -------
    list of Polygon
        The narrow parts, largest first.
    """
    out: list[Polygon] = []
    for p in polys:
        core = p.buffer(-width / 2)
        opened = core.buffer(width / 2 * (1 + 1e-6)) if not core.is_empty else core
        rest = p if core.is_empty else p.difference(opened)
        out.extend(q for q in polygons_of(rest) if q.area > width * width / 2)
    return sorted(out, key=lambda q: -q.area)


def format_ranges(indices: list[int]) -> str:
    """Sorted layer indices as runs: ``[0, 1, 2, 7]`` -> ``0-2, 7``."""
    out: list[str] = []
    for i in indices:
        if out and int(out[-1].split("-")[-1]) == i - 1:
            out[-1] = f"{out[-1].split('-')[0]}-{i}"
        else:
            out.append(str(i))
    return ", ".join(out)


def narrow_layers(stack: LayerStack, width: float) -> dict[int, list[Polygon]]:
    """Per layer index, the regions narrower than ``width`` (layers without any omitted)."""
    found = {layer.index: narrow_features(list(layer.regions), width) for layer in stack.layers}
    return {k: v for k, v in found.items() if v}


def slice_layers(shape: Shape, *, layer_height: float, pitch: float,
                 bed: tuple[float, float, float], keep_position: bool = False,
                 progress: Progress | None = None, sampler: Sampler = "adaptive",
                 workers: int | None = None,
                 first_layer_height: float | None = None) -> LayerStack:
    """Sample ``shape`` layer by layer into a :class:`LayerStack` on the bed.

    Parameters
    ----------
    shape : Shape
        The model, with a bounding box.
    layer_height, pitch : float
        Layer thickness and in-plane sampling pitch, mm.
    bed : (3,) float
        Build volume ``(x, y, z)`` in mm, origin at the bed's front-left corner.
    keep_position : bool
        Keep the model's coordinates instead of centring it on the bed and
        dropping it to z = 0.
    progress : callable(done, total), optional
        Called after each layer, in layer order.
    sampler : {"adaptive", "dense"}
        How each plane is sampled (same contours; adaptive is much faster).
    workers : int, optional
        Processes sampling layers at once; default: the CPU count, at most 2.
        The result does not depend on it.
    first_layer_height : float, optional
        Thickness of layer 0 (mm); the others are ``layer_height``. Default: the same.
    """
    st = _stacking(shape, layer_height=layer_height, pitch=pitch, bed=bed,
                   keep_position=keep_position, sampler=sampler,
                   first_layer_height=first_layer_height)
    tops, heights = st.tops, st.heights
    raw: list[list[Polygon]] = []
    for polys in _sections(shape, st.bbox, st.zs, pitch, sampler, workers):
        raw.append(polys)
        if progress is not None:
            progress(len(raw), len(tops))
    offset = _placement(raw, bed, keep_position, st.base)
    layers = tuple(
        Layer(i, tops[i], heights[i],
              tuple(affinity.translate(p, offset[0], offset[1]) for p in polys))
        for i, polys in enumerate(raw)
    )
    bounds = section_bounds([p for layer in layers for p in layer.regions])
    check_fits(bounds, bed)
    return LayerStack(layers, Placement(offset), bounds)


@dataclass(frozen=True)
class _Stacking:
    """How a model is cut: its box, the model z set on the bed, and per layer the
    top (bed z), the thickness and the height sampled (model z), in mm."""

    bbox: Box
    base: float
    tops: list[float]
    heights: list[float]
    zs: list[float]


def _stacking(shape: Shape, *, layer_height: float, pitch: float,
              bed: tuple[float, float, float], keep_position: bool, sampler: Sampler,
              first_layer_height: float | None) -> _Stacking:
    """The z range and the layers of ``shape``, checked against the build height."""
    bbox = check_bbox(shape)
    check_size(shape, bbox, bed)
    zmin, zmax = find_z_range(shape, bbox, pitch, step=layer_height, sampler=sampler)
    if keep_position and zmin < -1e-6:
        raise SlicingError(f"the model extends below the bed (lowest point z = {zmin:.3f} mm)"
                           "; drop --keep-position to place it on the bed")
    base = 0.0 if keep_position else zmin
    height = zmax - base
    if height > bed[2] + 1e-9:
        raise SlicingError(f"the model is {height:.2f} mm tall; the build volume is "
                           f"{bed[2]:g} mm high")
    tops, heights = layer_tops(height, layer_height, first_layer_height)
    zs = [base + top - h / 2 for top, h in zip(tops, heights, strict=True)]
    return _Stacking(bbox, base, tops, heights, zs)


def layer_tops(height: float, layer_height: float,
               first_layer_height: float | None = None) -> tuple[list[float], list[float]]:
    """Top z and thickness of each layer covering ``height`` mm (at least one layer).

    Layer 0 is ``first_layer_height`` thick (default ``layer_height``), the rest
    ``layer_height``; tops are computed from the count, not accumulated, so they
    carry no rounding drift.
    """
    h0 = layer_height if first_layer_height is None else first_layer_height
    rest = max(0, math.ceil((height - h0) / layer_height - 1e-6))
    tops = [h0] + [h0 + (i + 1) * layer_height for i in range(rest)]
    heights = [h0] + [layer_height] * rest
    return tops, heights


def _sections(shape: Shape, bbox: Box, zs: list[float], pitch: float, sampler: Sampler,
              workers: int | None) -> Iterator[list[Polygon]]:
    """Sections at ``zs`` in layer order, ``workers`` processes at a time.

    Worker ``k`` takes layers ``k, k + n, ...`` and streams each section back as
    WKB through a pipe, which blocks when full: memory stays bounded by a few
    layers. Processes are forked (the model, possibly holding Python callables,
    is inherited, not pickled); without fork, layers are sampled serially.
    """
    n = workers if workers is not None else min(2, os.cpu_count() or 1)
    _ = shape.tape  # compile once, before forking
    if n <= 1 or len(zs) < 2 * n or "fork" not in mp.get_all_start_methods():
        for z in zs:
            yield section(shape, bbox, z, pitch, sampler=sampler)
        return
    ctx = mp.get_context("fork")
    conns, procs = [], []
    for k in range(n):
        recv, send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_worker, args=(shape, bbox, zs[k::n], pitch, sampler, send),
                           daemon=True)
        proc.start()
        send.close()
        conns.append(recv)
        procs.append(proc)
    try:
        for i in range(len(zs)):
            kind, payload = conns[i % n].recv()
            if kind == "error":
                raise payload
            yield [shapely.from_wkb(w) for w in payload]
    finally:
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
            proc.join()
        for c in conns:
            c.close()


def _worker(shape: Shape, bbox: Box, zs: list[float], pitch: float, sampler: Sampler,
            conn: Connection) -> None:
    """Body of a forked sampling process: one message per layer, or the error."""
    try:
        for z in zs:
            conn.send(("ok", [p.wkb for p in section(shape, bbox, z, pitch, sampler=sampler)]))
    except Exception as exc:  # noqa: BLE001 - any failure goes back to the parent
        conn.send(("error", exc))
    finally:
        conn.close()


def _placement(raw: list[list[Polygon]], bed: tuple[float, float, float], keep: bool,
               base: float) -> tuple[float, float, float]:
    if keep:
        return (0.0, 0.0, -base)
    b = section_bounds([p for polys in raw for p in polys])
    return (bed[0] / 2 - (b[0] + b[2]) / 2, bed[1] / 2 - (b[1] + b[3]) / 2, -base)

