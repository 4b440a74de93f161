"""*Day and Night* (1938): a bird metamorphosing into a square, as tiles and as one solid."""

from __future__ import annotations

from frep._support import clamp
from frep.box import Box
from frep.escher.outlines import BIRD, SQUARE
from frep.expr import X, Y, Z, BinOp, Remap, UnOp, binary, unary
from frep.operations import extrude, morph
from frep.polygon import polygon_field
from frep.shape import Shape

__all__ = ["day_and_night", "day_and_night_solid"]

#: Distance between tile centres, mm (the bird is 40 x 44 mm).
SPACING = 48.0


def _bird_and_square() -> tuple[Shape, Shape]:
    bird, square = polygon_field(BIRD), polygon_field(SQUARE)
    return bird.shape(), square.shape()


def day_and_night(steps: int = 5, thickness: float = 3.0) -> Shape:
    """A row of ``steps`` tiles, ``thickness`` mm thick, from the bird to the square.

    Construction: the bird and the square are polygon fields (Rvachev's monotone
    formula). Tile ``k`` (``k = 0 .. steps - 1``, centred at ``x = 48 k`` mm) is the
    morph ``(1 - t) F_bird + t F_square`` with ``t = k / (steps - 1)``, extruded
    between z = 0 and ``thickness``. The row is one program: each point is folded
    into its tile's cell (``k = clamp(round(x / 48), 0, steps - 1)``), and ``t`` is
    computed from ``k``, so the polygons appear once whatever the number of steps.
    Both polygon fields are distances near their edges, so no normalisation is needed.
    """
    if steps < 2:
        raise ValueError(f"steps must be at least 2, got {steps}")
    if not thickness > 0:
        raise ValueError(f"thickness must be positive, got {thickness}")
    bird, square = _bird_and_square()
    k = clamp(unary(UnOp.FLOOR, binary(BinOp.ADD, binary(BinOp.DIV, X, SPACING), 0.5)),
              0.0, float(steps - 1))
    local_x = binary(BinOp.SUB, X, binary(BinOp.MUL, SPACING, k))
    t = binary(BinOp.DIV, k, float(steps - 1))
    folded = [Shape(Remap(s.field, local_x, Y, Z)) for s in (bird, square)]
    tile = morph(folded[0], folded[1], t)
    lo_x, hi_x = -22.0, 22.0  # the union of the bird's and the square's extents
    width = (steps - 1) * SPACING
    return extrude(tile, 0.0, thickness, bounds=(lo_x, -22.0, hi_x + width, 22.0))


def day_and_night_solid(height: float = 40.0) -> Shape:
    """One solid whose section morphs from the bird (bottom) to the square (top).

    Construction: ``(1 - t) F_bird + t F_square`` with ``t = z / height``
    (clamped), intersected (R0) with the slab ``0 <= z <= height``. Outside both
    outlines both fields are negative, so the box is the union of their boxes.
    """
    if not height > 0:
        raise ValueError(f"height must be positive, got {height}")
    bird, square = _bird_and_square()
    shape = morph(bird, square, binary(BinOp.DIV, Z, float(height)))
    solid = extrude(shape, 0.0, float(height), bounds=(-22.0, -22.0, 22.0, 22.0))
    return solid.bounded(Box.of((-22.0, -22.0, 0.0), (22.0, 22.0, float(height))))
