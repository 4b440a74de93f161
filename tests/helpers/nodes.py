"""One expression per node kind of the flat program, and random boxes to bound them over."""

from __future__ import annotations

import numpy as np

import frep
from frep.expr import BinOp, Expr, RFunc, RKind, Select, UnOp, X, Y, Z, binary, unary
from frep.gradient import gradient
from frep.tape import Extern


class TruthyExtern(Extern):
    """Truthy, as ``frep.tape`` tests ``instr.fn`` for truth (see HFExtern)."""

    __slots__ = ()

    def __bool__(self) -> bool:
        return True


U = UnOp
B = BinOp

#: Nodes the compiled interpreter can run, by name. Arguments are chosen to reach
#: every branch of a node's rule (zero-crossing intervals, poles, branch cuts, domains).
COMPILED: dict[str, Expr] = {
    **{f"un_{op.value}": unary(op, X * 3.0 - Y) for op in UnOp},
    **{f"bin_{op.value}": binary(op, X * 2.0 + Z, Y - 0.5) for op in BinOp},
    "pow_int2": binary(B.POW, X - Y, 2.0),
    "pow_int3": binary(B.POW, X - Y, 3.0),
    "pow_int_neg": binary(B.POW, X + 0.5, -2.0),
    "pow_int_neg_odd": binary(B.POW, X - Y, -3.0),
    "pow_real": binary(B.POW, X, 0.5),
    "pow_real_neg": binary(B.POW, X * X + 0.1, -1.5),
    "pow_zero": binary(B.POW, X, 0.0),
    "mod_const": binary(B.MOD, X * 7.0, 1.5),
    "mod_neg_const": binary(B.MOD, X * 7.0, -2.0),
    "div_const": (X + Y) / 3.0,
    "sin_big": unary(U.SIN, X * 40.0),
    "cos_big": unary(U.COS, X * 40.0 + Y),
    "tan_small": unary(U.TAN, X * 0.5),
    "sqrt_near_zero": unary(U.SQRT, X * X + Y * Y - 0.01),
    "atan2_xy": binary(B.ATAN2, Y, X),
    "atan2_shifted": binary(B.ATAN2, Y - 0.3, X + 2.0),
    "select": Select(binary(B.GT, X, Y), X * X, Y - 3.0),
    "select_nan_cond": Select(unary(U.SQRT, X), X, Y),
    "r0_union": RFunc(RKind.UNION, 1.0 - X * X - Y * Y, 0.5 - Z * Z),
    "r0_inter": RFunc(RKind.INTERSECTION, 1.0 - X * X - Y * Y, X - Z),
    "ralpha_union": RFunc(RKind.UNION, 1.0 - X * X, Y, 0.5),
    "ralpha_inter": RFunc(RKind.INTERSECTION, 1.0 - X * X, Y, -0.5),
    "max_union": RFunc(RKind.UNION, X, Y, 1.0),
    "min_inter": RFunc(RKind.INTERSECTION, X, Y, 1.0),
    # Divisions bounded by their form (frep.ratios): with the other terms as one slot, as
    # several, scaled by a division or a product, near underflow, and R0's derivative.
    "ndiv_rest": X / unary(U.SQRT, unary(U.SQUARE, X / 0.7)
                           + (unary(U.SQUARE, Y) + unary(U.SQUARE, Z * 2.0))),
    "ndiv_terms": (X - Y) / unary(U.SQRT, (unary(U.SQUARE, (X - Y) * 3.0) + unary(U.SQUARE, Z))
                                  + unary(U.ABS, Y)),
    "ndiv_alone": X / unary(U.SQRT, unary(U.SQUARE, X)),
    "ndiv_tiny": (X * 1e-160) / unary(U.SQRT, unary(U.SQUARE, X * 1e-160)
                                      + unary(U.SQUARE, Y * 1e-150)),
    "ndiv_r0_gradient": gradient(RFunc(RKind.UNION, X - Y * Y, 0.5 - X - Z))[0],
    "sphere": frep.sphere(1.0).field,
    "torus_minus": (frep.torus(1.0, 0.3) - frep.sphere(0.5)).field,
}

#: Python callables in the program (``extern`` nodes), which only numpy can run.
EXTERNS: dict[str, Expr] = {
    "extern_bounded": TruthyExtern(lambda x, y, z: np.sinh(x), "sinh",
                                   bounds=lambda xb, yb, zb: (np.sinh(xb[0]), np.sinh(xb[1]))),
    "extern_scalar_bounds": TruthyExtern(
        lambda x, y, z: x * x, "sq",
        bounds=lambda xb, yb, zb: (
            0.0 if xb[0] <= 0 <= xb[1] else min(xb[0] * xb[0], xb[1] * xb[1]),
            max(xb[0] * xb[0], xb[1] * xb[1]))),
    "extern_opaque": TruthyExtern(lambda x, y, z: x + y, "plus"),
}

#: Every node kind.
NODES: dict[str, Expr] = {**COMPILED, **EXTERNS}


def random_boxes(draw_seed: int, n: int, scale: float) -> tuple[np.ndarray, ...]:
    """``n`` boxes near the origin as xlo, xhi, ylo, yhi, zlo, zhi; some flat, some points."""
    rng = np.random.default_rng(draw_seed)
    c = rng.uniform(-2.0, 2.0, size=(3, n))
    w = rng.uniform(0.0, scale, size=(3, n)) * rng.choice([0.0, 0.01, 1.0], size=(3, n))
    return c[0], c[0] + w[0], c[1], c[1] + w[1], c[2], c[2] + w[2]
