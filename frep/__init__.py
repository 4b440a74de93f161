"""frep: solids defined by functions (Function Representation).

Sign convention, as in FRep and HyperFun: a solid is the set of points where its
function f(x, y, z) >= 0; f == 0 on the surface and f < 0 outside. A value that is
not a finite number (NaN, +inf, -inf) counts as outside (:mod:`frep.values`).
Coordinates are millimetres. Set operations use Rvachev's R-functions (R0 by default).
"""

from frep.box import Box
from frep.expr import X, Y, Z, Expr
from frep.primitives import box, cone, cylinder, ellipsoid, half_space, sphere, torus
from frep.shape import Shape, complement, difference, intersection, union
from frep.values import finite_field, inside

__all__ = [
    "X",
    "Y",
    "Z",
    "Box",
    "Expr",
    "Shape",
    "box",
    "complement",
    "cone",
    "cylinder",
    "difference",
    "ellipsoid",
    "finite_field",
    "half_space",
    "inside",
    "intersection",
    "sphere",
    "torus",
    "union",
]

