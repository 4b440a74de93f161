"""What a G-code program lays down: each extrusion as the band its E implies, per layer,
compared with the exact section of the solid.

A bead's cross-section is the filament it was fed over the length it covers
(``E x filament area / length``). Spread over the layer height as a rectangle of
the same area, it is a flat band of width ``E x filament area / (length x height)``:
beads placed at the spacing their flow model intends just touch. The bands of
one layer, united, are what the layer covers; against the exact section of the
solid at mid-layer that gives the share left unfilled and the share laid twice.

Used by the tests and by ``bench/deposition.py``; works on the G-code of any
slicer (layers are told apart by the height extrusions run at).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LinearRing, LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from slicer.gcode.read import CATEGORY, iter_moves

__all__ = ["Band", "Coverage", "LayerBands", "bands_of", "box_section", "coverage",
           "sphere_section", "summary", "torus_section"]

#: Categories that are not part of the solid (the reader's names; extrusions with no
#: ``;TYPE:`` are the start and end G-code's, such as a purge line).
NOT_PART = ("Skirt/Brim", "Support", "Support interface", "Untyped")

_JOIN = {"join_style": "mitre", "mitre_limit": 3.0, "cap_style": "flat"}


@dataclass(frozen=True)
class Band:
    """One run of extrusion: ``points`` (n, 2) mm, the band ``width`` its E implies (mm),
    its reader ``category``, and whether it ends where it starts."""

    points: np.ndarray
    width: float
    category: str
    closed: bool

    def polygon(self) -> BaseGeometry:
        """The area the band covers."""
        if self.closed and len(self.points) >= 3:
            return LinearRing(self.points).buffer(self.width / 2, join_style="mitre",
                                                  mitre_limit=3.0)
        return LineString(self.points).buffer(self.width / 2, **_JOIN)


@dataclass(frozen=True)
class LayerBands:
    """The bands of one layer printed at height ``z`` (its top), ``height`` thick (mm)."""

    z: float
    height: float
    bands: tuple[Band, ...]


@dataclass(frozen=True)
class Coverage:
    """One layer against the exact section at its middle.

    ``unfilled`` and ``doubled`` are shares of the section's area: what no band
    covers, and the area bands cover more than once (the sum of band areas less
    their union). ``outside`` is the area covered outside the section, the same
    way. ``categories`` are the reader categories printed on the layer.
    """

    index: int
    z: float
    height: float
    area: float
    unfilled: float
    doubled: float
    outside: float
    categories: frozenset[str]


def _category(feature: str | None) -> str:
    if feature is None:
        return "Untyped"
    return CATEGORY.get(feature.lower(), feature)


@dataclass
class _Run:
    """Extrusion moves joined end to end while they are read."""

    points: list[tuple[float, float]]
    filament: float
    length: float
    category: str
    z: float

    def takes(self, z: float, category: str, per_mm: float,
              start: tuple[float, float]) -> bool:
        """Whether a move of ``per_mm`` filament from ``start`` continues this run."""
        mine = self.filament / self.length
        return (z == self.z and category == self.category and abs(per_mm - mine) <= 0.05 * mine
                and math.dist(self.points[-1], start) < 1e-4)


def bands_of(text: str, filament_diameter: float = 1.75) -> list[LayerBands]:
    """Every layer's extrusions as bands, bottom up.

    Consecutive extrusion moves that join end to end, of one category and of
    widths within 5% of each other, make one band whose width comes from their
    total E over their total length; a layer's height is the distance from the
    layer below (the first layer's is its z).
    """
    fil_area = math.pi * filament_diameter ** 2 / 4
    runs: dict[float, list[_Run]] = {}
    cur: _Run | None = None
    for move in iter_moves(text):
        if move.de <= 0 or move.length <= 1e-6:
            cur = None
            continue
        z, cat, pts = round(move.z, 4), _category(move.feature), move.points()
        if cur is not None and cur.takes(z, cat, move.de / move.length, pts[0]):
            cur.points.extend(pts[1:])
            cur.filament += move.de
            cur.length += move.length
        else:
            cur = _Run(list(pts), move.de, move.length, cat, z)
            runs.setdefault(z, []).append(cur)
    out = []
    below = 0.0
    for z in sorted(runs):
        h = z - below
        below = z
        bands = []
        for run in runs[z]:
            arr = np.asarray(run.points, dtype=float)
            closed = len(arr) > 3 and math.dist(arr[0], arr[-1]) < 1e-3
            bands.append(Band(arr[:-1] if closed else arr,
                              run.filament * fil_area / (run.length * h), run.category, closed))
        out.append(LayerBands(z, h, tuple(bands)))
    return out


def coverage(text: str, section: Callable[[float], BaseGeometry],
             filament_diameter: float = 1.75, *,
             exclude: Iterable[str] = NOT_PART) -> list[Coverage]:
    """Each layer of ``text`` against ``section(z)``, the exact section at height z (mm,
    bed coordinates), taken at the layer's middle; skirt, brim and support left out."""
    skip = set(exclude)
    out = []
    for i, layer in enumerate(bands_of(text, filament_diameter)):
        kept = [b for b in layer.bands if b.category not in skip]
        if not kept:
            continue
        exact = section(layer.z - layer.height / 2)
        polys = [b.polygon() for b in kept]
        union = shapely.union_all(polys)
        total = float(sum(p.area for p in polys))
        a = float(exact.area)
        if a <= 0:
            continue
        out.append(Coverage(i, layer.z, layer.height, a,
                            float(exact.difference(union).area) / a,
                            (total - float(union.area)) / a,
                            float(union.difference(exact).area) / a,
                            frozenset(b.category for b in kept)))
    return out


def summary(layers: list[Coverage], skip_first: int = 1, skip_last: int = 2,
            ) -> dict[str, float]:
    """Mean and worst unfilled and doubled share over ``layers`` but the first
    ``skip_first`` and the last ``skip_last``."""
    inner = layers[skip_first:len(layers) - skip_last] or layers
    unf = np.array([c.unfilled for c in inner])
    dbl = np.array([c.doubled for c in inner])
    return {"unfilled_mean": float(unf.mean()), "unfilled_worst": float(unf.max()),
            "doubled_mean": float(dbl.mean()), "doubled_worst": float(dbl.max()),
            "layers": float(len(inner))}


# -- exact sections of simple solids, in bed coordinates ------------------------------------

def sphere_section(radius: float, centre: tuple[float, float, float],
                   ) -> Callable[[float], BaseGeometry]:
    """The disc a ball of ``radius`` centred at ``centre`` cuts at height z."""
    cx, cy, cz = centre

    def at(z: float) -> BaseGeometry:
        r2 = radius * radius - (z - cz) ** 2
        return Point(cx, cy).buffer(math.sqrt(r2), quad_segs=256) if r2 > 0 else Polygon()
    return at


def torus_section(major: float, minor: float, centre: tuple[float, float, float],
                  ) -> Callable[[float], BaseGeometry]:
    """The ring a flat torus (radii ``major``, ``minor``) centred at ``centre`` cuts at z."""
    cx, cy, cz = centre

    def at(z: float) -> BaseGeometry:
        d2 = minor * minor - (z - cz) ** 2
        if d2 <= 0:
            return Polygon()
        d = math.sqrt(d2)
        return Point(cx, cy).buffer(major + d, quad_segs=256).difference(
            Point(cx, cy).buffer(max(major - d, 0.0), quad_segs=256))
    return at


def box_section(size: tuple[float, float, float], centre: tuple[float, float, float],
                ) -> Callable[[float], BaseGeometry]:
    """The rectangle a box of ``size`` centred at ``centre`` cuts at height z."""
    (sx, sy, sz), (cx, cy, cz) = size, centre

    def at(z: float) -> BaseGeometry:
        if abs(z - cz) >= sz / 2:
            return Polygon()
        return box(cx - sx / 2, cy - sy / 2, cx + sx / 2, cy + sy / 2)
    return at
