"""*Rind* (1955): a head as a helical ribbon of shell."""

from __future__ import annotations

import math

from frep._support import sq, sqrt
from frep.blends import blend_union
from frep.box import Box
from frep.expr import X, Y, Z, BinOp, UnOp, binary, unary
from frep.operations import System, intersection, normalize, union
from frep.primitives import ellipsoid, half_space
from frep.shape import Shape
from frep.skeletal import blobby, tube

__all__ = ["head", "rind"]

#: Normalisation length (mm): the parts' fields are distances out to about this far.
_SCALE = 8.0


def _part(shape: Shape) -> Shape:
    # Each part normalised on its own (cheap: small programs), so the blended
    # head is close to a distance near its surface and the shell has an even wall.
    return normalize(shape, _SCALE)


def head() -> Shape:
    """The solid head, about 60 mm tall (z = 0 at the base of the neck), facing -y.

    Ellipsoids for cranium, face and nose; a blobby object (three Gaussian
    blobs) for cheeks and chin; tubes along skeleton polylines for the neck and
    a braid of hair over the crown, falling at the back. Parts are normalised, then joined with
    Pasko's blended union (cranium and face) and R0 unions.
    """
    cranium = _part(ellipsoid((16.0, 19.0, 18.0), (0.0, 3.0, 40.0)))
    face = _part(ellipsoid((12.5, 13.0, 18.0), (0.0, -6.0, 31.0)))
    nose = _part(ellipsoid((2.6, 5.0, 6.5), (0.0, -17.5, 33.0)))
    cheeks = _part(blobby([(-6.5, -13.0, 27.0), (6.5, -13.0, 27.0), (0.0, -14.0, 17.0)],
                          [4.5, 4.5, 4.5], 0.5))
    neck = tube([(0.0, 3.0, -2.0), (0.0, 1.5, 10.0), (0.0, 0.0, 24.0)], 8.0)
    braid = tube([(0.0, -8.0, 53.0), (0.0, 3.0, 57.5), (0.0, 15.0, 53.5),
                  (0.0, 20.5, 45.0), (0.0, 22.0, 34.0)], 3.0)
    skull = blend_union(cranium, face, a0=1.5, a1=2.0, a2=2.0)
    shape = union(union(skull, union(nose, cheeks)), union(neck, braid))
    floor = half_space((0.0, 0.0, -1.0), 0.0)  # cut flat at z = 0
    b = shape.bbox
    assert b is not None
    return intersection(shape, floor, System.MINMAX).bounded(
        Box.of((b.lo[0], b.lo[1], 0.0), b.hi))


def rind(wall: float = 1.6, pitch: float = 15.0, ribbon_share: float = 0.55) -> Shape:
    """The head as a shell ``wall`` mm thick, cut into one helical ribbon.

    Construction: ``shell = H AND NOT (H - wall)`` on the head field ``H`` (the
    offset-and-subtract step; ``H`` is close to a distance, see :func:`head`).
    The ribbon winds about the vertical axis through the head with ``pitch`` mm
    per turn: with ``psi = phi - 2 pi z / pitch`` it is where
    ``cos(psi) >= cos(pi share)``; the field ``rho (cos psi - cos(pi share))``
    is about a distance across the ribbon's edges. A collar at the base
    (z < 3 mm) and a crown (z > 56 mm) stay whole, so the ribbon is one piece
    that stands on the bed.
    """
    h = head()
    inner = Shape(binary(BinOp.SUB, h.field, float(wall)))
    skin = intersection(h, Shape(unary(UnOp.NEG, inner.field)), System.R0)
    ax, ay = 0.0, 1.0  # the helix axis, mm
    x, y = X - ax, Y - ay
    rho = sqrt(sq(x) + sq(y))
    psi = binary(BinOp.SUB, binary(BinOp.ATAN2, y, x),
                 binary(BinOp.MUL, 2 * math.pi / pitch, Z))
    ribbon = Shape(binary(BinOp.MUL, rho, binary(BinOp.SUB, unary(UnOp.COS, psi),
                                                 math.cos(math.pi * ribbon_share))))
    collar = Shape(binary(BinOp.SUB, 3.0, Z))
    crown = Shape(binary(BinOp.SUB, Z, 56.0))
    kept = union(union(ribbon, collar), crown)
    result = intersection(skin, kept, System.R0)
    b = h.bbox
    assert b is not None
    return result.bounded(b)
