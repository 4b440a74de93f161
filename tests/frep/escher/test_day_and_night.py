"""Day and Night: the ten steps change evenly, end on the bird and the square, and fit the bed."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Polygon

from frep import gallery
from frep.escher.day_and_night import SPACING, day_and_night
from frep.escher.outlines import BIRD, SQUARE

PITCH = 0.2  # mm, grid of the area measurements


def _tile_masks(steps: int, columns: int) -> list[np.ndarray]:
    """Inside-masks of each tile's mid-height section on a common local grid, in tile order."""
    shape = day_and_night(steps=steps, columns=columns)
    u = np.arange(-22.0 + PITCH / 2, 22.0, PITCH)
    gu, gv = np.meshgrid(u, u)
    masks = []
    for k in range(steps):
        cx, cy = SPACING * (k % columns), -SPACING * (k // columns)
        pts = np.c_[gu.ravel() + cx, gv.ravel() + cy, np.full(gu.size, 1.5)]
        masks.append(shape.evaluate(pts) >= 0)
    return masks


def test_ten_steps_change_evenly() -> None:
    # The paper's ten shapes: the area that changes between neighbouring tiles
    # (the symmetric difference) is even, the largest at most twice the smallest.
    masks = _tile_masks(10, 5)
    steps = [float((a ^ b).sum()) * PITCH**2 for a, b in zip(masks, masks[1:], strict=False)]
    assert min(steps) > 10.0
    assert max(steps) <= 2.0 * min(steps), np.round(steps, 1)
    ends = [float(masks[0].sum()) * PITCH**2, float(masks[-1].sum()) * PITCH**2]
    assert ends == pytest.approx([Polygon(BIRD).area, Polygon(SQUARE).area], rel=0.02)


def test_gallery_model_shows_the_ten_steps_on_the_bed() -> None:
    shape = gallery.get("day-and-night").build()
    box = shape.bbox
    assert box is not None
    assert box.size[0] == pytest.approx(4 * SPACING + 44) and box.size[1] == pytest.approx(
        SPACING + 44)
    assert box.size[0] <= 250 and box.size[1] <= 210


@pytest.mark.parametrize(("steps", "columns", "filled"), [(7, 5, 7), (3, 5, 3), (4, 2, 4)])
def test_cells_past_the_last_step_are_empty(steps: int, columns: int, filled: int) -> None:
    shape = day_and_night(steps=steps, columns=columns)
    cols = min(columns, steps)
    rows = -(-steps // cols)
    centres = [(SPACING * c, -SPACING * r, 1.5) for r in range(rows) for c in range(cols)]
    inside = shape.evaluate(centres) >= 0
    assert inside.tolist() == [True] * filled + [False] * (rows * cols - filled)
