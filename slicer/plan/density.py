"""Field-graded sparse infill: a density at every point instead of one number.

A field gives a density in 0..1 at points of the bed (mm). Line patterns are
banded: the sparse area is split into regions of one density each, the field
rounded to :data:`BAND_STEP` on a lattice :data:`BAND_PITCH` apart, and each
region is filled at its density, its lines on the bed-fixed grid of that
density (so a band stacks from layer to layer). The gyroid grades continuously
(:func:`slicer.plan.patterns.graded_gyroid`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from frep.contours import polygons_of
from frep.eval_array import evaluate_xyz
from frep.shape import Shape
from slicer.errors import SlicingError
from slicer.plan.infill import fill_pattern, order_lines
from slicer.plan.patterns import graded_gyroid
from slicer.plan.toolpaths import Feature, Path
from slicer.settings.density import FieldSpec

__all__ = ["BAND_PITCH", "BAND_STEP", "BedField", "density_bands", "graded_fill",
           "resolve_density"]

#: Line patterns change density in steps of this much (5 %).
BAND_STEP = 0.05

#: The lattice (mm) a field is sampled on to find its bands.
BAND_PITCH = 0.5

#: ``f(x, y, z) -> density`` for (n,) arrays of model coordinates.
Field = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class BedField:
    """A density field on the bed: ``field`` in model coordinates, ``offset`` from model
    to bed; ``surface`` (D0, D1, MM) grades by depth below each layer's outline instead.

    ``spec`` names it in the G-code header and in errors.
    """

    spec: str
    field: Field | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    surface: tuple[float, float, float] | None = None

    @property
    def nominal(self) -> float:
        """A representative density (for guesses of time before slicing)."""
        return (self.surface[0] + self.surface[1]) / 2 if self.surface else 0.5

    def at(self, xy: np.ndarray, z: float, outline: BaseGeometry | None = None) -> np.ndarray:
        """Densities at bed points ``xy`` (n, 2) of height ``z``; ``outline`` is the island
        whose boundary a ``surface`` field measures depth from."""
        if self.surface is not None:
            d0, d1, depth = self.surface
            if outline is None or outline.is_empty:
                return np.full(len(xy), d0)
            dist = shapely.distance(outline.boundary, shapely.points(xy))
            return d1 + (d0 - d1) * np.clip(dist / depth, 0.0, 1.0)
        assert self.field is not None
        ox, oy, oz = self.offset
        x, y = xy[:, 0] - ox, xy[:, 1] - oy
        vals = np.asarray(self.field(x, y, np.full(len(x), z - oz)), dtype=np.float64)
        vals = np.broadcast_to(vals, x.shape)
        bad = ~((vals >= -1e-9) & (vals <= 1 + 1e-9))
        if bad.any():
            k = int(np.argmax(bad))
            raise SlicingError(f"[print] infill_density: the field {self.spec} gives "
                               f"{vals[k]:g} at ({xy[k, 0]:.2f}, {xy[k, 1]:.2f}, {z:.2f}) on "
                               "the bed; a density must be 0 to 1")
        return np.clip(vals, 0.0, 1.0)


def _shape_field(shape: Shape) -> Field:
    tape = shape.tape

    def f(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        return evaluate_xyz(tape, x, y, z)

    return f


def resolve_density(density: object, shape: Shape,
                    offset: tuple[float, float, float]) -> float | BedField:
    """``infill_density`` as the planner takes it: a number, or a :class:`BedField`.

    ``density`` is a number, a :class:`~slicer.settings.density.FieldSpec`, a
    frep shape (its field value is the density) or a callable ``f(x, y, z)`` of
    (n,) model-coordinate arrays; ``shape`` is the model (for its attributes).
    """
    if isinstance(density, int | float):
        return float(density)
    if isinstance(density, BedField):
        return density
    if isinstance(density, FieldSpec):
        return _named(density, shape, offset)
    if isinstance(density, Shape):
        return BedField("a frep shape", _shape_field(density), offset)
    if callable(density):
        name = getattr(density, "__name__", "a Python function")
        return BedField(name, density, offset)  # type: ignore[arg-type]
    raise SlicingError(f"[print] infill_density: expected a number, a named field, a frep "
                       f"shape or a function of (x, y, z) (got {type(density).__name__})")


def _named(spec: FieldSpec, shape: Shape, offset: tuple[float, float, float]) -> BedField:
    if spec.kind == "surface":
        d0, d1, depth = spec.numbers
        return BedField(str(spec), None, offset, (d0, d1, depth))
    if spec.kind == "attribute":
        n = int(spec.numbers[0])
        attrs = getattr(shape, "attributes", ())
        if len(attrs) < n:
            raise SlicingError(f"[print] infill_density: {spec} needs a HyperFun model that "
                               f"sets s[{n}] (this model has {len(attrs)} attributes)")
        return BedField(str(spec), _shape_field(Shape(attrs[n - 1])), offset)
    from frep import hyperfun  # the HyperFun reader, only for this field

    try:
        source = hyperfun.load(spec.path, object=spec.object or None)
    except (OSError, ValueError) as exc:
        raise SlicingError(f"[print] infill_density: {spec}: {exc}") from None
    return BedField(str(spec), _shape_field(source), offset)


def density_bands(area: BaseGeometry, field: BedField, z: float,
                  outline: BaseGeometry | None = None) -> list[tuple[float, BaseGeometry]]:
    """``area`` split into regions of one density each, rounded to :data:`BAND_STEP`:
    ``(density, region)`` pairs, densest first, regions of density 0 left out."""
    if area.is_empty:
        return []
    if field.surface is not None and outline is not None:
        return _surface_bands(area, field.surface, outline)
    x0, y0, x1, y1 = area.bounds
    p = BAND_PITCH
    i0, i1 = math.floor(x0 / p), math.ceil(x1 / p)
    j0, j1 = math.floor(y0 / p), math.ceil(y1 / p)
    ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
    centres = np.column_stack([(ii.ravel() + 0.5) * p, (jj.ravel() + 0.5) * p])
    levels = np.round(field.at(centres, z, outline) / BAND_STEP).astype(np.int64)
    out = []
    for level in sorted(set(levels.tolist()), reverse=True):
        if level <= 0:
            continue
        pick = levels == level
        cells = shapely.box(centres[pick, 0] - p / 2, centres[pick, 1] - p / 2,
                            centres[pick, 0] + p / 2, centres[pick, 1] + p / 2)
        # Simplified, the cells' staircase becomes the straight edge it follows.
        region = shapely.union_all(cells).simplify(p).intersection(area)
        parts = [q for q in polygons_of(region) if q.area > 1e-6]
        if parts:
            out.append((level * BAND_STEP, shapely.MultiPolygon(parts) if len(parts) > 1
                        else parts[0]))
    return out


def _surface_bands(area: BaseGeometry, surface: tuple[float, float, float],
                   outline: BaseGeometry) -> list[tuple[float, BaseGeometry]]:
    """The bands of a ``surface`` field: the island's inward offsets at the depths where
    the rounded density changes."""
    d0, d1, depth = surface
    lo, hi = round(d0 / BAND_STEP), round(d1 / BAND_STEP)
    if lo == hi:
        return [(lo * BAND_STEP, area)] if lo > 0 else []
    sign = 1 if hi > lo else -1
    levels = list(range(hi, lo - sign, -sign))  # from the surface inward
    out = []
    outer = outline
    for n, level in enumerate(levels):
        # Level k holds where the density rounds to it: up to the depth halfway to the next.
        if n + 1 < len(levels):
            edge = ((level - sign * 0.5) * BAND_STEP - d1) / (d0 - d1) * depth
            inner = outline.buffer(-edge)
        else:
            inner = Polygon()
        band = outer.difference(inner).intersection(area) if not inner.is_empty else \
            outer.intersection(area)
        parts = [q for q in polygons_of(band) if q.area > 1e-6]
        if parts and level > 0:
            out.append((level * BAND_STEP, shapely.MultiPolygon(parts) if len(parts) > 1
                        else parts[0]))
        outer = inner
        if outer.is_empty:
            break
    return out


def graded_fill(sparse: BaseGeometry, field: BedField, region: BaseGeometry, pattern: str,
                angle: float, index: int, z: float, height: float, width: float,
                pos: tuple[float, float], spacing: float) -> list[Path]:
    """Sparse infill of ``sparse`` (layer ``index``, top ``z``, ``height`` thick) at the
    densities ``field`` gives: the gyroid graded continuously, other patterns band by
    band (:func:`density_bands`). The field is read at the layer's mid-height;
    ``region`` is the island, lines are ``width`` wide and fill bands ``spacing`` wide."""
    mid = z - height / 2
    if pattern == "gyroid":
        lines = graded_gyroid(sparse, spacing, lambda xy: field.at(xy, mid, region), z,
                              BAND_STEP)
        return [Path(Feature.INTERNAL_INFILL, a, False, width) for a in order_lines(lines, pos)]
    out: list[Path] = []
    for d, band in density_bands(sparse, field, mid, region):
        paths = fill_pattern(band, pattern, min(d, 1.0), width, angle, index, z, pos,
                             spacing=spacing)
        if paths:
            out.extend(paths)
            end = paths[-1].points[-1]
            pos = (float(end[0]), float(end[1]))
    return out
