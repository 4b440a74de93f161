"""The bead's flow model: its cross-section, and how far apart abutting beads lie.

A bead of width ``w`` laid ``h`` high is a rectangle with semicircular sides:
cross-section ``(w - h) h + pi h^2 / 4`` mm^2, the area E is computed from.
Spread flat over the layer height that is a band ``w - h (1 - pi/4)`` wide, so
neighbouring beads (perimeter to perimeter, solid line to solid line, loops of a
skin, gap fill beside a wall) are laid that far apart: the layer is filled with
neither gap nor double material. On the model's surface the bead's round side
reaches ``w / 2`` from its centre, which is where the external perimeter's
outer edge sits.
"""

from __future__ import annotations

import math

__all__ = ["ROUND_LOSS", "bead_area", "bead_spacing", "width_for_spacing"]

#: Width a bead loses to its round sides, per mm of height: ``1 - pi/4``.
ROUND_LOSS = 1.0 - math.pi / 4


def bead_area(width: float, height: float) -> float:
    """Cross-section of a bead ``width`` wide and ``height`` high, mm^2."""
    return (width - height) * height + math.pi * height * height / 4


def bead_spacing(width: float, height: float) -> float:
    """Distance between the centres of two abutting beads of ``width`` and ``height``, mm."""
    return width - height * ROUND_LOSS


def width_for_spacing(spacing: float, height: float) -> float:
    """The bead width (mm) that fills a band ``spacing`` mm wide at ``height``."""
    return spacing + height * ROUND_LOSS
