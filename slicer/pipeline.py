"""The slicing pipeline: model -> layer regions -> toolpaths -> G-code."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.gcode import GcodeProgram, emit_gcode, stream_gcode
from slicer.plan.planner import iter_plans, plan_layers
from slicer.plan.toolpaths import LayerPlan, ToolpathStack
from slicer.preview.thumbnails import thumbnail_block
from slicer.sample.layers import Layer, LayerStack, slice_layers
from slicer.sample.stream import stream_layers
from slicer.settings.fdm import Profile, parse_sizes

__all__ = ["SliceResult", "slice_model", "stream_program"]

#: ``progress(stage, done, total)``; stage is "sampling", "toolpaths" or "gcode".
StageProgress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class SliceResult:
    """Every artifact of one slicing run."""

    layers: LayerStack
    toolpaths: ToolpathStack
    gcode: GcodeProgram


def slice_model(shape: Shape, profile: Profile, *, keep_position: bool = False,
                name: str = "model", progress: StageProgress | None = None) -> SliceResult:
    """Slice ``shape`` for the printer in ``profile``.

    Reads like the stages it chains: sample the layers, plan toolpaths, write G-code.
    """

    def stage(label: str) -> Callable[[int, int], None] | None:
        if progress is None:
            return None
        return lambda done, total: progress(label, done, total)

    m = profile.machine
    layers = slice_layers(shape, layer_height=profile.print.layer_height,
                          pitch=profile.print.resolution, bed=(m.bed_x, m.bed_y, m.max_z),
                          keep_position=keep_position, progress=stage("sampling"),
                          first_layer_height=profile.print.first_layer_height)
    toolpaths = plan_layers(layers, profile.print, progress=stage("toolpaths"),
                            nozzle=m.nozzle_diameter)
    for first in toolpaths.layers[:1]:
        _check_skirt(first, m.bed_x, m.bed_y)
    thumbs = thumbnail_block(shape, parse_sizes(profile.gcode.thumbnails))
    gcode = emit_gcode(toolpaths, profile, name, progress=stage("gcode"), thumbnails=thumbs)
    return SliceResult(layers, toolpaths, gcode)


def stream_program(shape: Shape, profile: Profile, *, name: str = "model",
                   keep_position: bool = False, start_sent: bool = False,
                   progress: StageProgress | None = None) -> Iterator[str]:
    """The stages of :func:`slice_model` run layer by layer: G-code text as it is made.

    The z range and the footprint are found now, so a model that does not fit
    fails here; the returned iterator then samples, plans and writes each layer
    while the layers above it are still to come (all of them are sampled first
    when the profile asks for support). The moves equal :func:`slice_model`'s
    up to the placement (centred on the model's footprint, not on the union of
    its sampled sections); M73 counts layers (see
    :func:`~slicer.gcode.stream_gcode`). ``progress`` gets ``("sampling", done,
    total)`` as layers arrive. With ``start_sent`` the header and what
    :func:`~slicer.gcode.start_block` gave are left out.
    """
    m = profile.machine
    stream = stream_layers(shape, layer_height=profile.print.layer_height,
                           pitch=profile.print.resolution, bed=(m.bed_x, m.bed_y, m.max_z),
                           keep_position=keep_position,
                           first_layer_height=profile.print.first_layer_height)

    def sampled() -> Iterator[Layer]:
        for layer in stream.layers:
            if progress is not None:
                progress("sampling", layer.index + 1, stream.count)
            yield layer

    def checked(plans: Iterator[LayerPlan]) -> Iterator[LayerPlan]:
        for plan in plans:
            if plan.index == 0:
                _check_skirt(plan, m.bed_x, m.bed_y)
            yield plan

    plans = checked(iter_plans(sampled(), stream.count, profile.print, nozzle=m.nozzle_diameter))
    return stream_gcode(plans, stream.count, profile, name, start_sent=start_sent)


def _check_skirt(first: LayerPlan, bed_x: float, bed_y: float) -> None:
    """The first layer's skirt and brim must lie on the bed."""
    for path in first.skirt:
        lo, hi = path.points.min(axis=0), path.points.max(axis=0)
        if lo[0] < 0 or lo[1] < 0 or hi[0] > bed_x or hi[1] > bed_y:
            raise SlicingError("the skirt does not fit the bed: reduce skirt_distance or "
                               "skirt_loops (--set skirt_loops=0)")
