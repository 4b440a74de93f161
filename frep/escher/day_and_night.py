"""*Day and Night* (1938): a bird metamorphosing into a square, as tiles and as one solid."""

from __future__ import annotations

import math

from frep._support import clamp
from frep.box import Box
from frep.escher.outlines import BIRD, SQUARE
from frep.expr import BinOp, Expr, Remap, UnOp, X, Y, Z, binary, unary
from frep.operations import extrude, morph
from frep.polygon import polygon_field
from frep.shape import Shape

__all__ = ["NORMALISATION", "SPACING", "day_and_night", "day_and_night_solid"]

#: Distance between tile centres, mm (the bird is 40 x 44 mm).
SPACING = 48.0

#: Length scale ``L`` (mm) of the normalisation applied to both fields before morphing.
NORMALISATION = 8.0

_HALF = 22.0  # half the extent of the union of the bird's and the square's boxes, mm


def _bird_and_square() -> tuple[Shape, Shape]:
    bird, square = polygon_field(BIRD), polygon_field(SQUARE)
    return bird.shape(), square.shape()


def _cell(coord: Expr, count: int) -> Expr:
    """The tile index ``clamp(round(coord / SPACING), 0, count - 1)`` along one axis."""
    k = unary(UnOp.FLOOR, binary(BinOp.ADD, binary(BinOp.DIV, coord, SPACING), 0.5))
    return clamp(k, 0.0, float(count - 1))


def day_and_night(steps: int = 10, thickness: float = 3.0, columns: int = 5) -> Shape:
    """``steps`` tiles, ``thickness`` mm thick, from the bird to the square, ``columns`` a row.

    Construction: the bird and the square are polygon fields (Rvachev's monotone
    formula). Tile ``k`` (``k = 0 .. steps - 1``, read left to right, rows from
    the top; centres ``SPACING`` = 48 mm apart) is the morph
    ``(1 - t) N_bird + t N_square`` with ``t = k / (steps - 1)``, extruded
    between z = 0 and ``thickness``. As the paper warns, functions that fall
    off at different speeds give abrupt changes: the raw bird field is about 21
    times the distance outside the bird and 0.44 times inside, so its wings were
    gone by t = 0.1 and the square snapped in at the end. Both fields are
    therefore normalised first, with Rvachev's ``N = f / sqrt((f / L)^2 +
    |grad f|^2)`` (:func:`frep.operations.normalize`, ``L`` = :data:`NORMALISATION`
    = 8 mm): the signed distance to first order at the outline, saturating at
    ``+-L`` far from it. Over the paper's ten steps the area changed between
    neighbouring tiles then runs from 32 to 57 mm^2 (84 to 92 mm^2 at the ends
    and 24 in the middle without it). The price is the gradient in the program:
    1419 instructions for the ten tiles instead of 367, and slicing about 12
    times the CPU of the raw morph.

    The tiles are one program: each point is folded into its tile's cell and
    ``t`` is computed from the cell's index, so the polygons appear once
    whatever the number of steps. The paper's row of ten is 476 mm long; the
    default two rows of five (236 x 92 mm) fit a 250 x 210 mm bed, a departure
    in layout only.
    """
    if steps < 2:
        raise ValueError(f"steps must be at least 2, got {steps}")
    if columns < 1:
        raise ValueError(f"columns must be at least 1, got {columns}")
    if not thickness > 0:
        raise ValueError(f"thickness must be positive, got {thickness}")
    cols = min(columns, steps)
    rows = math.ceil(steps / cols)
    bird, square = _bird_and_square()
    col, row = _cell(X, cols), _cell(unary(UnOp.NEG, Y), rows)
    k = binary(BinOp.ADD, col, binary(BinOp.MUL, float(cols), row))
    local_x = binary(BinOp.SUB, X, binary(BinOp.MUL, SPACING, col))
    local_y = binary(BinOp.ADD, Y, binary(BinOp.MUL, SPACING, row))
    t = binary(BinOp.DIV, k, float(steps - 1))
    folded = [Shape(Remap(s.field, local_x, local_y, Z)) for s in (bird, square)]
    tile = morph(folded[0], folded[1], t, normalized=True, scale=NORMALISATION)
    field = tile.field
    if rows * cols > steps:  # cells past the last tile stay empty
        empty = binary(BinOp.MUL, SPACING, binary(BinOp.SUB, float(steps) - 0.5, k))
        field = binary(BinOp.MIN, field, empty)
    bounds = (-_HALF, -_HALF - (rows - 1) * SPACING, _HALF + (cols - 1) * SPACING, _HALF)
    return extrude(Shape(field), 0.0, thickness, bounds=bounds)


def day_and_night_solid(height: float = 40.0) -> Shape:
    """One solid whose section morphs from the bird (bottom) to the square (top).

    Construction: ``(1 - t) N_bird + t N_square`` with ``t = z / height``
    (clamped) on the normalised fields of :func:`day_and_night`, intersected
    (R0) with the slab ``0 <= z <= height``: the paper's metamorphosis with time
    as the third coordinate. Outside both outlines both fields are negative, so
    the box is the union of their boxes.
    """
    if not height > 0:
        raise ValueError(f"height must be positive, got {height}")
    bird, square = _bird_and_square()
    shape = morph(bird, square, binary(BinOp.DIV, Z, float(height)), normalized=True,
                  scale=NORMALISATION)
    solid = extrude(shape, 0.0, float(height), bounds=(-_HALF, -_HALF, _HALF, _HALF))
    return solid.bounded(Box.of((-_HALF, -_HALF, 0.0), (_HALF, _HALF, float(height))))
