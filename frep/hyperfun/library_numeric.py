"""HyperFun library functions evaluated by numpy outside the compiled program.

Their reference code iterates per point until convergence, which no fixed
expression reproduces; the array versions iterate only the points still moving.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from frep.hyperfun.domain import EPS, HFExtern, NotLowerable
from frep.hyperfun.library import LIBRARY_IMPL, SENTINEL, coords3

__all__ = ["dellipsoid"]

V = Any
_MAX_ITER = 128
_TOL = 1e-6


def dellipsoid(x, y, z, cx: float, cy: float, cz: float, a: float, b: float,  # type: ignore[no-untyped-def]
               c: float) -> np.ndarray:
    """Signed distance to an ellipsoid by the reference's Newton iteration (positive inside).

    Iterates on the parameter t of the closest point, from t = 0 inside and from
    ``max(a, b, c) * |p - c|`` outside, at most 128 times, stopping a point when
    the residual is below 1e-6, as the reference does.
    """
    x, y, z = (np.atleast_1d(np.asarray(v, float)) for v in np.broadcast_arrays(x, y, z))
    if abs(a) < EPS or abs(b) < EPS or abs(c) < EPS:
        return np.full(x.shape, SENTINEL)
    xx, yy, zz = x - cx, y - cy, z - cz
    a2, b2, c2 = a * a, b * b, c * c
    a2u2, b2v2, c2w2 = a2 * xx * xx, b2 * yy * yy, c2 * zz * zz
    inside = (xx / a) ** 2 + (yy / b) ** 2 + (zz / c) ** 2 < 1.0
    t = np.where(inside, 0.0, max(a, b, c) * np.sqrt(xx * xx + yy * yy + zz * zz))
    live = np.arange(t.size)
    with np.errstate(all="ignore"):
        for _ in range(_MAX_ITER):
            tl = t[live]
            p, q, r = tl + a2, tl + b2, tl + c2
            u, v, w = a2u2[live], b2v2[live], c2w2[live]
            p2, q2, r2 = p * p, q * q, r * r
            s = p2 * q2 * r2 - u * q2 * r2 - v * p2 * r2 - w * p2 * q2
            moving = ~(np.abs(s) < _TOL)
            live, s = live[moving], s[moving]
            if live.size == 0:
                break
            p, q, r, u, v, w = p[moving], q[moving], r[moving], u[moving], v[moving], w[moving]
            pq, pr, qr, pqr = p * q, p * r, q * r, p * q * r
            ds = 2.0 * (pqr * (qr + pr + pq) - u * qr * (q + r) - v * pr * (p + r)
                        - w * pq * (p + q))
            t[live] -= s / ds
        dx = (a2 * x + t * cx) / (t + a2) - x
        dy = (b2 * y + t * cy) / (t + b2) - y
        dz = (c2 * z + t * cz) / (t + c2) - z
        dist = np.sqrt(dx * dx + dy * dy + dz * dz)
    return np.where(inside, dist, -dist)


def hf_dellipsoid(d: Any, x: list[V], center: list[V], a: V, b: V, c: V) -> V:
    """``hfDEllipsoid(x, center, a, b, c)``."""
    x3 = coords3(x)
    if len(center) < 3:
        return d.const(SENTINEL)
    params = [*center[:3], a, b, c]
    if not d.symbolic:
        return dellipsoid(*x3, *params)
    consts = [d.const_of(v) for v in params]
    if any(v is None for v in consts):
        raise NotLowerable("hfDEllipsoid with point-dependent parameters")
    return d.count(HFExtern(lambda px, py, pz: dellipsoid(px, py, pz, *consts),
                            name="hfDEllipsoid", x=x3[0], y=x3[1], z=x3[2]))


LIBRARY_IMPL["hfdellipsoid"] = hf_dellipsoid
