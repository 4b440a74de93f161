"""*Reptiles* (1943): a lizard outline raised as a relief on a block."""

from __future__ import annotations

from frep.box import Box
from frep.escher.outlines import LIZARD
from frep.expr import X, Y, Z, BinOp, Expr, UnOp, binary, unary
from frep.operations import System, intersection
from frep.primitives import half_space
from frep.relief import height_field, relief
from frep.shape import Shape

__all__ = ["BLOCK", "reptile_relief"]

#: The block's edge lengths, mm; its bottom face is z = 0.
BLOCK = (96.0, 56.0, 5.0)


def _slab(coord: Expr, half: float, centre: float = 0.0) -> Shape:
    return Shape(binary(BinOp.SUB, half, unary(UnOp.ABS, binary(BinOp.SUB, coord, centre))))


def _block() -> Shape:
    # min/max rather than R0: the exact distance outside each face, so the
    # normalised offset below raises the top face by exactly D.
    sx, sy, sz = (v / 2 for v in BLOCK)
    slabs = intersection(intersection(_slab(X, sx), _slab(Y, sy), System.MINMAX),
                         _slab(Z, sz, sz), System.MINMAX)
    return slabs.bounded(Box.of((-sx, -sy, 0.0), (sx, sy, 2 * sz)))


def reptile_relief(height: float = 3.0, slope: float = 1.0) -> Shape:
    """The lizard raised up to ``height`` mm on a 96 x 56 x 5 mm block.

    Construction (Pasko, Savchenko & Sourin's relief carving, as on f-rep.org's
    Reptiles page): the lizard outline's polygon field ``F`` becomes the height
    ``D = min(height, slope * max(0, F))``, so the relief rises at ``atan(slope)``
    from the outline and is flat-topped on the broad body. The block is the
    min/max intersection of three slabs, the exact distance above its top face,
    so it needs no normalisation; it is offset along its normal by ``D(x, y)``:
    ``f + D``. The offset
    would bulge the bottom face too, so the result is cut by the half space
    ``z >= 0``.
    """
    raised = relief(_block(), height_field(LIZARD, scale=slope, clamp=height),
                    normalized=False)
    floor = half_space((0.0, 0.0, -1.0), 0.0)  # z >= 0
    b = raised.bbox
    assert b is not None
    return intersection(raised, floor, System.MINMAX).bounded(
        Box.of((b.lo[0], b.lo[1], 0.0), b.hi))
