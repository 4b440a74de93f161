"""*Sphere Spirals* (1958): a spherical shell cut into four spiral bands meeting at the poles."""

from __future__ import annotations

import math

from frep._support import sq, sqrt
from frep.box import Box
from frep.expr import BinOp, Expr, UnOp, X, Y, Z, binary, unary
from frep.operations import System, intersection, union
from frep.shape import Shape

__all__ = ["sphere_spirals", "spiral_bands"]


def spiral_bands(radius: float = 20.0, bands: int = 4, turns: float = 1.0, band_share: float = 0.5,
          cap_angle: float = 22.0) -> Shape:
    """What :func:`sphere_spirals` keeps of the shell: the spiral bands and the polar caps."""
    if bands < 1 or not 0 < band_share < 1:
        raise ValueError("need at least one band and a band share in (0, 1)")
    rho = sqrt(sq(X) + sq(Y))
    phi = binary(BinOp.ATAN2, Y, X)
    theta = binary(BinOp.ATAN2, rho, Z)
    phase = binary(BinOp.MUL, float(bands),
                   binary(BinOp.SUB, phi, binary(BinOp.MUL, 2.0 * turns, theta)))
    wave: Expr = binary(BinOp.SUB, unary(UnOp.COS, phase), math.cos(math.pi * band_share))
    band = Shape(binary(BinOp.MUL, binary(BinOp.DIV, rho, float(bands)), wave))
    cap_z = radius * math.cos(math.radians(cap_angle))
    caps = Shape(binary(BinOp.SUB, unary(UnOp.ABS, Z), cap_z))
    return union(band, caps)


def sphere_spirals(radius: float = 20.0, thickness: float = 2.0, bands: int = 4,
                   turns: float = 1.0, band_share: float = 0.5, cap_angle: float = 22.0,
                   base_cut: float = 0.4) -> Shape:
    """A spherical shell (outer ``radius``) minus ``bands`` spiral gaps: ``bands`` spiral bands.

    Construction: offset and subtract, the ball ``R - |p|`` less the ball
    ``R - t - |p|`` (min/max, so the shell's field ``t/2 - | |p| - (R - t/2) |``
    is the exact distance and the wall is ``thickness`` everywhere). With
    longitude ``phi = atan2(y, x)`` and polar angle ``theta = atan2(rho, z)``
    each band follows the loxodrome-like spiral ``phi = 2 pi turns theta / pi``;
    the band field is ``rho / n * (cos(n (phi - 2 turns theta)) - cos(pi share))``,
    positive on the bands (``share`` of the circumference) and, scaled by
    ``rho / n``, about a distance in mm across them.

    Departures from the paper, for fabrication: the paper's bands are surface
    patches that meet at the two poles only, which would print as four strips
    touching at a point; here, within ``cap_angle`` degrees of each pole the
    shell is kept whole (union with ``|z| - R cos(cap)``), so the bands join in
    two polar caps and the model is one piece. A flat of ``base_cut`` mm at the
    south pole gives it a footing on the bed (40 mm tall less the flat).
    """
    if not 0 < thickness < radius:
        raise ValueError("thickness must be between 0 and the radius")
    r = sqrt(sq(X) + sq(Y) + sq(Z))
    mid = radius - thickness / 2
    shell = Shape(binary(BinOp.SUB, thickness / 2,
                         unary(UnOp.ABS, binary(BinOp.SUB, r, mid))))
    kept = intersection(shell, spiral_bands(radius, bands, turns, band_share, cap_angle),
                        System.R0)
    floor = Shape(binary(BinOp.ADD, Z, radius - base_cut))  # z >= -(R - cut)
    solid = intersection(kept, floor, System.R0)
    return solid.bounded(Box.of((-radius, -radius, -radius + base_cut),
                                (radius, radius, radius)))
