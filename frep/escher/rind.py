"""*Rind* (1955): a head as a helical ribbon of shell."""

from __future__ import annotations

import math
from dataclasses import dataclass

from frep._support import sq, sqrt
from frep.blends import blend_union
from frep.box import Box
from frep.expr import BinOp, UnOp, X, Y, Z, binary, unary
from frep.operations import System, intersection, normalize, union
from frep.primitives import half_space
from frep.shape import Shape
from frep.skeletal import blobby, tube

__all__ = ["COLLAR", "CROWN", "HeadParts", "head", "head_parts", "ribbon", "rind", "skin"]

#: Normalisation length (mm): the parts' fields are distances out to about this far.
_SCALE = 8.0

#: The ribbon's whole collar at the base and crown at the top (z, mm).
COLLAR, CROWN = 3.0, 56.0

#: Height of the eyes' centres, mm; the ribbon's middle crosses the face there.
EYE_Z = 36.5


@dataclass(frozen=True)
class HeadParts:
    """The head's parts, each field close to the signed distance to its surface (mm)."""

    cranium: Shape
    face: Shape
    features: tuple[Shape, ...]  # nose, cheeks and chin, eyes
    neck: Shape
    braid: Shape


def _part(shape: Shape) -> Shape:
    # Normalised on its own (cheap: small programs), so each part's field is the
    # signed distance to first order, which the shell's inner offset relies on.
    return normalize(shape, _SCALE)


def _ellipsoid(radii: tuple[float, float, float], centre: tuple[float, float, float]) -> Shape:
    """``1 - |(p - c) / r|`` normalised by its gradient: ``k0 (1 - k0) / k1``.

    ``k0 = |(p - c) / r|``, ``k1 = |(p - c) / r^2|``. The norm is homogeneous of
    degree one, so this first-order distance stays close to the true one through
    the wall: the Rind's 1.6 mm wall measures median 1.60 mm, thinnest 1% 1.44
    (with the quadratic ``1 - k0^2`` normalised instead, 1.67 and 1.35). ``1e-12``
    keeps the centre finite.
    """
    a, b, c = radii
    x, y, z = X - centre[0], Y - centre[1], Z - centre[2]
    k0 = sqrt(sq(x / a) + sq(y / b) + sq(z / c))
    k1 = sqrt(sq(x / (a * a)) + sq(y / (b * b)) + sq(z / (c * c)) + 1e-12)
    field = binary(BinOp.DIV, binary(BinOp.MUL, k0, binary(BinOp.SUB, 1.0, k0)), k1)
    lo = (centre[0] - a, centre[1] - b, centre[2] - c)
    return Shape(field, Box.of(lo, (centre[0] + a, centre[1] + b, centre[2] + c)))


def head_parts() -> HeadParts:
    """The parts of :func:`head`: ellipsoids, a blobby object and tubes."""
    eyes = tuple(_ellipsoid((3.0, 2.6, 2.6), (sx * 5.5, -15.6, EYE_Z)) for sx in (-1, 1))
    return HeadParts(
        cranium=_ellipsoid((16.0, 19.0, 18.0), (0.0, 3.0, 40.0)),
        face=_ellipsoid((12.5, 13.0, 18.0), (0.0, -6.0, 31.0)),
        features=(
            _ellipsoid((2.6, 5.0, 6.5), (0.0, -17.5, 33.0)),  # nose
            _part(blobby([(-6.5, -13.0, 27.0), (6.5, -13.0, 27.0), (0.0, -14.0, 17.0)],
                         [4.5, 4.5, 4.5], 0.5)),  # cheeks and chin
            *eyes,
        ),
        neck=tube([(0.0, 3.0, -2.0), (0.0, 1.5, 10.0), (0.0, 0.0, 24.0)], 8.0),
        braid=tube([(0.0, -8.0, 53.0), (0.0, 3.0, 57.5), (0.0, 15.0, 53.5),
                    (0.0, 20.5, 45.0), (0.0, 22.0, 34.0)], 3.0),
    )


def _floor(level: float) -> Shape:
    return half_space((0.0, 0.0, -1.0), -level)  # z >= level


def head() -> Shape:
    """The solid head, about 60 mm tall (z = 0 at the base of the neck), facing -y.

    Ellipsoids for cranium, face, nose and the two eyes; a blobby object (three
    Gaussian blobs) for cheeks and chin; tubes along skeleton polylines for the
    neck and a braid of hair over the crown, falling at the back. Parts are
    normalised, then joined with Pasko's blended union (cranium and face) and R0
    unions. The neck is cut flat at z = 0 so the head stands on the bed: a
    departure from the paper's head, which ends in the air.
    """
    shape = _assemble(head_parts(), 0.0, System.R0)
    b = shape.bbox
    assert b is not None
    return shape.bounded(Box.of((b.lo[0], b.lo[1], 0.0), b.hi))


def _assemble(p: HeadParts, wall: float, system: System) -> Shape:
    """The head's construction on the parts' fields less ``wall`` (0: the head itself)."""
    def less(s: Shape) -> Shape:
        return s if wall == 0 else Shape(binary(BinOp.SUB, s.field, float(wall)), s.bbox)

    shape = blend_union(less(p.cranium), less(p.face), a0=1.5, a1=2.0, a2=2.0)
    for part in (*p.features, p.neck, p.braid):
        shape = union(shape, less(part), system)
    return intersection(shape, _floor(wall), System.MINMAX)


def skin(wall: float = 1.6) -> Shape:
    """The head as a closed shell ``wall`` mm thick: offset and subtract, ``H AND NOT I``.

    ``I``, the inner offset, is the head's own construction run on the parts'
    fields less ``wall`` (each part's field is a distance to first order, so
    ``P - wall`` is the part moved ``wall`` inwards), with max unions so no
    R-function inflates it, and the floor raised to ``z = wall``. Offsetting
    the blended head's field instead, as one function, gave a wall of median
    1.15 mm for 1.6 asked (raw field) or 2.4-2.8 mm (normalised once more): its
    values are not distances a wall deep, where the blend's bump still adds.
    """
    if not wall > 0:
        raise ValueError(f"wall must be positive, got {wall}")
    h = head()
    inner = _assemble(head_parts(), float(wall), System.MINMAX)
    return intersection(h, Shape(unary(UnOp.NEG, inner.field)), System.R0).bounded(h.bbox)


def rind(wall: float = 1.6, pitch: float = 15.0, ribbon_share: float = 0.55) -> Shape:
    """The head's shell, ``wall`` mm thick, cut into one helical ribbon.

    Construction: the paper's offset-and-subtract shell (:func:`skin`). The
    ribbon winds about the vertical axis through the head with ``pitch`` mm
    per turn: with ``psi = phi - 2 pi (z - z_eyes) / pitch + pi / 2`` it is where
    ``cos(psi) >= cos(pi share)``; the field ``rho (cos psi - cos(pi share))``
    is about a distance across the ribbon's edges. The phase puts the ribbon's
    middle across the face at eye height, so both eyes are on it.

    Departures from the paper, for fabrication: a collar at the base
    (z < :data:`COLLAR`) and a crown (z > :data:`CROWN`) stay whole, so the
    ribbon is one piece that stands on the bed (the paper's ribbon floats
    free); the neck is cut flat at z = 0 and closed by a floor ``wall`` thick.
    """
    s = skin(wall)
    result = intersection(s, ribbon(pitch, ribbon_share), System.R0)
    return result.bounded(s.bbox)


def ribbon(pitch: float = 15.0, share: float = 0.55) -> Shape:
    """What :func:`rind` keeps of the shell: the helical ribbon, the collar and the crown."""
    ax, ay = 0.0, 1.0  # the helix axis, mm
    x, y = X - ax, Y - ay
    rho = sqrt(sq(x) + sq(y))
    # psi = 0 along the ribbon's middle, which faces -y (phi = -pi/2) at eye height
    psi = binary(BinOp.SUB, binary(BinOp.ATAN2, y, x),
                 binary(BinOp.MUL, 2 * math.pi / pitch, Z - EYE_Z) - math.pi / 2)
    band = Shape(binary(BinOp.MUL, rho, binary(BinOp.SUB, unary(UnOp.COS, psi),
                                               math.cos(math.pi * share))))
    collar = Shape(binary(BinOp.SUB, COLLAR, Z))
    crown = Shape(binary(BinOp.SUB, Z, CROWN))
    return union(union(band, collar), crown)
