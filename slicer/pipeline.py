"""The slicing pipeline: model -> layer regions -> toolpaths -> G-code."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import numpy as np
import shapely

from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.gcode import GcodeProgram, emit_gcode, stream_gcode
from slicer.parallel import Workers
from slicer.plan.density import resolve_density
from slicer.plan.flow import bead_spacing
from slicer.plan.planner import iter_plans, plan_layers
from slicer.plan.toolpaths import LayerPlan, ToolpathStack
from slicer.sample.heights import AdaptiveLayers
from slicer.sample.layers import Layer, LayerStack, format_ranges, slice_layers, stream_layers
from slicer.settings.fdm import Process, Profile, parse_sizes

__all__ = ["ProgramStream", "SliceResult", "adaptive_layers", "graded", "slice_model",
           "slice_notes",
           "slice_warnings", "stream_program"]

#: ``progress(stage, done, total)``; stage is "sampling", "toolpaths" or "gcode".
StageProgress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class SliceResult:
    """Every artifact of one slicing run."""

    layers: LayerStack
    toolpaths: ToolpathStack
    gcode: GcodeProgram
    #: What the stages found for the user: mesh repairs, open holes, self-intersections
    #: and features narrower than a line (:func:`slice_notes`).
    notes: tuple[str, ...] = ()
    #: What will go wrong on the printer unless the user acts (:func:`slice_warnings`).
    warnings: tuple[str, ...] = ()


def slice_model(shape: Shape, profile: Profile, *, keep_position: bool = False,
                name: str = "model", progress: StageProgress | None = None,
                workers: Workers = None) -> SliceResult:
    """Slice ``shape`` for the printer in ``profile``.

    Reads like the stages it chains: sample the layers, plan toolpaths, write G-code.
    ``workers`` (an executor of :func:`slicer.parallel.open_executor`, or a number
    of local processes) sample the layers and make the support; the G-code does
    not depend on it.
    """

    def stage(label: str) -> Callable[[int, int], None] | None:
        if progress is None:
            return None
        return lambda done, total: progress(label, done, total)

    m = profile.machine
    layers = slice_layers(shape, layer_height=profile.print.layer_height,
                          pitch=profile.print.resolution, bed=(m.bed_x, m.bed_y, m.max_z),
                          keep_position=keep_position, progress=stage("sampling"),
                          first_layer_height=profile.print.first_layer_height,
                          adaptive=adaptive_layers(profile.print), workers=workers)
    proc = graded(profile.print, shape, layers.placement.offset)
    toolpaths = plan_layers(layers, proc, progress=stage("toolpaths"), nozzle=m.nozzle_diameter,
                            workers=workers)
    for first in toolpaths.layers[:1]:
        _check_skirt(first, m.bed_x, m.bed_y)
    thumbs, sizes = "", parse_sizes(profile.gcode.thumbnails)
    if sizes:
        from slicer.preview.thumbnails import thumbnail_block  # the renderer, when asked for

        thumbs = thumbnail_block(shape, sizes, layers)
    gcode = emit_gcode(toolpaths, profile, name, progress=stage("gcode"), thumbnails=thumbs)
    notes = slice_notes(shape, layers.layers, toolpaths.layers, profile.print.extrusion_width)
    warnings = slice_warnings(toolpaths.layers)
    return SliceResult(layers, toolpaths, gcode, tuple(notes), tuple(warnings))


class ProgramStream:
    """G-code text as it is made, layer by layer; iterated once.

    :meth:`notes` gives what the stages found in the layers made so far (all
    of them once the stream is exhausted), the same notes as
    :attr:`SliceResult.notes`.
    """

    def __init__(self, shape: Shape, blocks: Iterator[str], layers: list[Layer],
                 plans: list[LayerPlan], width: float) -> None:
        self._shape, self._blocks, self._width = shape, blocks, width
        self._layers, self._plans = layers, plans

    def __iter__(self) -> Iterator[str]:
        return self._blocks

    def notes(self) -> list[str]:
        """Notes for the user on the layers streamed so far."""
        return slice_notes(self._shape, self._layers, self._plans, self._width)

    def warnings(self) -> list[str]:
        """Warnings on the layers streamed so far (:func:`slice_warnings`)."""
        return slice_warnings(self._plans)


def stream_program(shape: Shape, profile: Profile, *, name: str = "model",
                   keep_position: bool = False, start_sent: bool = False,
                   progress: StageProgress | None = None,
                   workers: Workers = None) -> ProgramStream:
    """The stages of :func:`slice_model` run layer by layer: G-code text as it is made.

    The z range and the footprint are found now, so a model that does not fit
    fails here; the returned stream then samples, plans and writes each layer
    while the layers above it are still to come (all of them are sampled first
    when the profile asks for support). The moves equal :func:`slice_model`'s;
    M73 counts layers (see :func:`~slicer.gcode.stream_gcode`). ``progress``
    gets ``("sampling", done, total)`` as layers arrive. With ``start_sent``
    the header and what :func:`~slicer.gcode.start_block` gave are left out.
    ``workers`` are as for :func:`slice_model`.
    """
    m = profile.machine
    stream = stream_layers(shape, layer_height=profile.print.layer_height,
                           pitch=profile.print.resolution, bed=(m.bed_x, m.bed_y, m.max_z),
                           keep_position=keep_position,
                           first_layer_height=profile.print.first_layer_height,
                           adaptive=adaptive_layers(profile.print), workers=workers)
    seen: list[Layer] = []
    planned: list[LayerPlan] = []

    def sampled() -> Iterator[Layer]:
        for layer in stream.layers:
            seen.append(layer)
            if progress is not None:
                progress("sampling", layer.index + 1, stream.count)
            yield layer

    def checked(plans: Iterator[LayerPlan]) -> Iterator[LayerPlan]:
        for plan in plans:
            if plan.index == 0:
                _check_skirt(plan, m.bed_x, m.bed_y)
            planned.append(plan)
            yield plan

    proc = graded(profile.print, shape, stream.placement.offset)
    plans = checked(iter_plans(sampled(), stream.count, proc, nozzle=m.nozzle_diameter,
                               workers=workers))
    sizes = stream.sizes()
    weights = None if sizes is None else layer_weights(sizes, profile)
    blocks = stream_gcode(plans, stream.count, profile, name, start_sent=start_sent,
                          weights=weights)
    return ProgramStream(shape, blocks, seen, planned, profile.print.extrusion_width)


def adaptive_layers(proc: Process) -> AdaptiveLayers | None:
    """The bounds of adaptive layer heights in ``proc``, or None when layers are uniform."""
    if not proc.adaptive_layers:
        return None
    return AdaptiveLayers(proc.layer_height_min, proc.layer_height_max, proc.cusp_height,
                          proc.layer_height_ratio)


def graded(proc: Process, shape: Shape, offset: tuple[float, float, float]) -> Process:
    """``proc`` with a density field (named, a shape or a function) made into the
    :class:`~slicer.plan.density.BedField` the planner reads; a number stays as it is."""
    if isinstance(proc.infill_density, int | float):
        return proc
    return dataclasses.replace(proc, infill_density=resolve_density(proc.infill_density, shape,
                                                                    offset))


def layer_weights(sizes: np.ndarray, profile: Profile) -> list[float]:
    """A guess of each layer's printing time, s, from its coarse ``sizes`` ((n, 2): area
    mm^2 and outline mm, :meth:`~slicer.sample.layers.LayerStream.sizes`).

    Walls are the outline at the external perimeter speed and again at the
    perimeter speed for each further loop (the first layer all at its speed
    cap); the inside is lines one bead spacing apart, at the infill density and speed, or
    solid at the solid speed where it is a bottom layer, a top one, or lies
    under less area ``top_layers`` above (what a layer exposes is solid); a
    second per layer for its change and travel. Only the ratios matter: the
    stream scales them by the time the layers done took.
    """
    p, v = profile.print, profile.speed
    area, outline = sizes[:, 0], sizes[:, 1]
    n = len(area)
    covered = np.array([area[i + 1:i + 1 + p.top_layers].min()
                        if i + p.top_layers < n else 0.0 for i in range(n)])
    solid = np.maximum(area - covered, 0.0)
    solid[:p.bottom_layers] = area[:p.bottom_layers]
    sparse = area - solid
    unit = bead_spacing(p.extrusion_width, p.layer_height)
    walls = outline * (1 / v.external_perimeter + max(p.perimeters - 1, 0) / v.perimeter)
    density = p.infill_density if isinstance(p.infill_density, int | float) else \
        float(getattr(p.infill_density, "nominal", 0.5))
    time = walls + sparse / unit * density / v.infill + solid / unit / v.solid_infill + 1.0
    time[0] = (walls[0] + area[0] / unit) / min(v.first_layer, v.perimeter) + 1.0
    return [float(t) for t in time]


#: A model whose every side is shorter than this (mm) was likely made in other units.
TINY = 5.0


def slice_warnings(plans: Iterable[LayerPlan]) -> list[str]:
    """What will print wrongly unless the user acts: a model too small to have been meant
    in millimetres, islands that start in mid-air."""
    plans = list(plans)
    out = _size_warning(plans)
    floating = [p for p in plans if p.floating]
    if not floating:
        return out
    count = sum(p.floating for p in floating)
    where = format_ranges([p.index for p in floating])
    return [*out, f"{count} island{'s' if count > 1 else ''} start{'' if count > 1 else 's'} "
            f"in mid-air, with nothing below, on layer{'s' if len(floating) > 1 else ''} "
            f"{where}: turn on support (--set support_material=everywhere)"]


def _size_warning(plans: list[LayerPlan]) -> list[str]:
    regions = [i.outline for p in plans for i in p.islands]
    if not regions:
        return []
    x0, y0, x1, y1 = shapely.total_bounds(regions)
    size = (x1 - x0, y1 - y0, plans[-1].z)
    if max(size) >= TINY:
        return []
    dims = " x ".join(f"{d:.1f}" for d in size)
    return [f"the model is only {dims} mm; if it was made in other units, scale it "
            "(--units 10 for centimetres, 25.4 for inches on a HyperFun model)"]


def slice_notes(shape: Shape, layers: Iterable[Layer], plans: Iterable[LayerPlan],
                width: float) -> list[str]:
    """What the stages found, in lines for the user.

    A mesh's repairs (from loading), the layers that cross holes the repair
    left open or where the mesh self-intersects (found when each layer was
    cut), and the layers with features narrower than ``width`` (found by the
    planner). Nothing is recomputed.
    """
    out: list[str] = []
    narrow = [p.index for p in plans if p.narrow]
    if narrow:
        out.append(f"features narrower than one extrusion width ({width:g} mm) on layers "
                   f"{format_ranges(narrow)}")
    repair = getattr(shape, "repair", None)  # only meshes carry a repair report
    if repair is None:
        return out
    out.extend(repair.notes())
    layers = list(layers)
    holes = [layer.index for layer in layers if layer.open_hole]
    if holes:
        out.append(f"{repair.name}: layers {format_ranges(holes)} cross holes left open")
    crossed = [layer.index for layer in layers if layer.crossings]
    if crossed:
        out.append(f"{repair.name}: self-intersecting (overlapping shells united) on "
                   f"layers {format_ranges(crossed)}")
    return out


def _check_skirt(first: LayerPlan, bed_x: float, bed_y: float) -> None:
    """The first layer's skirt and brim must lie on the bed."""
    for path in first.skirt:
        lo, hi = path.points.min(axis=0), path.points.max(axis=0)
        if lo[0] < 0 or lo[1] < 0 or hi[0] > bed_x or hi[1] > bed_y:
            raise SlicingError("the skirt does not fit the bed: reduce skirt_distance or "
                               "skirt_loops (--set skirt_loops=0)")
