"""HyperFun's attribute functions that write colours into arrays (``s`` or the model's own).

Each takes the domain ``d`` and the call's arguments in source order; arrays are
Python lists of domain values, rewritten in place (HyperFun passes arrays by
reference), and a write that the reference makes only at some points becomes a
select between the new and the old item. Formulas, argument orders and quirks
follow the reference library's C code (its arguments arrive reversed, ``f_a[0]``
being the last), where it differs from its own comments:

* ``hfA_Cerp`` is registered with ``hfA_Lerp``'s code: it interpolates linearly.
* ``hfA_LookUpTable`` / ``hfA_SmoothLookUpTable`` give the *last* attribute set below
  the first entry (the first set is written, then overwritten).
* ``hfA_Spline`` at exactly ``x = xmax`` evaluates span ``nspans - 3`` at local
  parameter 3; with fewer than 6 knots that span does not exist (the reference
  reads before the array) and the spline's end value is used instead.
* ``hfA_HSVToRGB`` wraps the hue by repeated +-360; hues more than four turns out
  are first brought near by one multiple of 360 (a rounding step the reference
  does not take), and an infinite hue gives NaN where the reference never returns.

Arrays that are statically too short for what the reference reads are reported at
load (the reference reads past their end).
"""

from __future__ import annotations

from typing import Any

from frep.expr import BinOp, UnOp
from frep.hyperfun import ops
from frep.hyperfun.domain import EPS
from frep.hyperfun.library import Degenerate, Ops

__all__ = ["COLOUR"]

V = Any


def _need(name: str, arrays: dict[str, list[V]], size: int) -> None:
    for label, arr in arrays.items():
        if len(arr) < size:
            raise Degenerate(f"{name}: array {label} needs at least {size} items "
                              f"(has {len(arr)})")


def hfa_setcolor(d: Any, f: V, s: list[V], r: V, g: V, b: V) -> V:
    """``s[1..3] = (r, g, b)`` where ``f >= 0``."""
    o = Ops(d)
    _need("hfA_SetColor", {"s": s}, 3)
    on = d.bin(BinOp.GE, f, o.c(0.0))
    for i, v in enumerate((r, g, b)):
        s[i] = o.sel(on, v, s[i])
    return o.c(1.0)


def hfa_setattributes(d: Any, f: V, s: list[V], s1: list[V]) -> V:
    """``s = s1`` item by item (as many as both have) where ``f >= 0``."""
    o = Ops(d)
    on = d.bin(BinOp.GE, f, o.c(0.0))
    for i in range(min(len(s), len(s1))):
        s[i] = o.sel(on, s1[i], s[i])
    return o.c(1.0)


def hfa_union(d: Any, f1: V, f2: V, out: list[V], c1: list[V], c2: list[V], op: V) -> V:
    """The R0 union of ``f1`` and ``f2``, writing the attributes of the part a point is in.

    Where the union is ``> -EPS``: ``c1`` inside ``f1`` only, ``c2`` inside ``f2`` only;
    elsewhere (both inside, or both just outside) by ``op`` truncated to an integer:
    0 ``c1``, 1 ``c2``, 2 ``c1 + c2``, 3 the smaller, 4 the larger item; any other
    ``op`` writes nothing.
    """
    o = Ops(d)
    _need("hfA_Union", {"input1": c1, "input2": c2}, len(out))
    u = o.union(f1, f2)
    write = o.gt(u, o.c(-EPS))
    zero = o.c(0.0)
    only1 = o.mul(d.bin(BinOp.GE, f1, zero), o.lt(f2, zero))
    only2 = o.mul(d.bin(BinOp.GE, f2, zero), o.lt(f1, zero))
    code = ops.trunc(d, op)
    for i in range(len(out)):
        a, b = c1[i], c2[i]
        cases = [a, b, o.add(a, b), o.sel(o.gt(a, b), b, a), o.sel(o.gt(a, b), a, b)]
        both = out[i]
        for k in range(len(cases) - 1, -1, -1):
            both = o.sel(d.bin(BinOp.EQ, code, o.c(float(k))), cases[k], both)
        new = o.sel(only1, a, o.sel(only2, b, both))
        out[i] = o.sel(write, new, out[i])
    return u


def hfa_lerp(d: Any, s: list[V], s1: list[V], s2: list[V], f: V, fmin: V, fmax: V) -> V:
    """``s = (1 - t) s1 + t s2``, t = (f - fmin) / (fmax - fmin), s1 below 0, s2 above 1.

    Returns t (unclamped).
    """
    o = Ops(d)
    _need("hfA_Lerp", {"s1": s1, "s2": s2}, len(s))
    t = o.div(o.sub(f, fmin), o.sub(fmax, fmin))
    below, above = o.lt(t, o.c(0.0)), o.gt(t, o.c(1.0))
    for i in range(len(s)):
        mix = o.add(o.mul(o.sub(o.c(1.0), t), s1[i]), o.mul(t, s2[i]))
        s[i] = o.sel(below, s1[i], o.sel(above, s2[i], mix))
    return t


def hfa_cerp(d: Any, s: list[V], s1: list[V], s2: list[V], f: V, fmin: V, fmax: V) -> V:
    """As :func:`hfa_lerp`: the reference registers ``hfA_Cerp`` with ``hfA_Lerp``'s code.

    (Its own cubic version, never called, would use ``3t^2 - 2t^3``.)
    """
    return hfa_lerp(d, s, s1, s2, f, fmin, fmax)


def _table(d: Any, name: str, t: V, out: list[V], cmap: list[V], entry: list[V],
           smooth: bool) -> V:
    o = Ops(d)
    n, dim = len(entry), len(out)
    if len(cmap) < dim * n:
        raise Degenerate(f"{name}: the attribute array needs {dim} items per entry "
                          f"({dim * n}, has {len(cmap)})")
    # Below the first entry the loop does not run and the last set is what stays.
    ran = o.sub(o.c(1.0), o.lt(t, entry[0]))
    res = [cmap[dim * (n - 1) + j] for j in range(dim)]
    for i in range(n - 2, -1, -1):  # the first interval holding t wins
        hit = o.mul(ran, d.bin(BinOp.GE, t, entry[i]), o.lt(t, entry[i + 1]))
        if smooth:
            lam = o.div(o.sub(t, entry[i]), o.sub(entry[i + 1], entry[i]))
        for j in range(dim):
            a = cmap[dim * i + j]
            if smooth:
                a = o.add(o.mul(o.sub(o.c(1.0), lam), a), o.mul(lam, cmap[dim * (i + 1) + j]))
            res[j] = o.sel(hit, a, res[j])
    out[:dim] = res
    return o.c(1.0)


def hfa_lookuptable(d: Any, t: V, out: list[V], cmap: list[V], entry: list[V]) -> V:
    """``out`` = set i of ``cmap`` (``len(out)`` items each) for ``entry[i] <= t < entry[i+1]``."""
    return _table(d, "hfA_LookUpTable", t, out, cmap, entry, smooth=False)


def hfa_smoothlookuptable(d: Any, t: V, out: list[V], cmap: list[V], entry: list[V]) -> V:
    """As :func:`hfa_lookuptable`, interpolating linearly between set i and set i + 1."""
    return _table(d, "hfA_SmoothLookUpTable", t, out, cmap, entry, smooth=True)


_CR = ((-0.5, 1.5, -1.5, 0.5), (1.0, -2.5, 2.0, -0.5), (-0.5, 0.0, 0.5, 0.0),
       (0.0, 1.0, 0.0, 0.0))
"""Catmull-Rom basis, rows for the t^3, t^2, t and constant coefficients."""


def _catmull_rom(o: Ops, k: list[V], t: V) -> V:
    c3, c2, c1, c0 = (o.add(*(o.mul(o.c(w), v) for w, v in zip(row, k, strict=True)))
                      for row in _CR)
    return o.add(o.mul(o.add(o.mul(o.add(o.mul(c3, t), c2), t), c1), t), c0)


def hfa_spline(d: Any, s: list[V], knot: list[V], x: V, xmin: V, xmax: V) -> V:
    """Catmull-Rom spline through the sets of ``knot`` (``len(s)`` items each) into ``s``.

    ``u = (x - xmin) / (xmax - xmin)``: the first set below 0, the last above 1,
    else ``nspans = sets - 3`` spans over [0, 1].
    """
    o = Ops(d)
    dim = len(s)
    size = len(knot) // dim
    if size < 4:
        raise Degenerate(f"hfA_Spline needs at least 4 knots of {dim} items "
                          f"(has {len(knot)} items)")
    nspans = size - 3
    u = o.div(o.sub(x, xmin), o.sub(xmax, xmin))
    xs = o.mul(u, o.c(float(nspans)))
    span = ops.trunc(d, xs)
    top = nspans - 3 if nspans >= 3 else nspans - 1  # where the reference goes at u = 1
    below, above = o.lt(u, o.c(0.0)), o.gt(u, o.c(1.0))
    def at(k: int, i: int) -> V:
        pts = [knot[(k + m) * dim + i] for m in range(4)]
        return _catmull_rom(o, pts, o.sub(xs, o.c(float(k))))

    for i in range(dim):
        val = at(top, i)
        for k in range(nspans - 1, -1, -1):
            val = o.sel(d.bin(BinOp.EQ, span, o.c(float(k))), at(k, i), val)
        s[i] = o.sel(below, knot[i], o.sel(above, knot[(size - 1) * dim + i], val))
    return o.c(1.0)


def _min(o: Ops, a: V, b: V) -> V:
    return o.sel(o.lt(a, b), a, b)


def _max(o: Ops, a: V, b: V) -> V:
    return o.sel(o.gt(a, b), a, b)


def hfa_rgbtohsv(d: Any, rgb: list[V], hsv: list[V]) -> V:
    """``hsv`` = (hue in degrees, saturation, value) of ``rgb``; hue in (-60, 300]."""
    o = Ops(d)
    _need("hfA_RGBToHSV", {"rgb": rgb, "hsv": hsv}, 3)
    r, g, b = rgb[0], rgb[1], rgb[2]
    lo, hi = _min(o, r, _min(o, g, b)), _max(o, r, _max(o, g, b))
    delta = o.sub(hi, lo)
    zero = o.c(0.0)
    sat = o.sel(o.gt(hi, zero), o.div(delta, hi), zero)
    eq = lambda a, c: d.bin(BinOp.EQ, a, c)  # noqa: E731  (exact, as C's ==)
    ne = lambda a, c: d.bin(BinOp.NE, a, c)  # noqa: E731
    h = zero
    h = o.sel(o.mul(eq(hi, r), ne(hi, g)), o.add(h, o.div(o.sub(g, b), delta)), h)
    h = o.sel(o.mul(eq(hi, g), ne(hi, b)),
              o.add(h, o.add(o.c(2.0), o.div(o.sub(b, r), delta))), h)
    h = o.sel(o.mul(eq(hi, b), ne(hi, r)),
              o.add(h, o.add(o.c(4.0), o.div(o.sub(r, g), delta))), h)
    h = o.sel(o.gt(delta, zero), o.mul(h, o.c(60.0)), zero)
    hsv[0], hsv[1], hsv[2] = h, sat, hi
    return o.c(1.0)


_TURNS = 4


def _wrap_hue(o: Ops, h: V) -> V:
    """Into [0, 360] by repeated +-360, as the reference's two while loops."""
    d = o.d
    lim = 360.0 * _TURNS
    for sign in (1.0, -1.0):  # below 0 first, then above 360
        edge = 0.0 if sign > 0 else 360.0
        # Far hues: one jump to within _TURNS turns, then the exact steps.
        far = d.bin(BinOp.MAX, o.c(0.0), o.un(UnOp.CEIL, o.div(
            o.sub(o.c(-lim), h) if sign > 0 else o.sub(h, o.c(lim + 360.0)), o.c(360.0))))
        h = o.add(h, o.mul(o.c(360.0 * sign), far))
        for _ in range(_TURNS + 1):
            out = o.lt(h, o.c(edge)) if sign > 0 else o.gt(h, o.c(edge))
            h = o.sel(out, o.add(h, o.c(360.0 * sign)), h)
    return h


def hfa_hsvtorgb(d: Any, hsv: list[V], rgb: list[V]) -> V:
    """``rgb`` of (hue in degrees, saturation, value) ``hsv``: Bourke's hexcone."""
    o = Ops(d)
    _need("hfA_HSVToRGB", {"hsv": hsv, "rgb": rgb}, 3)
    h, s, v = _wrap_hue(o, hsv[0]), hsv[1], hsv[2]
    c = lambda k: o.c(float(k))  # noqa: E731
    sixty = c(60)
    first, second = o.lt(h, c(120)), o.lt(h, c(240))
    r = o.sel(first, o.div(o.sub(c(120), h), sixty),
              o.sel(second, c(0), o.div(o.sub(h, c(240)), sixty)))
    g = o.sel(first, o.div(h, sixty), o.sel(second, o.div(o.sub(c(240), h), sixty), c(0)))
    b = o.sel(first, c(0), o.sel(second, o.div(o.sub(h, c(120)), sixty),
                                 o.div(o.sub(c(360), h), sixty)))
    one = c(1)
    for i, ch in enumerate((r, g, b)):
        ch = o.sel(o.lt(ch, one), ch, one)
        rgb[i] = o.mul(o.add(o.sub(one, s), o.mul(s, ch)), v)
    return o.c(1.0)


COLOUR = {
    "hfa_setcolor": hfa_setcolor,
    "hfa_setattributes": hfa_setattributes,
    "hfa_union": hfa_union,
    "hfa_lerp": hfa_lerp,
    "hfa_cerp": hfa_cerp,
    "hfa_lookuptable": hfa_lookuptable,
    "hfa_smoothlookuptable": hfa_smoothlookuptable,
    "hfa_spline": hfa_spline,
    "hfa_rgbtohsv": hfa_rgbtohsv,
    "hfa_hsvtorgb": hfa_hsvtorgb,
}
