"""HyperFun's Cauchy convolution primitives over segments of width R, triangles and arcs.

Closed forms of the integral of the Cauchy kernel ``1 / (1 + S^2 r^2)^2`` over each
skeleton element (McCormack and Sherstyuk 1998), as the reference library evaluates
them, written over a value domain like the rest of ``frep.hyperfun.library``.
"""

from __future__ import annotations

import math
from typing import Any

from frep.expr import BinOp, UnOp
from frep.hyperfun.domain import EPS, HFExtern, NotLowerable
from frep.hyperfun.library import LIBRARY_IMPL, Degenerate, Ops, coords3
from frep.hyperfun.sardf import int_sardf, uni_sardf

__all__: list[str] = []

V = Any

#: The reference library's own value of pi for degrees (it truncates).
_PI_ARC = 3.141592


# The reference turns by "-pi" with its truncated pi about the z axis (Rodrigues' form).
_OVER_C = math.cos(_PI_ARC / 180.0 * -180.0)
_OVER_S = math.sin(_PI_ARC / 180.0 * -180.0)
_OVER_Z = _OVER_C + 1.0 * (1.0 - _OVER_C)


def _norm(o: Ops, v: list[V]) -> V:
    return o.sqrt(o.add(*(o.sq(c) for c in v)))


def _dot(o: Ops, a: list[V], b: list[V]) -> V:
    return o.add(*(o.mul(p, q) for p, q in zip(a, b, strict=True)))


def _sub3(o: Ops, a: list[V], b: list[V]) -> list[V]:
    return [o.sub(p, q) for p, q in zip(a, b, strict=True)]


def hf_conv_line_r(d: Any, x: list[V], begin: list[V], end: list[V], r: V) -> V:
    """Segments whose surface has width ``r``; the field saturates at 1.

    The threshold comes from the last segment, as in the reference.
    """
    o = Ops(d)
    x3 = coords3(x)
    one = o.c(1.0)
    # S = 1 / R when R < 1, else 1.
    s = o.div(one, o.sel(o.lt(r, one), r, one))
    ss = o.sq(s)
    f = o.c(0.0)
    t = o.c(0.0)
    for n in range(len(end) // 3):
        b, e = begin[3 * n:3 * n + 3], end[3 * n:3 * n + 3]
        diff = _sub3(o, e, b)
        length = _norm(o, diff)
        ax = [o.div(c, length) for c in diff]
        dv = _sub3(o, x3, b)
        pt = o.sqrt(o.add(one, o.mul(ss, o.sq(r))))
        qt2 = o.add(one, o.mul(ss, o.add(o.sq(r), o.sq(length))))
        t = o.add(o.div(length, o.mul(o.c(2.0), o.sq(pt), qt2)),
                  o.div(o.un(UnOp.ATAN, o.div(o.mul(s, length), pt)),
                        o.mul(o.c(2.0), s, o.sq(pt), pt)))
        xx = _dot(o, dv, ax)
        dd = _dot(o, dv, dv)
        p = o.sqrt(o.add(one, o.mul(ss, o.sub(dd, o.sq(xx)))))
        q2 = o.add(one, o.mul(ss, o.sub(o.add(dd, o.sq(length)),
                                         o.mul(o.c(2.0), length, xx))))
        pp = o.mul(p, p)
        ftmp = o.add(
            o.div(xx, o.mul(o.c(2.0), pp, o.add(pp, o.mul(ss, xx, xx)))),
            o.div(o.sub(length, xx), o.mul(o.c(2.0), pp, q2)),
            o.div(o.add(o.un(UnOp.ATAN, o.div(o.mul(s, xx), p)),
                        o.un(UnOp.ATAN, o.div(o.mul(s, o.sub(length, xx)), p))),
                  o.mul(o.c(2.0), s, pp, p)))
        # The sum only grows while below 1 and is clipped at 1.
        f = o.sel(o.lt(f, one), d.bin(BinOp.MIN, o.add(f, ftmp), one), f)
    return o.sub(f, t)


def _pick(o: Ops, cond: V, a: list[V], b: list[V]) -> list[V]:
    return [o.sel(cond, p, q) for p, q in zip(a, b, strict=True)]


def hf_conv_triangle(d: Any, x: list[V], vect: list[V], s: list[V], t: V) -> V:
    """Triangles ``vect[9n .. 9n+8]`` with kernel widths ``s[n]``, minus threshold ``t``."""
    o = Ops(d)
    x3 = coords3(x)
    f = o.c(0.0)
    for n in range(len(s)):
        p1, p2, p3 = (vect[9 * n + 3 * k:9 * n + 3 * k + 3] for k in range(3))
        f = o.add(f, _triangle(o, x3, p1, p2, p3, s[n]))
    return o.sub(f, t)


def hf_conv_mesh(d: Any, x: list[V], vect: list[V], tri: list[V], s: list[V], t: V) -> V:
    """Triangles given by 1-based vertex indices ``tri`` into the vertex array ``vect``."""
    o = Ops(d)
    x3 = coords3(x)
    f = o.c(0.0)
    for n in range(len(s)):
        corners = []
        for k in range(3):
            index = d.const_of(tri[3 * n + k])
            if index is None:
                raise Degenerate("hfConvMesh needs constant vertex indices")
            if not math.isfinite(index):
                raise Degenerate(f"hfConvMesh needs vertex indices in range (got {index})")
            i = int(index) - 1
            if i < 0 or 3 * i + 3 > len(vect):
                raise Degenerate(f"hfConvMesh vertex index {i + 1} is out of range")
            corners.append(vect[3 * i:3 * i + 3])
        f = o.add(f, _triangle(o, x3, *corners, s[n]))
    return o.sub(f, t)


def _triangle(o: Ops, x3: list[V], p1: list[V], p2: list[V], p3: list[V], sn: V) -> V:
    """One triangle's closed-form kernel integral."""
    two = o.c(2.0)
    l0 = _norm(o, _sub3(o, p2, p1))
    l1 = _norm(o, _sub3(o, p3, p2))
    l2 = _norm(o, _sub3(o, p1, p3))
    # Relabel so the longest edge runs from a1 to a2, as the reference does.
    c1 = o.mul(o.le(l2, l1), o.lt(l0, l1))
    c2 = o.mul(o.sub(o.c(1.0), c1), o.mul(o.le(l1, l2), o.lt(l0, l2)))
    a1 = _pick(o, c1, p2, _pick(o, c2, p3, p1))
    a2 = _pick(o, c1, p3, _pick(o, c2, p1, p2))
    a3 = _pick(o, c1, p1, _pick(o, c2, p2, p3))
    a21 = _sub3(o, a2, a1)
    a13 = _sub3(o, a1, a3)
    len0 = _norm(o, a21)
    tt = o.neg(o.div(_dot(o, a21, a13), o.sq(len0)))
    b = [o.add(a1[k], o.mul(tt, a21[k])) for k in range(3)]
    dv = _sub3(o, x3, b)
    uvec = _sub3(o, a2, b)
    ul = _norm(o, uvec)
    uvec = [o.div(c, ul) for c in uvec]
    vvec = _sub3(o, a3, b)
    vl = _norm(o, vvec)
    vvec = [o.div(c, vl) for c in vvec]
    d2 = _dot(o, dv, dv)
    u = _dot(o, dv, uvec)
    v = _dot(o, dv, vvec)
    h = _norm(o, _sub3(o, a3, b))
    e1 = _norm(o, _sub3(o, a1, b))
    e2 = _norm(o, _sub3(o, a2, b))
    g = o.sub(v, h)
    m = o.add(o.mul(e2, g), o.mul(u, h))
    k = o.sub(o.mul(u, h), o.mul(e1, g))
    c2sq = o.add(o.div(o.c(1.0), o.sq(sn)), o.sub(d2, o.sq(u)))
    cc = o.sqrt(c2sq)
    q = o.sub(c2sq, o.sq(v))
    w = o.add(o.sub(c2sq, o.mul(two, v, h)), o.sq(h))
    hq = o.mul(o.sq(h), o.add(q, o.sq(u)))
    aa = o.sqrt(o.sub(o.add(o.mul(o.sq(e1), w), hq), o.mul(two, e1, h, u, g)))
    bb = o.sqrt(o.add(o.add(o.mul(o.sq(e2), w), hq), o.mul(two, e2, h, u, g)))
    n1 = o.add(e1, u)
    n2 = o.sub(e2, u)
    n3 = o.add(o.mul(e1, n1), o.mul(v, h))
    n4 = o.sub(o.neg(o.mul(e1, u)), o.mul(g, h))
    n5 = o.sub(o.neg(o.mul(e2, n2)), o.mul(v, h))
    n6 = o.add(o.neg(o.mul(e2, u)), o.mul(g, h))

    def arc(coef: V, p: V, r: V, den: V) -> V:
        return o.div(o.mul(coef, o.add(o.un(UnOp.ATAN, o.div(p, den)),
                                       o.un(UnOp.ATAN, o.div(r, den)))), den)

    total = o.add(arc(k, n3, n4, aa), arc(m, n5, n6, bb), arc(v, n1, n2, cc))
    return o.div(total, o.mul(two, q, sn))


def _atanh(o: Ops, v: V) -> V:
    one = o.c(1.0)
    return o.mul(o.c(0.5), o.un(UnOp.LOG, o.div(o.add(one, v), o.sub(one, v))))


def _arc_term(o: Ops, px: V, py: V, pz: V, r: V, s: V, th: V) -> V:
    """One arc of angle ``th`` (radians, at most pi) in its own frame."""
    two, one = o.c(2.0), o.c(1.0)
    ss = o.sq(s)
    a = o.mul(two, r, ss)
    d2 = o.add(o.sq(px), o.sq(py), o.sq(pz))
    b = o.add(one, o.mul(o.sq(r), ss), o.mul(ss, d2))
    p2 = o.sub(
        o.add(o.neg(o.mul(o.sq(o.sq(r)), o.sq(ss))),
              o.mul(two, o.sq(r), ss, o.sub(o.mul(ss, o.sub(d2, o.mul(two, o.sq(pz)))), one))),
        o.sq(o.add(one, o.mul(ss, d2))))
    neg = o.lt(p2, o.c(0.0))
    p1 = o.sqrt(o.sel(neg, o.neg(p2), p2))
    p3 = o.mul(p1, p2)
    sin_t, cos_t = o.un(UnOp.SIN, th), o.un(UnOp.COS, th)
    f1 = o.add(
        o.div(o.mul(b, py), o.mul(px, p2, o.sub(o.mul(a, px), b))),
        o.div(o.sub(o.mul(a, o.add(o.sq(px), o.sq(py)), sin_t), o.mul(b, py)),
              o.mul(px, p2, o.sub(o.mul(a, o.add(o.mul(px, cos_t), o.mul(py, sin_t))), b))))
    half = o.un(UnOp.TAN, o.div(th, two))
    ay = o.mul(a, py)
    axb = o.mul(o.add(o.mul(a, px), b), half)
    f_neg = o.div(o.mul(two, b, o.add(o.un(UnOp.ATAN, o.div(o.neg(ay), p1)),
                                      o.un(UnOp.ATAN, o.div(o.sub(ay, axb), p1)))), p3)
    f_pos = o.div(o.mul(two, b, o.add(_atanh(o, o.div(ay, p1)),
                                      _atanh(o, o.div(o.sub(axb, ay), p1)))), p3)
    return o.add(f1, o.sel(neg, f_neg, f_pos))


def hf_conv_arc(d: Any, x: list[V], center: list[V], radius: list[V], theta: list[V],
                axis: list[V], angle: list[V], s: list[V], t: V) -> V:
    """Arcs of ``theta[n]`` degrees and radius ``radius[n]`` about ``center``, turned by
    ``angle[n]`` degrees about ``axis``.

    The reference adds EPS to each angle and clamps theta inside the caller's
    arrays on every call, so its results drift with the number of evaluations; here
    the arrays are left alone and each call sees them as given (one EPS added).
    """
    o = Ops(d)
    x3 = coords3(x)
    rd = _PI_ARC / 180.0
    one = o.c(1.0)
    f = o.c(0.0)
    for n in range(len(s)):
        c = center[3 * n:3 * n + 3]
        ijk = [o.add(axis[3 * n + k], o.c(EPS)) for k in range(3)]
        length = _norm(o, ijk)
        length = o.sel(o.lt(length, o.c(EPS)), o.c(EPS), length)
        i, j, k = (o.div(v, length) for v in ijk)
        ang = o.neg(o.mul(o.c(rd), o.add(angle[n], o.c(EPS))))
        cs, sn = o.un(UnOp.COS, ang), o.un(UnOp.SIN, ang)
        oc = o.sub(one, cs)
        rel = _sub3(o, x3, c)
        rows = [
            [o.add(cs, o.mul(i, i, oc)), o.add(o.neg(o.mul(k, sn)), o.mul(i, j, oc)),
             o.add(o.mul(j, sn), o.mul(k, i, oc))],
            [o.add(o.mul(k, sn), o.mul(i, j, oc)), o.add(cs, o.mul(j, j, oc)),
             o.add(o.neg(o.mul(i, sn)), o.mul(j, k, oc))],
            [o.add(o.neg(o.mul(j, sn)), o.mul(k, i, oc)), o.add(o.mul(i, sn), o.mul(j, k, oc)),
             o.add(cs, o.mul(k, k, oc))],
        ]
        px, py, pz = (_dot(o, row, rel) for row in rows)
        th_deg = d.bin(BinOp.MIN, theta[n], o.c(360.0))
        over = o.gt(th_deg, o.c(180.0))
        # Beyond 180 degrees the reference adds a second arc, turned by -pi about z.
        ox = o.sub(o.mul(o.c(_OVER_C), px), o.mul(o.c(_OVER_S), py))
        oy = o.add(o.mul(o.c(_OVER_S), px), o.mul(o.c(_OVER_C), py))
        oz = o.mul(o.c(_OVER_Z), pz)
        over_th = o.mul(o.sub(th_deg, o.c(180.0)), o.c(rd))
        extra = _arc_term(o, ox, oy, oz, radius[n], s[n], over_th)
        f = o.add(f, o.sel(over, extra, o.c(0.0)))
        th = o.mul(o.sel(over, o.c(180.0), th_deg), o.c(rd))
        f = o.add(f, _arc_term(o, px, py, pz, radius[n], s[n], th))
    return o.sub(f, t)


LIBRARY_IMPL["hfconvliner"] = hf_conv_line_r
LIBRARY_IMPL["hfconvtriangle"] = hf_conv_triangle
LIBRARY_IMPL["hfconvarc"] = hf_conv_arc
LIBRARY_IMPL["hfconvmesh"] = hf_conv_mesh


def _fillet(o: Ops, f1: V, f2: V, r: V, union: bool) -> V:
    """SARDF fillets: a circular blend of radius ``r`` where |f1 - f2| <= r, else max/min.

    Where the quadratic has no real root the reference returns 0.
    """
    two, four = o.c(2.0), o.c(4.0)
    sgn = o.c(1.0 if union else -1.0)
    b = o.sub(o.sub(o.neg(o.mul(two, f1)), o.mul(two, f2)), o.mul(sgn, four, r))
    c = o.add(o.sq(f1), o.sq(f2), o.sq(r), o.mul(sgn, two, f1, r), o.mul(sgn, two, f2, r))
    ds = o.sub(o.sq(b), o.mul(four, two, c))
    root = o.sqrt(o.sel(o.lt(ds, o.c(0.0)), o.c(0.0), ds))
    # Union takes the smaller root, intersection the larger one.
    near = o.div(o.sub(o.neg(b), o.mul(sgn, root)), o.mul(two, two))
    near = o.sel(o.lt(ds, o.c(0.0)), o.c(0.0), near)
    inside = o.mul(o.le(f2, o.add(f1, r)), o.le(o.sub(f1, r), f2))
    low, high = (f1, f2) if union else (f2, f1)
    outside = o.sel(o.lt(f2, o.sub(f1, r)), low, o.sel(o.gt(f2, o.add(f1, r)), high, o.c(0.0)))
    return o.sel(inside, near, outside)


def hf_dblend_uni(d: Any, f1: V, f2: V, r: V) -> V:
    """``hfDBlendUni(f1, f2, r)``: union with a fillet of radius ``r``."""
    return _fillet(Ops(d), f1, f2, r, union=True)


def hf_dblend_int(d: Any, f1: V, f2: V, r: V) -> V:
    """``hfDBlendInt(f1, f2, r)``: intersection with a fillet of radius ``r``."""
    return _fillet(Ops(d), f1, f2, r, union=False)


LIBRARY_IMPL["hfdblenduni"] = hf_dblend_uni
LIBRARY_IMPL["hfdblendint"] = hf_dblend_int


def _space_map(d: Any, xt: list[V], source: list[V], target: list[V], b: list[V],
               cubic: bool) -> V:
    """Move ``xt`` in place by each source -> target pair's localized displacement.

    Pairs apply in order, each to the point the previous ones produced, as in the
    reference. The weight is ``(1 - r)^3 / (1 + r)`` for ``r <= 1`` (cubic) or
    ``exp(-r^2)``, with ``r`` the anisotropic distance to the target.
    """
    o = Ops(d)
    if len(xt) < 3:
        raise Degenerate("the point array needs 3 items")
    one = o.c(1.0)
    for i in range(0, len(source) - 2, 3):
        dt = [o.sub(target[i + k], source[i + k]) for k in range(3)]
        scaled = [o.div(o.sub(xt[k], target[i + k]),
                        o.mul(b[i + k], o.add(one, o.sqrt(o.sq(dt[k]))))) for k in range(3)]
        r2 = o.add(*(o.sq(v) for v in scaled))
        if cubic:
            r = o.sqrt(r2)
            w = o.div(o.mul(o.sq(o.sub(one, r)), o.sub(one, r)), o.add(one, r))
            w = o.sel(o.le(r, one), w, o.c(0.0))
        else:
            w = o.un(UnOp.EXP, o.neg(r2))
        for k in range(3):
            xt[k] = o.sub(xt[k], o.mul(w, dt[k]))
    return o.c(1.0)


def hf_space_map_cubic(d: Any, xt: list[V], source: list[V], target: list[V],
                       b: list[V]) -> V:
    """``hfSpaceMapCubic(xt, source, target, b)``."""
    return _space_map(d, xt, source, target, b, cubic=True)


def hf_space_map_exp(d: Any, xt: list[V], source: list[V], target: list[V],
                     b: list[V]) -> V:
    """``hfSpaceMapExp(xt, source, target, b)``."""
    return _space_map(d, xt, source, target, b, cubic=False)


LIBRARY_IMPL["hfspacemapcubic"] = hf_space_map_cubic
LIBRARY_IMPL["hfspacemapexp"] = hf_space_map_exp


def _bernstein(o: Ops, i: int, n: int, t: V) -> V:
    coef = math.comb(n, i)
    return o.mul(o.c(float(coef)), o.d.bin(BinOp.POW, o.sub(o.c(1.0), t), o.c(float(n - i))),
                 o.d.bin(BinOp.POW, t, o.c(float(i))))


def hf_bezier_volume(d: Any, x: list[V], l: V, m: V, n: V, bbox: list[V], w: list[V]) -> V:
    """Trivariate Bernstein volume of weights ``w`` over ``bbox``, clipped to the box.

    As in the reference, the second degree applies to z and the third to y, and the
    weights are indexed ``i*m*n + j*n + k``; the result is R0-intersected with the box.
    """
    o = Ops(d)
    x3 = coords3(x)
    sizes = [d.const_of(v) for v in (l, m, n)]
    if any(s is None or not 1 <= s <= len(w) for s in sizes) or len(bbox) < 6:
        raise Degenerate("hfBezierVolume needs constant degrees (1 to the number of "
                         "weights) and a 6-item box")
    nl, nm, nn = (int(s) for s in sizes)  # type: ignore[arg-type]
    if len(w) < nl * nm * nn:
        raise Degenerate(f"hfBezierVolume needs {nl * nm * nn} weights, got {len(w)}")
    u = [o.div(o.sub(x3[k], bbox[k]), o.sub(bbox[k + 3], bbox[k])) for k in range(3)]
    bu = [_bernstein(o, i, nl - 1, u[0]) for i in range(nl)]
    bv = [_bernstein(o, j, nm - 1, u[2]) for j in range(nm)]
    bw = [_bernstein(o, k, nn - 1, u[1]) for k in range(nn)]
    value = o.c(0.0)
    for i in range(nl):
        for j in range(nm):
            for k in range(nn):
                value = o.add(value, o.mul(bu[i], bv[j], bw[k], w[i * nm * nn + j * nn + k]))
    slab = [o.mul(o.sub(bbox[k + 3], x3[k]), o.sub(x3[k], bbox[k])) for k in range(3)]
    cube = o.inter(o.inter(slab[0], slab[1]), slab[2])
    return o.inter(cube, value)


LIBRARY_IMPL["hfbeziervolume"] = hf_bezier_volume


def _sardf(d: Any, fn: Any, f1: V, f2: V, r: V, alpha: V) -> V:
    if not d.symbolic:
        return fn(f1, f2, r, alpha)
    rc, ac = d.const_of(r), d.const_of(alpha)
    if rc is None or ac is None:
        raise NotLowerable("a SARDF operation with a point-dependent radius or angle")
    c1, c2 = d.const_of(f1), d.const_of(f2)
    if c1 is not None and c2 is not None:
        return d.const(float(fn(c1, c2, rc, ac)[0]))
    # Its branches and quartic roots are evaluated by numpy, outside the tape.
    return d.count(HFExtern(lambda x, y, z: fn(x, y, rc, ac), name=fn.__name__, x=f1, y=f2))


def hf_duni(d: Any, f1: V, f2: V, r: V, alpha: V) -> V:
    """``hfDUni(f1, f2, r, alpha)``: SARDF union."""
    return _sardf(d, uni_sardf, f1, f2, r, alpha)


def hf_dint(d: Any, f1: V, f2: V, r: V, alpha: V) -> V:
    """``hfDInt(f1, f2, r, alpha)``: SARDF intersection."""
    return _sardf(d, int_sardf, f1, f2, r, alpha)


def hf_dsub(d: Any, f1: V, f2: V, r: V, alpha: V) -> V:
    """``hfDSub(f1, f2, r, alpha)``: SARDF intersection with the negated second field."""
    return _sardf(d, int_sardf, f1, Ops(d).neg(f2), r, alpha)


LIBRARY_IMPL["hfduni"] = hf_duni
LIBRARY_IMPL["hfdint"] = hf_dint
LIBRARY_IMPL["hfdsub"] = hf_dsub
