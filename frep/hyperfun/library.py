"""The FRep library of HyperFun (``hflibrary_lib``) over a value domain.

Each function takes the domain ``d`` and the call's arguments in source order:
arrays as Python lists of domain values (mapping functions rewrite them in place:
HyperFun passes arrays by reference), reals as domain values. Formulas follow the
reference library, including its conventions (``hfScale3D`` divides, blends use a
sum of squares, rotation angles in radians).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from frep.expr import BinOp, RKind, UnOp
from frep.hyperfun import ops
from frep.hyperfun.domain import EPS

__all__ = ["LIBRARY_IMPL", "SENTINEL"]

SENTINEL = -1111111111111.0
"""What library primitives return for degenerate parameters."""

V = Any
LIBRARY_IMPL: dict[str, Callable[..., V]] = {}


def _register(*names: str) -> Callable[[Callable[..., V]], Callable[..., V]]:
    def deco(fn: Callable[..., V]) -> Callable[..., V]:
        for n in names:
            LIBRARY_IMPL[n] = fn
        return fn
    return deco


class Ops:
    """Infix helpers so formulas read like the reference's C."""

    def __init__(self, d: Any) -> None:
        self.d = d

    def c(self, v: float) -> V:
        return self.d.const(v)

    def add(self, *vs: V) -> V:
        acc = vs[0]
        for v in vs[1:]:
            acc = self.d.bin(BinOp.ADD, acc, v)
        return acc

    def sub(self, a: V, b: V) -> V:
        return self.d.bin(BinOp.SUB, a, b)

    def mul(self, *vs: V) -> V:
        acc = vs[0]
        for v in vs[1:]:
            acc = self.d.bin(BinOp.MUL, acc, v)
        return acc

    def div(self, a: V, b: V) -> V:
        return self.d.bin(BinOp.DIV, a, b)

    def sq(self, a: V) -> V:
        return self.d.bin(BinOp.MUL, a, a)

    def neg(self, a: V) -> V:
        return self.d.un(UnOp.NEG, a)

    def sqrt(self, a: V) -> V:
        return self.d.un(UnOp.SQRT, a)

    def un(self, op: UnOp, a: V) -> V:
        return self.d.un(op, a)

    def lt(self, a: V, b: V) -> V:
        return self.d.bin(BinOp.LT, a, b)

    def le(self, a: V, b: V) -> V:
        return self.d.bin(BinOp.LE, a, b)

    def gt(self, a: V, b: V) -> V:
        return self.d.bin(BinOp.GT, a, b)

    def sel(self, c: V, a: V, b: V) -> V:
        return self.d.select(c, a, b)

    def inter(self, a: V, b: V) -> V:
        return self.d.rfunc(RKind.INTERSECTION, a, b)

    def union(self, a: V, b: V) -> V:
        return self.d.rfunc(RKind.UNION, a, b)


def coords3(x: list[V]) -> list[V]:
    """The first three items of the coordinate array ``x`` (an error if it is shorter)."""
    if len(x) < 3:
        raise Degenerate("the point array needs 3 items")
    return x[:3]


class Degenerate(Exception):
    """A statically wrong-size array: the reference returns its sentinel."""


# -- primitives -------------------------------------------------------------------------
@_register("hfsphere")
def hf_sphere(d: Any, x: list[V], c: list[V], r: V) -> V:
    o = Ops(d)
    x0, x1, x2 = coords3(x)
    xt, yt, zt = o.sub(x0, c[0]), o.sub(x1, c[1]), o.sub(x2, c[2])
    return o.sub(o.mul(r, r), o.add(o.sq(xt), o.sq(yt), o.sq(zt)))


@_register("hfellipsoid")
def hf_ellipsoid(d: Any, x: list[V], c: list[V], a: V, b: V, c3: V) -> V:
    o = Ops(d)
    x0, x1, x2 = coords3(x)
    t = [o.div(o.sub(x0, c[0]), a), o.div(o.sub(x1, c[1]), b), o.div(o.sub(x2, c[2]), c3)]
    val = o.sub(o.sub(o.sub(o.c(1.0), o.sq(t[0])), o.sq(t[1])), o.sq(t[2]))
    bad = d.bin(BinOp.MAX, d.bin(BinOp.MAX, o.lt(a, o.c(EPS)), o.lt(b, o.c(EPS))),
                o.lt(c3, o.c(EPS)))
    return o.sel(bad, o.c(SENTINEL), val)


_AXES = {"x": (0, 1, 2), "y": (1, 0, 2), "z": (2, 0, 1)}


def _centered(o: Ops, x: list[V], c: list[V], axis: str) -> tuple[V, V, V]:
    x3 = coords3(x)
    k, u, v = _AXES[axis]
    return o.sub(x3[k], c[k]), o.sub(x3[u], c[u]), o.sub(x3[v], c[v])


def _cylinder(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], r: V) -> V:
        o = Ops(d)
        _, u, v = _centered(o, x, c, axis)
        return o.sub(o.mul(r, r), o.add(o.sq(u), o.sq(v)))
    return fn


def _ellcyl(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], a: V, b: V) -> V:
        o = Ops(d)
        _, u, v = _centered(o, x, c, axis)
        return o.sub(o.sub(o.c(1.0), o.sq(o.div(u, a))), o.sq(o.div(v, b)))
    return fn


def _cone(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], r: V) -> V:
        o = Ops(d)
        k, u, v = _centered(o, x, c, axis)
        return o.sub(o.sub(o.sq(k), o.sq(o.div(u, r))), o.sq(o.div(v, r)))
    return fn


def _ellcone(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], a: V, b: V) -> V:
        o = Ops(d)
        k, u, v = _centered(o, x, c, axis)
        return o.sub(o.sub(o.sq(k), o.sq(o.div(u, a))), o.sq(o.div(v, b)))
    return fn


def _torus(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], big: V, small: V) -> V:
        o = Ops(d)
        k, u, v = _centered(o, x, c, axis)
        uv = o.add(o.sq(u), o.sq(v))
        val = o.sub(o.sub(o.mul(small, small), o.add(uv, o.sq(k))), o.mul(big, big))
        return o.add(val, o.mul(o.c(2.0), big, o.sqrt(uv)))
    return fn


for _ax in "xyz":
    LIBRARY_IMPL[f"hfcylinder{_ax}"] = _cylinder(_ax)
    LIBRARY_IMPL[f"hfellcyl{_ax}"] = _ellcyl(_ax)
    LIBRARY_IMPL[f"hfcone{_ax}"] = _cone(_ax)
    LIBRARY_IMPL[f"hfellcone{_ax}"] = _ellcone(_ax)
    LIBRARY_IMPL[f"hftorus{_ax}"] = _torus(_ax)


@_register("hfblock")
def hf_block(d: Any, x: list[V], v: list[V], dx: V, dy: V, dz: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    sides = []
    for i, w in enumerate((dx, dy, dz)):
        sides.append(o.mul(o.sub(x3[i], v[i]), o.sub(o.add(v[i], w), x3[i])))
    val = o.inter(o.inter(sides[0], sides[1]), sides[2])
    bad = d.bin(BinOp.MAX, d.bin(BinOp.MAX, o.lt(dx, o.c(0.0)), o.lt(dy, o.c(0.0))),
                o.lt(dz, o.c(0.0)))
    return o.sel(bad, o.c(SENTINEL), val)


@_register("hfsuperell")
def hf_superell(d: Any, x: list[V], c: list[V], a: V, b: V, c3: V, s1: V, s2: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    t = [o.un(UnOp.ABS, o.div(o.sub(x3[i], c[i]), w)) for i, w in enumerate((a, b, c3))]
    e2 = o.div(o.c(2.0), s2)
    e1 = o.div(o.c(2.0), s1)
    pw = lambda base, e: d.bin(BinOp.POW, base, e)  # noqa: E731
    inner = o.add(pw(t[0], e2), pw(t[1], e2))
    return o.sub(o.sub(o.c(1.0), pw(inner, o.div(s2, s1))), pw(t[2], e1))


# -- blends -----------------------------------------------------------------------------
def _displacement(o: Ops, f1: V, f2: V, a0: V, a1: V, a2: V) -> V:
    return o.div(a0, o.add(o.c(1.0), o.sq(o.div(f1, a1)), o.sq(o.div(f2, a2))))


@_register("hfblenduni")
def hf_blend_uni(d: Any, f1: V, f2: V, a0: V, a1: V, a2: V) -> V:
    o = Ops(d)
    return o.add(o.union(f1, f2), _displacement(o, f1, f2, a0, a1, a2))


@_register("hfblendint")
def hf_blend_int(d: Any, f1: V, f2: V, a0: V, a1: V, a2: V) -> V:
    o = Ops(d)
    return o.add(o.inter(f1, f2), _displacement(o, f1, f2, a0, a1, a2))


# -- space mappings (rewrite the array, return 1) ---------------------------------------
@_register("hfshift3d")
def hf_shift3d(d: Any, xt: list[V], dx: V, dy: V, dz: V) -> V:
    o = Ops(d)
    for i, w in enumerate((dx, dy, dz)[:len(xt)]):
        xt[i] = o.sub(xt[i], w)
    return o.c(1.0)


@_register("hfscale3d")
def hf_scale3d(d: Any, xt: list[V], sx: V, sy: V, sz: V) -> V:
    o = Ops(d)
    for i, w in enumerate((sx, sy, sz)[:len(xt)]):
        xt[i] = o.div(xt[i], w)
    return o.c(1.0)


@_register("hfstretch3d")
def hf_stretch3d(d: Any, xt: list[V], x0: list[V], sx: V, sy: V, sz: V) -> V:
    o = Ops(d)
    for i, w in enumerate((sx, sy, sz)[:len(xt)]):
        xt[i] = o.add(x0[i], o.div(o.sub(xt[i], x0[i]), w))
    return o.c(1.0)


_ROT = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}


def _rotate(axis: str) -> Callable[..., V]:
    def fn(d: Any, xt: list[V], theta: V) -> V:
        o = Ops(d)
        i, j = _ROT[axis]
        coords3(xt)
        ct, st = o.un(UnOp.COS, theta), o.un(UnOp.SIN, theta)
        u, v = xt[i], xt[j]
        xt[i] = o.add(o.mul(u, ct), o.mul(v, st))
        xt[j] = o.add(o.neg(o.mul(u, st)), o.mul(v, ct))
        return o.c(1.0)
    return fn


def _twist(axis: str) -> Callable[..., V]:
    def fn(d: Any, xt: list[V], p1: V, p2: V, t1: V, t2: V) -> V:
        o = Ops(d)
        coords3(xt)
        k = _AXES[axis][0]
        i, j = _ROT[axis]
        t = o.div(o.sub(xt[k], p1), o.sub(p2, p1))
        theta = o.add(o.mul(o.sub(o.c(1.0), t), t1), o.mul(t, t2))
        ct, st = o.un(UnOp.COS, theta), o.un(UnOp.SIN, theta)
        u, v = xt[i], xt[j]
        xt[i] = o.add(o.mul(u, ct), o.mul(v, st))
        xt[j] = o.add(o.neg(o.mul(u, st)), o.mul(v, ct))
        return o.c(1.0)
    return fn


def _taper(axis: str) -> Callable[..., V]:
    def fn(d: Any, xt: list[V], p1: V, p2: V, s1: V, s2: V) -> V:
        o = Ops(d)
        coords3(xt)
        k = _AXES[axis][0]
        i, j = _ROT[axis]
        p = xt[k]
        t = o.div(o.sub(p, p1), o.sub(p2, p1))
        mid = o.add(o.mul(o.sub(o.c(1.0), t), s1), o.mul(t, s2))
        s = o.sel(o.lt(p, p1), s1, o.sel(o.gt(p, p2), s2, mid))
        s = o.sel(o.lt(o.un(UnOp.ABS, s), o.c(EPS)), o.c(1.0), s)
        xt[i] = o.div(xt[i], s)
        xt[j] = o.div(xt[j], s)
        return o.c(1.0)
    return fn


for _ax in "xyz":
    LIBRARY_IMPL[f"hfrotate3d{_ax}"] = _rotate(_ax)
    LIBRARY_IMPL[f"hftwist{_ax}"] = _twist(_ax)
    LIBRARY_IMPL[f"hftaper{_ax}"] = _taper(_ax)

_ = ops


# -- noise, blobby and convolution families ------------------------------------------------
@_register("hfnoiseg")
def hf_noise_g(d: Any, x: list[V], amp: V, freq: V, phase: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    arg = [o.mul(freq, t) for t in x3]
    s = [o.un(UnOp.SIN, t) for t in arg]
    a1d = o.div(amp, o.c(1.17))
    ser = []
    for i in range(3):  # cyclic: x uses z, y uses x, z uses y
        s2 = o.mul(a1d, o.un(UnOp.SIN, o.add(o.div(arg[i], o.c(1.35)),
                                             o.mul(phase, s[(i + 2) % 3]))))
        ser.append(o.add(o.mul(amp, s[i]), s2))
    return o.mul(ser[0], ser[1], ser[2])


def _r2(o: Ops, x3: list[V], cx: V, cy: V, cz: V) -> V:
    return o.add(o.sq(o.sub(x3[0], cx)), o.sq(o.sub(x3[1], cy)), o.sq(o.sub(x3[2], cz)))


@_register("hfblobby")
def hf_blobby(d: Any, x: list[V], x0: list[V], y0: list[V], z0: list[V], a: list[V],
              b: list[V], t: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    acc = o.c(0.0)
    for i in range(len(x0)):
        r2 = _r2(o, x3, x0[i], y0[i], z0[i])
        acc = o.add(acc, o.mul(b[i], o.un(UnOp.EXP, o.neg(o.mul(a[i], r2)))))
    return o.sub(acc, t)


@_register("hfmetaball")
def hf_metaball(d: Any, x: list[V], x0: list[V], y0: list[V], z0: list[V], b: list[V],
                dd: list[V], t: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    acc = o.c(0.0)
    for i in range(len(x0)):
        r = o.sqrt(_r2(o, x3, x0[i], y0[i], z0[i]))
        di = dd[i]
        near = o.mul(b[i], o.sub(o.c(1.0), o.div(o.mul(o.c(3.0), o.sq(r)), o.sq(di))))
        mid = o.mul(o.c(1.5), b[i], o.sq(o.sub(o.c(1.0), o.div(r, di))))
        term = o.sel(o.le(r, o.div(di, o.c(3.0))), near,
                     o.sel(o.lt(r, di), mid, o.c(0.0)))
        acc = o.add(acc, o.sel(o.le(di, o.c(0.0)), o.c(0.0), term))
    return o.sub(acc, t)


@_register("hfsoft")
def hf_soft(d: Any, x: list[V], x0: list[V], y0: list[V], z0: list[V], dd: list[V],
            t: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    acc = o.c(0.0)
    for i in range(len(x0)):
        r2 = _r2(o, x3, x0[i], y0[i], z0[i])
        d2 = o.sq(dd[i])
        q = o.div(r2, d2)
        term = o.add(o.sub(o.c(1.0), o.mul(o.c(22.0 / 9.0), q)),
                     o.mul(o.c(17.0 / 9.0), o.sq(q)))
        term = o.sub(term, o.mul(o.c(4.0 / 9.0), o.sq(q), q))
        acc = o.add(acc, o.sel(o.le(r2, d2), term, o.c(0.0)))
    return o.sub(acc, t)


@_register("hfconvpoint")
def hf_conv_point(d: Any, x: list[V], vect: list[V], s: list[V], t: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    acc = o.c(0.0)
    for n in range(len(s)):
        r2 = _r2(o, x3, vect[3 * n], vect[3 * n + 1], vect[3 * n + 2])
        acc = o.add(acc, o.div(o.c(1.0), o.sq(o.add(o.c(1.0), o.mul(s[n], s[n], r2)))))
    return o.sub(acc, t)


def _conv_segment(d: Any, x3: list[V], b: list[V], e: list[V], s: V) -> V:
    o = Ops(d)
    diff = [o.sub(e[k], b[k]) for k in range(3)]
    length = o.sqrt(o.add(*(o.sq(v) for v in diff)))
    d.fail(d.bin(BinOp.EQ, length, o.c(0.0)))  # the reference aborts on a zero-length segment
    ax = [o.div(v, length) for v in diff]
    dv = [o.sub(x3[k], b[k]) for k in range(3)]
    xx = o.add(o.mul(dv[0], ax[0]), o.mul(dv[1], ax[1]), o.mul(dv[2], ax[2]))
    dd = o.add(*(o.mul(v, v) for v in dv))
    ss = o.mul(s, s)
    p = o.sqrt(o.add(o.c(1.0), o.mul(ss, o.sub(dd, o.mul(xx, xx)))))
    q = o.sqrt(o.add(o.c(1.0), o.mul(ss, o.sub(o.add(dd, o.mul(length, length)),
                                              o.mul(o.c(2.0), length, xx)))))
    pp = o.mul(p, p)
    t1 = o.div(xx, o.mul(o.c(2.0), pp, o.add(pp, o.mul(ss, xx, xx))))
    t2 = o.div(o.sub(length, xx), o.mul(o.c(2.0), pp, o.mul(q, q)))
    at = o.add(o.un(UnOp.ATAN, o.div(o.mul(s, xx), p)),
               o.un(UnOp.ATAN, o.div(o.mul(s, o.sub(length, xx)), p)))
    t3 = o.div(at, o.mul(o.c(2.0), s, pp, p))
    return o.add(o.add(t1, t2), t3)


@_register("hfconvline")
def hf_conv_line(d: Any, x: list[V], begin: list[V], end: list[V], s: list[V], t: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    acc = o.c(0.0)
    for n in range(len(s)):
        acc = o.add(acc, _conv_segment(d, x3, begin[3 * n:3 * n + 3], end[3 * n:3 * n + 3], s[n]))
    return o.sub(acc, t)


@_register("hfconvcurve")
def hf_conv_curve(d: Any, x: list[V], vect: list[V], s: list[V], t: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    acc = o.c(0.0)
    for n in range(len(s)):
        seg = _conv_segment(d, x3, vect[3 * n:3 * n + 3], vect[3 * n + 3:3 * n + 6], s[n])
        acc = o.add(acc, seg)
    return o.sub(acc, t)


# -- distance primitives ----------------------------------------------------------------
def _dtorus(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], big: V, small: V) -> V:
        o = Ops(d)
        k, u, v = _centered(o, x, c, axis)
        ring = o.sub(o.sqrt(o.add(o.sq(u), o.sq(v))), big)
        return o.sub(small, o.sqrt(o.add(o.sq(ring), o.sq(k))))
    return fn


def _dcone(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], r: V) -> V:
        o = Ops(d)
        k, u, v = _centered(o, x, c, axis)
        t = o.un(UnOp.ATAN, r)
        return o.sub(o.mul(o.un(UnOp.ABS, k), o.un(UnOp.SIN, t)),
                     o.mul(o.sqrt(o.add(o.sq(u), o.sq(v))), o.un(UnOp.COS, t)))
    return fn


for _ax in "xyz":
    LIBRARY_IMPL[f"hfdtorus{_ax}"] = _dtorus(_ax)
    LIBRARY_IMPL[f"hfdcone{_ax}"] = _dcone(_ax)


@_register("hfdcylinder")
def hf_dcylinder(d: Any, x: list[V], c: list[V], u: list[V], r: V) -> V:
    o = Ops(d)
    x3 = coords3(x)
    w = [o.sub(x3[k], c[k]) for k in range(3)]
    norm = o.sqrt(o.add(*(o.sq(v) for v in u[:3])))
    uh = [o.div(v, norm) for v in u[:3]]
    along = o.add(*(o.mul(w[k], uh[k]) for k in range(3)))
    perp = [o.sub(w[k], o.mul(along, uh[k])) for k in range(3)]
    return o.sub(r, o.sqrt(o.add(*(o.sq(v) for v in perp))))


@_register("hfsawtooth")
def hf_sawtooth(d: Any, t: V, n: V, a: V, f: V) -> V:
    o = Ops(d)
    nc = d.const_of(n)
    if nc is None:
        raise Degenerate("hfSawtooth needs a constant number of terms")
    if not math.isfinite(nc):
        raise Degenerate(f"hfSawtooth needs a finite number of terms (got {nc})")
    acc = o.c(0.0)
    for i in range(1, int(nc)):  # each term is charged to the budget, which ends a huge n
        acc = o.add(acc, o.div(o.un(UnOp.SIN, o.mul(o.c(2.0 * 3.141592653589793 * i), f, t)),
                               o.c(float(i))))
    return o.mul(o.div(o.c(2.0), o.mul(a, o.c(3.141592653589793))), o.sub(o.c(0.5), acc))


# -- attribute functions ----------------------------------------------------------------
# The ``hfA_*`` toolbox lives in library_attr (values), library_colour (array writes) and
# library_noise (textures); library_attr registers them all.
