"""Stage 1 as a stream: the layer count and placement first, then each layer as it is sampled."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from shapely import affinity

from frep.shape import Shape
from slicer.sample.extent import (
    check_fits,
    footprint,
    section_bounds,
)
from slicer.sample.layers import Layer, Placement, _sections, _stacking
from slicer.sample.plane import Sampler

__all__ = ["LayerStream", "stream_layers"]


@dataclass(frozen=True)
class LayerStream:
    """Layers to come: how many, where the model sits, and the layers themselves.

    ``layers`` yields each :class:`~slicer.sample.layers.Layer` (bed coordinates) in
    order as soon as it is sampled; it is iterated once. ``bounds`` is the
    model's footprint on the bed (xmin, ymin, xmax, ymax), known before any
    layer is sampled.
    """

    count: int
    placement: Placement
    bounds: tuple[float, float, float, float]
    layers: Iterator[Layer]


def stream_layers(shape: Shape, *, layer_height: float, pitch: float,
                  bed: tuple[float, float, float], keep_position: bool = False,
                  sampler: Sampler = "adaptive", workers: int | None = None,
                  first_layer_height: float | None = None) -> LayerStream:
    """:func:`~slicer.sample.layers.slice_layers` for printing while slicing.

    The z range, the footprint and so the placement and the bed checks are
    settled before this returns; layers are then sampled (in ``workers``
    processes) as the stream is read. Parameters are as for ``slice_layers``.
    The model is centred on its footprint rather than on the union of its
    sampled sections, which can move it by a fraction of the pitch.
    """
    st = _stacking(shape, layer_height=layer_height, pitch=pitch, bed=bed,
                   keep_position=keep_position, sampler=sampler,
                   first_layer_height=first_layer_height)
    bbox, base, tops, heights, zs = st.bbox, st.base, st.tops, st.heights, st.zs
    fx0, fy0, fx1, fy1 = footprint(shape, pitch, layer_height, sampler)
    if keep_position:
        offset = (0.0, 0.0, -base)
    else:
        offset = (bed[0] / 2 - (fx0 + fx1) / 2, bed[1] / 2 - (fy0 + fy1) / 2, -base)
    bounds = (fx0 + offset[0], fy0 + offset[1], fx1 + offset[0], fy1 + offset[1])
    check_fits(bounds, bed)

    def layers() -> Iterator[Layer]:
        sections = _sections(shape, bbox, zs, pitch, sampler, workers)
        try:
            for i, polys in enumerate(sections):
                placed = tuple(affinity.translate(p, offset[0], offset[1]) for p in polys)
                if placed:
                    check_fits(section_bounds(list(placed)), bed)
                yield Layer(i, tops[i], heights[i], placed)
        finally:
            sections.close()  # stops the sampling processes if the reader gives up

    return LayerStream(len(tops), Placement(offset), bounds, layers())
