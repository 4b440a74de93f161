"""Narrow solid areas (the rings a sloped surface leaves) filled with concentric loops."""

from __future__ import annotations

import dataclasses

from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from frep.contours import polygons_of
from slicer.plan.flow import bead_spacing, width_for_spacing
from slicer.plan.toolpaths import Feature, Path
from slicer.plan.walls import plan_walls

__all__ = ["NARROW", "concentric_skin", "split_narrow"]

#: A solid area is narrow when it is less than this many line widths across.
NARROW = 4.0


def split_narrow(area: BaseGeometry, width: float) -> tuple[list[Polygon], list[Polygon]]:
    """The parts of ``area`` less than ``NARROW`` line widths across, and the others.

    A sloped surface leaves solid rings a few lines wide; hatched, each such
    ring is a zigzag of lines a few widths long, slow to print (every one
    starts and stops) and ragged on top.
    """
    narrow, wide = [], []
    for poly in polygons_of(area):
        (narrow if poly.buffer(-NARROW * width / 2).is_empty else wide).append(poly)
    return narrow, wide


def concentric_skin(parts: list[Polygon], feature: Feature, width: float, height: float,
                    min_width: float) -> list[Path]:
    """Loops around each part, outside in, and medial lines where a loop no longer
    fits, as walls are laid; all marked ``feature`` (a top skin is top surface
    whatever its pattern).

    The parts lie inside other walls, so the first loop's band abuts their
    band's edge and each further loop lies one bead spacing in. The loops are as
    wide as the part divides into: spacings between 0.8 and 1.25 times that of a
    bead of ``width`` (mm) at ``height`` (mm).
    """
    out: list[Path] = []
    spacing = bead_spacing(width, height)
    for poly in parts:
        # Loops a little wider or narrower than the line fill the ring with no strip
        # left over (a ring is 2 area / perimeter across).
        across = 2.0 * poly.area / poly.length
        n = max(1, round(across / spacing))
        sk = min(max(across / n, 0.8 * spacing), 1.25 * spacing)
        wk = width_for_spacing(sk, height)
        walls = plan_walls(poly, int(NARROW) + 1, wk, wk, height=height, first_inset=sk / 2,
                           external_first=True, thin_walls=True, gap_fill=True,
                           min_width=min_width, max_width=2 * width)
        out.extend(dataclasses.replace(p, feature=feature) for p in walls.paths)
    return out
