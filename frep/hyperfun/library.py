"""The FRep library of HyperFun (``hflibrary_lib``) over a value domain.

Each function takes the domain ``d`` and the call's arguments in source order:
arrays as Python lists of domain values (mapping functions rewrite them in place:
HyperFun passes arrays by reference), reals as domain values. Formulas follow the
reference library, including its conventions (``hfScale3D`` divides, blends use a
sum of squares, rotation angles in radians).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from frep.expr import BinOp, RKind, UnOp
from frep.hyperfun.domain import EPS
from frep.hyperfun import ops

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


class _Ops:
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


def _x3(x: list[V]) -> list[V]:
    if len(x) < 3:
        raise _Degenerate("the point array needs 3 items")
    return x[:3]


class _Degenerate(Exception):
    """A statically wrong-size array: the reference returns its sentinel."""


# -- primitives -------------------------------------------------------------------------
@_register("hfsphere")
def hf_sphere(d: Any, x: list[V], c: list[V], r: V) -> V:
    o = _Ops(d)
    x0, x1, x2 = _x3(x)
    xt, yt, zt = o.sub(x0, c[0]), o.sub(x1, c[1]), o.sub(x2, c[2])
    return o.sub(o.mul(r, r), o.add(o.sq(xt), o.sq(yt), o.sq(zt)))


@_register("hfellipsoid")
def hf_ellipsoid(d: Any, x: list[V], c: list[V], a: V, b: V, c3: V) -> V:
    o = _Ops(d)
    x0, x1, x2 = _x3(x)
    t = [o.div(o.sub(x0, c[0]), a), o.div(o.sub(x1, c[1]), b), o.div(o.sub(x2, c[2]), c3)]
    val = o.sub(o.sub(o.sub(o.c(1.0), o.sq(t[0])), o.sq(t[1])), o.sq(t[2]))
    bad = d.bin(BinOp.MAX, d.bin(BinOp.MAX, o.lt(a, o.c(EPS)), o.lt(b, o.c(EPS))),
                o.lt(c3, o.c(EPS)))
    return o.sel(bad, o.c(SENTINEL), val)


_AXES = {"x": (0, 1, 2), "y": (1, 0, 2), "z": (2, 0, 1)}


def _centered(o: _Ops, x: list[V], c: list[V], axis: str) -> tuple[V, V, V]:
    x3 = _x3(x)
    k, u, v = _AXES[axis]
    return o.sub(x3[k], c[k]), o.sub(x3[u], c[u]), o.sub(x3[v], c[v])


def _cylinder(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], r: V) -> V:
        o = _Ops(d)
        _, u, v = _centered(o, x, c, axis)
        return o.sub(o.mul(r, r), o.add(o.sq(u), o.sq(v)))
    return fn


def _ellcyl(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], a: V, b: V) -> V:
        o = _Ops(d)
        _, u, v = _centered(o, x, c, axis)
        return o.sub(o.sub(o.c(1.0), o.sq(o.div(u, a))), o.sq(o.div(v, b)))
    return fn


def _cone(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], r: V) -> V:
        o = _Ops(d)
        k, u, v = _centered(o, x, c, axis)
        return o.sub(o.sub(o.sq(k), o.sq(o.div(u, r))), o.sq(o.div(v, r)))
    return fn


def _ellcone(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], a: V, b: V) -> V:
        o = _Ops(d)
        k, u, v = _centered(o, x, c, axis)
        return o.sub(o.sub(o.sq(k), o.sq(o.div(u, a))), o.sq(o.div(v, b)))
    return fn


def _torus(axis: str) -> Callable[..., V]:
    def fn(d: Any, x: list[V], c: list[V], big: V, small: V) -> V:
        o = _Ops(d)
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
    o = _Ops(d)
    x3 = _x3(x)
    sides = []
    for i, w in enumerate((dx, dy, dz)):
        sides.append(o.mul(o.sub(x3[i], v[i]), o.sub(o.add(v[i], w), x3[i])))
    val = o.inter(o.inter(sides[0], sides[1]), sides[2])
    bad = d.bin(BinOp.MAX, d.bin(BinOp.MAX, o.lt(dx, o.c(0.0)), o.lt(dy, o.c(0.0))),
                o.lt(dz, o.c(0.0)))
    return o.sel(bad, o.c(SENTINEL), val)


@_register("hfsuperell")
def hf_superell(d: Any, x: list[V], c: list[V], a: V, b: V, c3: V, s1: V, s2: V) -> V:
    o = _Ops(d)
    x3 = _x3(x)
    t = [o.un(UnOp.ABS, o.div(o.sub(x3[i], c[i]), w)) for i, w in enumerate((a, b, c3))]
    e2 = o.div(o.c(2.0), s2)
    e1 = o.div(o.c(2.0), s1)
    pw = lambda base, e: d.bin(BinOp.POW, base, e)  # noqa: E731
    inner = o.add(pw(t[0], e2), pw(t[1], e2))
    return o.sub(o.sub(o.c(1.0), pw(inner, o.div(s2, s1))), pw(t[2], e1))


# -- blends -----------------------------------------------------------------------------
def _displacement(o: _Ops, f1: V, f2: V, a0: V, a1: V, a2: V) -> V:
    return o.div(a0, o.add(o.c(1.0), o.sq(o.div(f1, a1)), o.sq(o.div(f2, a2))))


@_register("hfblenduni")
def hf_blend_uni(d: Any, f1: V, f2: V, a0: V, a1: V, a2: V) -> V:
    o = _Ops(d)
    return o.add(o.union(f1, f2), _displacement(o, f1, f2, a0, a1, a2))


@_register("hfblendint")
def hf_blend_int(d: Any, f1: V, f2: V, a0: V, a1: V, a2: V) -> V:
    o = _Ops(d)
    return o.add(o.inter(f1, f2), _displacement(o, f1, f2, a0, a1, a2))


# -- space mappings (rewrite the array, return 1) ---------------------------------------
@_register("hfshift3d")
def hf_shift3d(d: Any, xt: list[V], dx: V, dy: V, dz: V) -> V:
    o = _Ops(d)
    for i, w in enumerate((dx, dy, dz)[:len(xt)]):
        xt[i] = o.sub(xt[i], w)
    return o.c(1.0)


@_register("hfscale3d")
def hf_scale3d(d: Any, xt: list[V], sx: V, sy: V, sz: V) -> V:
    o = _Ops(d)
    for i, w in enumerate((sx, sy, sz)[:len(xt)]):
        xt[i] = o.div(xt[i], w)
    return o.c(1.0)


@_register("hfstretch3d")
def hf_stretch3d(d: Any, xt: list[V], x0: list[V], sx: V, sy: V, sz: V) -> V:
    o = _Ops(d)
    for i, w in enumerate((sx, sy, sz)[:len(xt)]):
        xt[i] = o.add(x0[i], o.div(o.sub(xt[i], x0[i]), w))
    return o.c(1.0)


_ROT = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}


def _rotate(axis: str) -> Callable[..., V]:
    def fn(d: Any, xt: list[V], theta: V) -> V:
        o = _Ops(d)
        i, j = _ROT[axis]
        _x3(xt)
        ct, st = o.un(UnOp.COS, theta), o.un(UnOp.SIN, theta)
        u, v = xt[i], xt[j]
        xt[i] = o.add(o.mul(u, ct), o.mul(v, st))
        xt[j] = o.add(o.neg(o.mul(u, st)), o.mul(v, ct))
        return o.c(1.0)
    return fn


def _twist(axis: str) -> Callable[..., V]:
    def fn(d: Any, xt: list[V], p1: V, p2: V, t1: V, t2: V) -> V:
        o = _Ops(d)
        _x3(xt)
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
        o = _Ops(d)
        _x3(xt)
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
