"""Stage 1: sample the model per layer at the machine's pitch (or cut a mesh) into layer regions."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Polygon

from frep.box import Box
from frep.contours import polygons_of
from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.parallel import Job, Workers, as_executor
from slicer.sample import prisms
from slicer.sample.extent import (
    check_bbox,
    check_fits,
    check_size,
    find_z_range,
    footprint,
    section_bounds,
)
from slicer.sample.heights import AdaptiveLayers, adaptive_tops
from slicer.sample.plane import Sampler, SelfSectioning
from slicer.sample.section import Section, cut_section
from slicer.sample.sizes import layer_sizes

__all__ = ["Layer", "LayerStack", "LayerStream", "Placement", "format_ranges", "layer_tops",
           "narrow_features", "slice_layers", "stream_layers"]

Progress = Callable[[int, int], None]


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
    #: What cutting a mesh found here (see :class:`~slicer.sample.section.Section`).
    crossings: int = 0
    open_hole: bool = False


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
    #: Layers the model would take at the uniform layer height (adaptive layers only).
    uniform_count: int | None = None

    @property
    def height(self) -> float:
        """Height of the top layer, mm."""
        return self.layers[-1].z if self.layers else 0.0


@dataclass(frozen=True)
class LayerStream:
    """Layers to come: how many, where the model sits, and the layers themselves.

    ``layers`` yields each :class:`Layer` (bed coordinates) in order as soon
    as it is sampled; it is iterated once. ``bounds`` is the model's footprint
    on the bed (xmin, ymin, xmax, ymax), known before any layer is sampled.
    ``shape``, ``bbox`` and ``zs`` (the model height each layer samples) let
    :meth:`sizes` look ahead.
    """

    count: int
    placement: Placement
    bounds: tuple[float, float, float, float]
    layers: Iterator[Layer]
    shape: Shape
    bbox: Box
    zs: tuple[float, ...]
    #: Layers the model would take at the uniform layer height (adaptive layers only).
    uniform_count: int | None = None

    def sizes(self) -> np.ndarray | None:
        """Coarse area and outline length of every layer to come, (count, 2) mm^2 and mm
        (:func:`~slicer.sample.sizes.layer_sizes`); None for a shape that cuts itself."""
        if isinstance(self.shape, SelfSectioning):
            return None
        return layer_sizes(self.shape, self.bbox, self.zs)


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
    least = width * width / 2
    grow = width / 2 * (1 + 1e-6)
    for p in polys:
        core = p.buffer(-width / 2)
        if core.is_empty:
            out.extend(q for q in polygons_of(p) if q.area > least)
            continue
        opened = core.buffer(grow)
        # The difference's area is at most area(p) - area(opened) plus what the opening
        # sticks out of p: under its outline's length times the 1e-6 growth, and the
        # chords GEOS puts for the inward offset's arcs at p's concave corners (caps of
        # at most d^2 theta^2 / 12 per radian turned, theta = 11.25 degrees: thousandths
        # of a mm^2 a layer; a tenth of the least reported area is kept for them). Under
        # the least area no part can be reported, and the difference of two nearly
        # equal polygons (most of the cost) is not needed.
        if p.area - opened.area + opened.length * grow * 2e-6 <= 0.9 * least:
            continue
        out.extend(q for q in polygons_of(p.difference(opened)) if q.area > least)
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


def stream_layers(shape: Shape, *, layer_height: float, pitch: float,
                  bed: tuple[float, float, float], keep_position: bool = False,
                  sampler: Sampler = "adaptive", workers: Workers = None,
                  first_layer_height: float | None = None,
                  adaptive: AdaptiveLayers | None = None) -> LayerStream:
    """Sample ``shape`` layer by layer onto the bed, each layer as soon as it is made.

    The z range, the footprint and so the placement and the bed checks are
    settled before this returns; layers are then sampled as the stream is
    read, ``workers`` processes at a time.

    Parameters
    ----------
    shape : Shape
        The model, with a bounding box.
    layer_height, pitch : float
        Layer thickness and in-plane sampling pitch, mm.
    bed : (3,) float
        Build volume ``(x, y, z)`` in mm, origin at the bed's front-left corner.
    keep_position : bool
        Keep the model's coordinates instead of centring its footprint on the
        bed and dropping it to z = 0.
    sampler : {"adaptive", "dense"}
        How each plane is sampled (same contours; adaptive is much faster).
    workers : Executor or int, optional
        Who samples the layers: an executor (:func:`slicer.parallel.open_executor`:
        local processes or a Dask cluster) or a number of local processes;
        default one process per core. The result does not depend on it.
    first_layer_height : float, optional
        Thickness of layer 0 (mm); the others are ``layer_height``. Default: the same.
    adaptive : AdaptiveLayers, optional
        Choose the heights above layer 0 from the surface's slope instead
        (:mod:`slicer.sample.heights`).
    """
    st = _stacking(shape, layer_height=layer_height, pitch=pitch, bed=bed,
                   keep_position=keep_position, sampler=sampler,
                   first_layer_height=first_layer_height, adaptive=adaptive)
    fx0, fy0, fx1, fy1 = footprint(shape, pitch, layer_height, sampler)
    if keep_position:
        offset = (0.0, 0.0, -st.base)
    else:
        offset = (bed[0] / 2 - (fx0 + fx1) / 2, bed[1] / 2 - (fy0 + fy1) / 2, -st.base)
    bounds = (fx0 + offset[0], fy0 + offset[1], fx1 + offset[0], fy1 + offset[1])
    check_fits(bounds, bed)

    def layers() -> Iterator[Layer]:
        sections = _sections(shape, st.bbox, st.zs, pitch, sampler, workers)
        try:
            for i, cut in enumerate(sections):
                placed = tuple(affinity.translate(p, offset[0], offset[1]) for p in cut.polygons)
                if placed:
                    check_fits(section_bounds(list(placed)), bed)
                yield Layer(i, st.tops[i], st.heights[i], placed, cut.crossings, cut.open_hole)
        finally:
            sections.close()  # stops the sampling processes if the reader gives up

    return LayerStream(len(st.tops), Placement(offset), bounds, layers(), shape, st.bbox,
                       tuple(st.zs), st.uniform_count)


def slice_layers(shape: Shape, *, layer_height: float, pitch: float,
                 bed: tuple[float, float, float], keep_position: bool = False,
                 progress: Progress | None = None, sampler: Sampler = "adaptive",
                 workers: Workers = None,
                 first_layer_height: float | None = None,
                 adaptive: AdaptiveLayers | None = None) -> LayerStack:
    """Every layer of :func:`stream_layers`, collected into a :class:`LayerStack`.

    Parameters are as for :func:`stream_layers`; ``progress(done, total)`` is
    called after each layer, in layer order. ``bounds`` of the stack are those
    of the sampled regions.
    """
    stream = stream_layers(shape, layer_height=layer_height, pitch=pitch, bed=bed,
                           keep_position=keep_position, sampler=sampler, workers=workers,
                           first_layer_height=first_layer_height, adaptive=adaptive)
    layers: list[Layer] = []
    for layer in stream.layers:
        layers.append(layer)
        if progress is not None:
            progress(len(layers), stream.count)
    bounds = section_bounds([p for layer in layers for p in layer.regions])
    return LayerStack(tuple(layers), stream.placement, bounds, stream.uniform_count)


@dataclass(frozen=True)
class _Stacking:
    """How a model is cut: its box, the model z set on the bed, and per layer the
    top (bed z), the thickness and the height sampled (model z), in mm."""

    bbox: Box
    base: float
    tops: list[float]
    heights: list[float]
    zs: list[float]
    uniform_count: int | None = None


def _stacking(shape: Shape, *, layer_height: float, pitch: float,
              bed: tuple[float, float, float], keep_position: bool, sampler: Sampler,
              first_layer_height: float | None,
              adaptive: AdaptiveLayers | None = None) -> _Stacking:
    """The z range and the layers of ``shape``, checked against the build height."""
    bbox = check_bbox(shape)
    check_size(shape, bbox, bed)
    zmin, zmax = find_z_range(shape, bbox, pitch, step=layer_height, sampler=sampler)
    if keep_position and zmin < -1e-6:
        raise SlicingError(f"the model extends below the bed (lowest point z = {zmin:.3f} mm)"
                           "; drop --keep-position to place it on the bed")
    base = 0.0 if keep_position else zmin
    h0 = layer_height if first_layer_height is None else first_layer_height
    if keep_position and zmin > h0 / 2:
        raise SlicingError(f"with --keep-position the model starts at z = {zmin:.3f} mm, so the "
                           "first layer would be empty and the layers above it printed in "
                           "mid-air; drop --keep-position to set it on the bed")
    height = zmax - base
    if height > bed[2] + 1e-9:
        raise SlicingError(f"the model is {height:.2f} mm tall; the build volume is "
                           f"{bed[2]:g} mm high")
    tops, heights = layer_tops(height, layer_height, first_layer_height)
    uniform = None
    if adaptive is not None:
        uniform = len(tops)
        tops, heights = adaptive_tops(shape, bbox, base, zmax, adaptive, h0)
    zs = [base + top - h / 2 for top, h in zip(tops, heights, strict=True)]
    return _Stacking(bbox, base, tops, heights, zs, uniform)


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
              workers: Workers) -> Iterator[Section]:
    """Sections at ``zs`` in layer order, made by the executor ahead of the reader.

    The model (possibly holding Python callables) is compiled once here, then
    inherited by local processes (a cluster's workers rebuild it once each);
    each section comes back as WKB.
    """
    _ = shape.tape  # compile once, before forking
    job = Job(_cut, (shape, bbox, pitch, sampler), encode=_encode, decode=_decode)
    flat = prisms.profile_layers(shape, zs)
    if not any(flat):
        return as_executor(workers).map(job, [(z, False) for z in zs])
    # A prism's layers between its caps are one section: cut it once, first.
    return prisms.spread(as_executor(workers).map(job, prisms.items(zs, flat)), flat)


def _cut(context: tuple[Shape, Box, float, Sampler], item: tuple[float, bool]) -> Section:
    shape, bbox, pitch, sampler = context
    z, profile = item
    if profile:
        shape = prisms.profile_shape(shape)
    return cut_section(shape, bbox, z, pitch, sampler=sampler)


def _encode(cut: Section) -> tuple[list[bytes], int, bool]:
    return [p.wkb for p in cut.polygons], cut.crossings, cut.open_hole


def _decode(data: tuple[list[bytes], int, bool]) -> Section:
    wkbs, crossings, open_hole = data
    return Section([shapely.from_wkb(w) for w in wkbs], crossings, open_hole)
