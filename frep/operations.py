"""FRep operations on shapes: R-function systems, offsets, shells, morphing, sweeps.

Every function takes and returns immutable :class:`~frep.shape.Shape` values
built only from :mod:`frep.expr` nodes, so all evaluators (dense and interval)
can run them. Unions and intersections stay :class:`~frep.expr.RFunc` nodes.
Blends live in :mod:`frep.blends`, deformations in :mod:`frep.deform`, triply
periodic surfaces in :mod:`frep.periodic`; they are re-exported here.

Gradients (for normalisation) are symbolic: :func:`frep.gradient.gradient`
differentiates the expression tree, and the compiler shares the parts the
field and its derivatives have in common.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence

from frep._support import expr_of, fit_box, sq, sqrt, xy_bounds
from frep.blends import blend_intersection, blend_union, bounded_blend
from frep.box import Box
from frep.deform import bend, repeat, taper, twist
from frep.expr import X, Y, Z, BinOp, Const, Expr, ExprLike, Remap, RFunc, RKind, UnOp, binary, unary
from frep.gradient import gradient
from frep.periodic import diamond, gyroid, lattice, schwarz_p
from frep.polygon import PolygonField, polygon_field
from frep.shape import Shape

__all__ = [
    "System",
    "bend",
    "blend_intersection",
    "blend_union",
    "bounded_blend",
    "diamond",
    "difference",
    "extrude",
    "gyroid",
    "intersection",
    "lattice",
    "morph",
    "normalize",
    "normalized_offset",
    "offset",
    "repeat",
    "revolve",
    "schwarz_p",
    "shell",
    "taper",
    "twist",
    "union",
]


class System(enum.Enum):
    """R-function systems: the ``alpha`` of :class:`~frep.expr.RFunc`."""

    R0 = 0.0
    MINMAX = 1.0


def _alpha(system: System | float) -> float:
    alpha = system.value if isinstance(system, System) else float(system)
    if not -1.0 < alpha <= 1.0:
        raise ValueError(f"an R_alpha system needs -1 < alpha <= 1, got {alpha}")
    return alpha


def union(a: Shape, b: Shape, system: System | float = System.R0) -> Shape:
    """``a OR b`` in the given R-function system (R0, R_alpha with a float, or min/max).

    Examples
    --------
    >>> from frep import sphere
    >>> s = union(sphere(1.0), sphere(1.0, (3, 0, 0)), System.MINMAX)
    >>> float(s.evaluate([[3.0, 0.0, 0.0]])[0])
    1.0
    """
    bbox = None if a.bbox is None or b.bbox is None else a.bbox.union(b.bbox)
    return Shape(RFunc(RKind.UNION, a.field, b.field, _alpha(system)), bbox)


def intersection(a: Shape, b: Shape, system: System | float = System.R0) -> Shape:
    """``a AND b`` in the given R-function system."""
    if a.bbox is None or b.bbox is None:
        bbox = a.bbox if b.bbox is None else b.bbox
    else:
        bbox = a.bbox.intersection(b.bbox) or Box.of(a.bbox.lo, a.bbox.lo)
    return Shape(RFunc(RKind.INTERSECTION, a.field, b.field, _alpha(system)), bbox)


def difference(a: Shape, b: Shape, system: System | float = System.R0) -> Shape:
    """``a AND NOT b`` in the given R-function system."""
    return Shape(RFunc(RKind.INTERSECTION, a.field, unary(UnOp.NEG, b.field),
                       _alpha(system)), a.bbox)


def offset(shape: Shape, d: float) -> Shape:
    """``f + d``: grows the solid for ``d > 0``, shrinks it for ``d < 0``.

    The distance moved is ``d`` only where ``f`` is a distance; see
    :func:`normalized_offset` for a metric offset. Growing a bounded shape fits
    the new box by sampling (:func:`frep._support.fit_box`).
    """
    field = binary(BinOp.ADD, shape.field, float(d))
    if shape.bbox is None or d <= 0:
        return Shape(field, shape.bbox)
    return Shape(field, fit_box(field, shape.bbox, d))


def normalize(shape: Shape, scale: float = 1.0) -> Shape:
    """Rvachev's first-order normalisation ``f / sqrt((f / L)^2 + |grad f|^2)``.

    Same zero set and sign as ``f``; near the surface it equals the signed
    distance to first order (``|grad| = 1`` on the boundary); far away it
    saturates at ``+-L`` (``scale``, mm). ``L = 1`` is the textbook
    ``f / sqrt(f^2 + |grad f|^2)``. The gradient is symbolic.
    """
    if not scale > 0:
        raise ValueError(f"scale must be positive, got {scale}")
    f = shape.field
    gx, gy, gz = gradient(f)
    den = sqrt(sq(binary(BinOp.DIV, f, float(scale))) + (sq(gx) + sq(gy) + sq(gz)))
    return Shape(binary(BinOp.DIV, f, den), shape.bbox)


def _level(d: float, scale: float) -> float:
    # normalize() maps a signed distance t to t / sqrt(1 + t^2 / L^2); offsetting
    # by that image of d puts the new surface at first-order distance d.
    return d / math.sqrt(1.0 + (d / scale) ** 2)


def normalized_offset(shape: Shape, d: float, scale: float | None = None) -> Shape:
    """A metric offset: the surface moved by ``d`` mm along its normal (to first order).

    The offset is applied to :func:`normalize`'s field with length scale
    ``scale`` (default ``max(1, 2 |d|)``), at the level that the normalisation
    maps distance ``d`` to, so the result is exact wherever ``f`` is a distance
    and first-order accurate elsewhere.
    """
    scale = max(1.0, 2.0 * abs(d)) if scale is None else float(scale)
    field = binary(BinOp.ADD, normalize(shape, scale).field, _level(float(d), scale))
    if shape.bbox is None or d <= 0:
        return Shape(field, shape.bbox)
    return Shape(field, fit_box(field, shape.bbox.expanded(d), d))


def shell(shape: Shape, thickness: float, scale: float | None = None,
          system: System | float = System.R0) -> Shape:
    """The solid minus its inner metric offset: a wall ``thickness`` mm thick.

    ``N AND NOT (N + level(-t))`` on the normalised field ``N``, so the shell
    lies inside the shape and outside the inner offset; the Rind fabrication step.
    """
    if not thickness > 0:
        raise ValueError(f"thickness must be positive, got {thickness}")
    scale = max(1.0, 2.0 * thickness) if scale is None else float(scale)
    n = normalize(shape, scale).field
    inner = binary(BinOp.ADD, n, _level(-float(thickness), scale))
    return Shape(RFunc(RKind.INTERSECTION, n, unary(UnOp.NEG, inner), _alpha(system)),
                 shape.bbox)


def morph(a: Shape, b: Shape, t: ExprLike, normalized: bool = False,
          scale: float = 1.0) -> Shape:
    """Metamorphosis ``(1 - t) f_a + t f_b``; ``t`` a number or an expression (clamped to [0, 1]).

    ``normalized`` first applies :func:`normalize` to both fields, for shapes of
    unlike scale whose raw fields differ in magnitude. The box is the union of
    both boxes: outside both fields are negative, so any convex combination is.
    """
    fa, fb = (normalize(s, scale).field if normalized else s.field for s in (a, b))
    if isinstance(t, int | float):
        if not 0.0 <= t <= 1.0:
            raise ValueError(f"morph parameter t must be in [0, 1], got {t}")
        tt: Expr | float = float(t)
    else:
        tt = binary(BinOp.MIN, binary(BinOp.MAX, t, 0.0), 1.0)
    if isinstance(tt, float) and tt in (0.0, 1.0):
        field = fa if tt == 0.0 else fb
    else:
        field = binary(BinOp.ADD, binary(BinOp.MUL, binary(BinOp.SUB, 1.0, tt), fa),
                       binary(BinOp.MUL, tt, fb))
    bbox = None if a.bbox is None or b.bbox is None else a.bbox.union(b.bbox)
    return Shape(field, bbox)


Profile = Shape | Expr | PolygonField | Sequence[Sequence[float]]


def _profile(profile: Profile, bounds: Sequence[float] | None) -> tuple[Expr, tuple[float, ...]]:
    """A 2D field in (x, y) and its (xmin, ymin, xmax, ymax)."""
    if isinstance(profile, PolygonField):
        return profile.field, profile.bounds
    if isinstance(profile, Shape | Expr):
        field = expr_of(profile)
        if bounds is None and isinstance(profile, Shape) and profile.bbox is not None:
            b = profile.bbox
            bounds = (b.lo[0], b.lo[1], b.hi[0], b.hi[1])
        if bounds is None:
            raise ValueError("this profile has no bounding box: pass bounds=(xmin, ymin, "
                             "xmax, ymax)")
        return field, xy_bounds(bounds)
    pf = polygon_field(profile)
    return pf.field, pf.bounds


def extrude(profile: Profile, z0: float, z1: float,
            bounds: Sequence[float] | None = None) -> Shape:
    """The 2D ``profile`` (a field in x, y) between heights ``z0 < z1``.

    ``profile`` is a polygon's vertex list, a :class:`~frep.polygon.PolygonField`,
    or a shape / expression in x and y (with ``bounds`` unless the shape has a
    box). R0 intersection with the slab ``h - |z - zc|``.

    Examples
    --------
    >>> plate = extrude([(0, 0), (10, 0), (10, 10), (0, 10)], 0.0, 2.0)
    >>> plate.bbox.hi
    (10.0, 10.0, 2.0)
    """
    if not z0 < z1:
        raise ValueError(f"extrude needs z0 < z1, got {z0}, {z1}")
    field, (xmin, ymin, xmax, ymax) = _profile(profile, bounds)
    half, mid = (z1 - z0) / 2.0, (z1 + z0) / 2.0
    slab = binary(BinOp.SUB, half, unary(UnOp.ABS, binary(BinOp.SUB, Z, mid)))
    return Shape(RFunc(RKind.INTERSECTION, field, slab, 0.0),
                 Box.of((xmin, ymin, z0), (xmax, ymax, z1)))


def revolve(profile: Profile, bounds: Sequence[float] | None = None) -> Shape:
    """Revolve a profile drawn in the x-z half plane (x = radius >= 0) about the z axis.

    A vertex list or :class:`~frep.polygon.PolygonField` is read as ``(r, z)``
    pairs. A shape or expression is a field in x and z (y ignored); its
    ``bounds`` are ``(rmin, zmin, rmax, zmax)``, or its box's x and z ranges.
    """
    rho = sqrt(sq(X) + sq(Y))
    if isinstance(profile, Shape | Expr):
        if bounds is None and isinstance(profile, Shape) and profile.bbox is not None:
            b = profile.bbox
            bounds = (b.lo[0], b.lo[2], b.hi[0], b.hi[2])
        if bounds is None:
            raise ValueError("this profile has no bounding box: pass bounds=(rmin, zmin, "
                             "rmax, zmax)")
        rmin, zmin, rmax, zmax = xy_bounds(bounds)
        field = Remap(expr_of(profile), rho, Const(0.0), Z)
    else:
        pf = profile if isinstance(profile, PolygonField) else polygon_field(profile)
        rmin, zmin, rmax, zmax = pf.bounds
        field = Remap(pf.field, rho, Z, Const(0.0))
    if rmin < 0:
        raise ValueError("a revolved profile must lie in the half plane x >= 0")
    return Shape(field, Box.of((-rmax, -rmax, zmin), (rmax, rmax, zmax)))
