"""Stage 2: layer regions to toolpaths (walls, skins, bridges, infill, support, skirt, order)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from frep.contours import polygons_of
from slicer.parallel import Workers
from slicer.plan.density import BedField, graded_fill
from slicer.plan.flow import bead_spacing
from slicer.plan.infill import fill_pattern, hatch, hatch_rows
from slicer.plan.overhangs import split_overhangs
from slicer.plan.skins import concentric_skin, split_narrow
from slicer.plan.solid import solid_counts
from slicer.plan.support import (
    SupportLayer,
    iter_support,
    support_columns,
    support_islands,
)
from slicer.plan.toolpaths import Feature, Island, LayerPlan, Path, ToolpathStack
from slicer.plan.walls import Walls, loops_of, opening, place_seam, plan_walls
from slicer.sample.layers import Layer, LayerStack, narrow_features
from slicer.settings.fdm import Process

__all__ = ["SOLID_DENSITY", "bridge_direction", "iter_plans", "plan_layers", "skin_areas",
           "solid_counts"]

Progress = Callable[[int, int], None]
_EMPTY = Polygon()
# Styles as enums, not names: shapely looks a name up on every call, which was an
# eighth of the planner's time spent in offsets.
_MITRE = {"cap_style": shapely.BufferCapStyle.round, "join_style": shapely.BufferJoinStyle.mitre,
          "mitre_limit": 3.0}
_NO_SUPPORT = SupportLayer(_EMPTY, _EMPTY)

#: Bridge beads are spaced this much wider than they are (PrusaSlicer's choice).
BRIDGE_EXTRA_SPACING = 0.05

#: Sparse infill at this density or more is solid infill: one family of lines
#: spaced ``bead spacing / density`` apart abuts at 1, and crossing families
#: (grid, triangles) would lay much of the area twice.
SOLID_DENSITY = 1.0


def _union(polys: Sequence[BaseGeometry]) -> BaseGeometry:
    polys = [p for p in polys if not p.is_empty]
    return shapely.union_all(list(polys)) if polys else _EMPTY


def _areal(geom: BaseGeometry) -> BaseGeometry:
    """The polygons of ``geom`` alone: regions that touch at a vertex or along an edge
    intersect in points and lines too, which further overlays cannot always place."""
    if isinstance(geom, Polygon | MultiPolygon):
        return geom
    parts = polygons_of(geom)
    return MultiPolygon(parts) if len(parts) > 1 else (parts[0] if parts else _EMPTY)


def skin_areas(regions: list[BaseGeometry], i: int, top: int,
               bottom: int) -> tuple[BaseGeometry, BaseGeometry]:
    """Areas of layer ``i`` that must be solid: (exposed to the top, solid in all).

    A point is solid when any of the ``top`` layers above or ``bottom`` layers below
    lacks it (layers outside the stack are empty). The first result is the part
    with nothing directly above (printed as top solid infill).
    """
    here = regions[i]
    n = len(regions)

    def covered(ks: range) -> BaseGeometry:
        acc = here
        for k in ks:
            if k < 0 or k >= n:
                return _EMPTY
            if not _same(acc, regions[k]):
                acc = _areal(acc.intersection(regions[k]))
        return acc

    above = covered(range(i + 1, i + 1 + top)) if top else here
    below = covered(range(i - bottom, i)) if bottom else here
    both = above if _same(above, below) else _areal(above.intersection(below))
    solid = _EMPTY if _same(here, both) else _areal(here.difference(both))
    if not top:
        return _EMPTY, solid
    # What the next layer lacks is solid already (``above`` lies within the next
    # layer), so it is the exposed part as it stands: no overlay with ``solid``.
    if i + 1 >= n:
        return here, solid
    return (_EMPTY if _same(here, regions[i + 1]) else _areal(here.difference(regions[i + 1]))), \
        solid


def _same(a: BaseGeometry, b: BaseGeometry) -> bool:
    """Whether ``a`` and ``b`` are the same geometry, vertex for vertex (a prism's layers
    are: then their overlay is either one, and costs nothing)."""
    return a is b or shapely.equals_exact(a, b, 0.0)


def bridge_direction(area: BaseGeometry, anchors: BaseGeometry, spacing: float) -> float:
    """The line direction (degrees) that spans ``area`` from anchor to anchor.

    Each candidate direction (every 15 degrees) is scored by the share of its
    lines with both ends on ``anchors`` (the layer below); ties go to the
    direction with the shorter lines.
    """
    best, best_key = 0.0, (-1.0, 0.0)
    prepared = anchors.buffer(spacing / 2)
    shapely.prepare(prepared)
    for angle in range(0, 180, 15):
        rows = hatch_rows(area, spacing, float(angle))
        if not rows:
            continue
        ends = np.array([[seg[0], seg[-1]] for _, seg in rows]).reshape(-1, 2)
        ok = shapely.contains_xy(prepared, ends[:, 0], ends[:, 1]).reshape(-1, 2).all(axis=1)
        length = sum(float(np.hypot(*(seg[-1] - seg[0]))) for _, seg in rows)
        key = (float(ok.mean()), -length)
        if key > best_key:
            best, best_key = float(angle), key
    return best


@dataclass(frozen=True)
class _LayerCtx:
    """What every island of one layer shares."""

    index: int
    z: float
    width: float
    height: float
    exposed: BaseGeometry
    solid: BaseGeometry
    carried: BaseGeometry | None  # the layer below and its support top; None on the bed
    nozzle: float


def _infill_areas(fill: BaseGeometry, ctx: _LayerCtx, w: float, all_solid: bool,
                  top_keep: float,
                  ) -> tuple[BaseGeometry, BaseGeometry, BaseGeometry, BaseGeometry]:
    """(bridge, solid, top, sparse) parts of the infill area ``fill``.

    Solid areas narrower than an extrusion width (the slivers a sloped surface
    leaves) are not worth a zigzag: they join the sparse infill, which the walls
    of the layers above and below already cover. Top areas keep what is at least
    ``2 top_keep`` across (mm): nothing covers them. With ``all_solid`` (sparse
    lines that would abut) the whole area is solid and nothing is left to
    sparse infill.
    """
    top = fill.intersection(ctx.exposed)
    solid = (fill if all_solid else fill.intersection(ctx.solid)).difference(top)
    bridge: BaseGeometry = _EMPTY
    if ctx.carried is not None and not solid.is_empty:
        air = opening(solid.difference(ctx.carried), w / 2)
        if not air.is_empty:
            # Lines run on into the supported area on both sides, to anchor.
            bridge = air.buffer(2 * w).intersection(solid.union(top))
            solid, top = solid.difference(bridge), top.difference(bridge)
    top_ok = opening(top, top_keep)
    if all_solid:
        # No sparse infill to take the slivers: the top's go to the solid infill.
        return bridge, solid.union(top.difference(top_ok)), top_ok, _EMPTY
    solid_ok = opening(solid, w / 2)
    sparse = fill.difference(_union([bridge, top_ok, solid_ok]))
    return bridge, solid_ok, top_ok, sparse


def _island_paths(region: Polygon, ctx: _LayerCtx, proc: Process,
                  start: tuple[float, float], walls: Walls | None = None,
                  ) -> tuple[list[Path], Walls]:
    """The island's paths in print order, and its walls (``walls``, when given, are
    those of an equal region on a layer like this one: reused)."""
    w = ctx.width
    spacing = bead_spacing(w, ctx.height)
    if walls is None:
        walls = plan_walls(region, proc.perimeters, w,
                           ctx.width if ctx.index == 0 and proc.first_layer_width else
                           proc.outer_width, height=ctx.height,
                           external_first=proc.wall_order == "external-first",
                           thin_walls=proc.thin_walls, gap_fill=proc.fill_gaps,
                           min_width=proc.min_line_width, max_width=2 * w)
    out = list(walls.paths)
    if walls.inner.is_empty:
        return out, walls
    # Sparse lines reach into the innermost perimeter by the infill overlap; solid
    # lines, which abut each other and the wall, only by the solid overlap.
    grown = {o: walls.inner.buffer(o * w, **_MITRE).intersection(walls.infill_edge)
             if o > 0 else walls.inner
             for o in {proc.infill_overlap, proc.solid_infill_overlap}}
    fill = grown[max(grown)]
    density = proc.infill_density
    graded = isinstance(density, BedField)
    all_solid = not graded and density >= SOLID_DENSITY
    bridge, solid, top, sparse = _infill_areas(fill, ctx, w, all_solid,
                                               0.5 * proc.min_line_width
                                               if proc.narrow_skins == "concentric" else w / 2)
    if proc.solid_infill_overlap < max(grown):
        bridge, solid, top = (a if a.is_empty else a.intersection(grown[proc.solid_infill_overlap])
                              for a in (bridge, solid, top))
    if proc.infill_overlap < max(grown) and not sparse.is_empty:
        sparse = sparse.intersection(grown[proc.infill_overlap])
    angle = proc.infill_angle + 90.0 * (ctx.index % 2)
    last = out[-1].points[-1] if out else np.asarray(start)
    pos = (float(last[0]), float(last[1]))
    mono = proc.solid_pattern == "monotonic"
    for area, feature in ((solid, Feature.SOLID_INFILL), (bridge, Feature.BRIDGE_INFILL),
                          (top, Feature.TOP_SOLID_INFILL)):
        if area.is_empty:
            continue
        if feature is Feature.BRIDGE_INFILL:
            bw = ctx.nozzle * math.sqrt(proc.bridge_flow)
            bspacing = bw + BRIDGE_EXTRA_SPACING
            a = proc.bridge_angle if proc.bridge_angle >= 0 else \
                bridge_direction(area, ctx.carried or _EMPTY, bspacing)
            lines = hatch(area, bspacing, a, feature, bw, pos, monotonic=True,
                          area_mm2=proc.bridge_flow * math.pi * ctx.nozzle ** 2 / 4)
        else:
            lines = []
            if proc.narrow_skins == "concentric":
                # Narrow or not before the overlap: loops run along the walls and need
                # no overlap to bond, so they fill the area inside the walls only.
                inside = area.intersection(walls.inner)
                narrow, _ = split_narrow(inside, w)
                lines = concentric_skin(narrow, feature, w, ctx.height, proc.min_line_width)
                if narrow:
                    band = MultiPolygon(narrow).buffer(proc.solid_infill_overlap * w + 0.01,
                                                       **_MITRE)
                    area = opening(area.difference(band), w / 4)
            if not area.is_empty:
                lines += hatch(area, spacing, angle, feature, w, pos, monotonic=mono)
        if lines:
            out.extend(lines)
            pos = (float(lines[-1].points[-1][0]), float(lines[-1].points[-1][1]))
    if graded and not sparse.is_empty:
        out.extend(graded_fill(sparse, density, region, proc.infill_pattern, proc.infill_angle,
                               ctx.index, ctx.z, ctx.height, w, pos, spacing))
    elif not graded and density > 0 and not sparse.is_empty:
        out.extend(fill_pattern(sparse, proc.infill_pattern, density, w,
                                proc.infill_angle, ctx.index, ctx.z, pos, spacing=spacing))
    return out, walls


def _first_layer_loops(first: Sequence[Polygon], proc: Process, support: BaseGeometry,
                       ) -> tuple[Path, ...]:
    """Skirt loops (outermost first) and brim loops (outermost first, ending at the part)."""
    if not first:
        return ()
    w = proc.width_on(0)
    step = bead_spacing(w, proc.first_layer_height)  # brim and skirt loops abut
    base = _union([*first, support])
    brim: list[Path] = []
    if proc.brim_width > 0:
        for k in range(max(1, math.floor(proc.brim_width / step + 1e-9))):
            for p in polygons_of(base.buffer(w / 2 + k * step, quad_segs=8)):
                brim.extend(loops_of(Polygon(p.exterior), Feature.SKIRT, w))
        brim.reverse()
    skirt: list[Path] = []
    if proc.skirt_loops:
        hull = MultiPolygon(polygons_of(base)).convex_hull
        reach = proc.skirt_distance + w / 2 + (proc.brim_width if brim else 0.0)
        for k in range(proc.skirt_loops):
            skirt.extend(loops_of(hull.buffer(reach + k * step, quad_segs=8), Feature.SKIRT, w))
    return tuple(reversed(skirt)) + tuple(brim)


def _order_regions(regions: Sequence[Polygon], pos: tuple[float, float]) -> list[Polygon]:
    left = list(regions)
    rings = [r.exterior for r in left]
    out = []
    while left:
        k = int(np.argmin(shapely.distance(rings, shapely.Point(pos)))) if len(left) > 1 else 0
        r = left.pop(k)
        rings.pop(k)
        out.append(r)
        c = r.exterior.coords[0]
        pos = (c[0], c[1])
    return out


def _with_seams(paths: list[Path], pos: tuple[float, float], mode: str,
                previous: np.ndarray | None, rng: np.random.Generator,
                seams: list[np.ndarray]) -> list[Path]:
    """Start each closed loop at its seam; the seams chosen are appended to ``seams``."""
    out = []
    cur = pos
    for p in paths:
        if p.closed:
            pts = place_seam(p.points, mode, cur, previous, rng)
            p = Path(p.feature, pts, True, p.width, p.area)
            seams.append(pts[0])
            cur = (float(pts[0][0]), float(pts[0][1]))
        else:
            cur = (float(p.points[-1][0]), float(p.points[-1][1]))
        out.append(p)
    return out


def plan_layers(stack: LayerStack, proc: Process, progress: Progress | None = None, *,
                nozzle: float = 0.4, workers: Workers = None) -> ToolpathStack:
    """Turn every layer's regions into ordered toolpaths.

    ``nozzle`` (mm) sizes the round beads of bridges; ``workers`` make the
    support layers (see :func:`iter_plans`).
    """
    plans = []
    for plan in iter_plans(stack.layers, len(stack.layers), proc, nozzle=nozzle,
                           workers=workers):
        plans.append(plan)
        if progress is not None:
            progress(len(plans), len(stack.layers))
    return ToolpathStack(tuple(plans))


def iter_plans(layers: Iterable[Layer], count: int, proc: Process, *,
               nozzle: float = 0.4, workers: Workers = None) -> Iterator[LayerPlan]:
    """Plan ``count`` layers as they arrive, bottom up, yielding each plan when it is ready.

    A layer is planned once the ``top_layers`` above it are known (its top skins
    depend on them); with support, all layers are read first, because a column
    hangs from any overhang above. The plans equal :func:`plan_layers`'s.
    ``workers`` (an executor or a number of local processes) make the support
    layers ahead of the planner.
    """
    if not isinstance(proc.infill_density, int | float | BedField):
        raise TypeError("infill_density is a field: make it a BedField first "
                        "(slicer.pipeline.graded)")
    source = iter(layers)
    known: list[Layer] = []
    regions: list[BaseGeometry] = []

    def pull(upto: int) -> None:
        while len(known) <= min(upto, count - 1):
            layer = next(source, None)
            if layer is None:
                raise ValueError(f"{count} layers were announced, {len(known)} arrived")
            known.append(layer)
            regions.append(_union(layer.regions))

    supports = None
    if proc.support_material != "none" and count:
        pull(count - 1)
        heights = [layer.height for layer in known] if proc.adaptive_layers else known[0].height
        supports = iter_support(support_columns(regions, heights, proc), workers)
    made: list[SupportLayer] = []

    def support(k: int) -> SupportLayer:
        # Supports arrive in layer order, made ahead in other processes.
        if supports is None:
            return _NO_SUPPORT
        while len(made) <= k:
            made.append(next(supports))
        return made[k]

    try:
        pos = (0.0, 0.0)
        rng = np.random.default_rng(0)
        previous: np.ndarray | None = None
        last_walls: list[Walls] = []
        narrow: list[Polygon] = []
        for i in range(count):
            pull(i + max(1, proc.top_layers))
            top, bottom = proc.top_layers, proc.bottom_layers
            if proc.adaptive_layers:
                top, bottom = _skin_counts(known, pull, i, proc)
            layer = known[i]
            w = proc.width_on(i)
            exposed, solid = skin_areas(regions, i, top, bottom)
            carried = None
            if i > 0:
                sup = support(i - 1)
                carried = _union([regions[i - 1], sup.interface, sup.body])
            ctx = _LayerCtx(i, layer.z, w, layer.height, exposed, solid, carried, nozzle)
            skirt = ()
            if i == 0:
                skirt = _first_layer_loops(layer.regions, proc, _support_area(support(0)))
            if skirt:
                pos = tuple(skirt[-1].points[0])  # type: ignore[assignment]
            sup_islands = support_islands(support(i), proc, i, w, pos)
            if sup_islands:
                end = sup_islands[-1].paths[-1].points[-1]
                pos = (float(end[0]), float(end[1]))
            seams: list[np.ndarray] = []
            # A prism's layers repeat: walls and notes of an equal layer with the same
            # widths are the same (the first layer's widths are its own).
            repeat = (i >= 2 and w == proc.width_on(i - 1) and layer.height == known[i - 1].height
                      and len(layer.regions) == len(known[i - 1].regions)
                      and all(_same(a, b) for a, b in zip(layer.regions, known[i - 1].regions,
                                                          strict=True)))
            islands, pos, last_walls = _islands(layer, ctx, proc, pos, previous, rng, seams,
                                                last_walls if repeat else None)
            previous = np.array(seams) if seams else previous
            if not repeat:
                narrow = narrow_features(list(layer.regions), proc.extrusion_width)
            floating = 0
            if i > 0 and supports is None:
                floating = sum(1 for r in layer.regions if not r.intersects(regions[i - 1]))
            yield LayerPlan(layer.index, layer.z, layer.height, skirt, tuple(islands),
                            tuple(sup_islands), tuple(narrow), floating)
    finally:
        if supports is not None:
            supports.close()  # stops the processes making support ahead


def _skin_counts(known: list[Layer], pull: Callable[[int], None], i: int,
                 proc: Process) -> tuple[int, int]:
    """:func:`solid_counts` for layer ``i``, with enough layers above it read first: the
    skins are ``top_layers`` and ``bottom_layers`` times ``layer_height`` thick."""
    thick = proc.top_layers * proc.layer_height
    while known[-1].z < known[i].z + thick:
        before = len(known)
        pull(len(known))
        if len(known) == before:
            break  # the top of the stack
    tops = [layer.z for layer in known]
    heights = [layer.height for layer in known]
    return solid_counts(tops, heights, i, thick, proc.bottom_layers * proc.layer_height)


def _islands(layer: Layer, ctx: _LayerCtx, proc: Process, pos: tuple[float, float],
             previous: np.ndarray | None, rng: np.random.Generator, seams: list[np.ndarray],
             known: Sequence[Walls] | None = None,
             ) -> tuple[list[Island], tuple[float, float], list[Walls]]:
    """The layer's islands in print order, where the nozzle ends, and each region's
    walls (in ``layer.regions`` order); the seams chosen are appended to ``seams``.
    ``known``: the walls of a layer whose regions and widths equal these."""
    islands = []
    at = {id(r): k for k, r in enumerate(layer.regions)}
    walls: list[Walls | None] = [None] * len(layer.regions)
    for region in _order_regions(layer.regions, pos):
        k = at[id(region)]
        raw, walls[k] = _island_paths(region, ctx, proc, pos,
                                      known[k] if known is not None else None)
        paths = _with_seams(raw, pos, proc.seam, previous, rng, seams)
        if proc.overhangs:
            paths = split_overhangs(paths, ctx.carried)
        if paths:
            islands.append(Island(region, tuple(paths)))
            end = paths[-1].points[-1 if not paths[-1].closed else 0]
            pos = (float(end[0]), float(end[1]))
    return islands, pos, walls  # type: ignore[return-value]


def _support_area(layer: SupportLayer) -> BaseGeometry:
    return _union([layer.body, layer.interface])
