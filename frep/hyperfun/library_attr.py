"""HyperFun's attribute toolbox functions that return values (Ebert's shading toolbox).

These are used in expressions like any function, so they are modelled exactly,
argument-order quirks included. This module also registers the colour functions
that write arrays (:mod:`frep.hyperfun.library_colour`) and the procedural
textures (:mod:`frep.hyperfun.library_noise`).
"""

from __future__ import annotations

from typing import Any

from frep.expr import BinOp
from frep.hyperfun import ops
from frep.hyperfun.catalog import ATTRIBUTES, VALUE_ATTRIBUTES
from frep.hyperfun.library import LIBRARY_IMPL, Ops
from frep.hyperfun.library_colour import COLOUR
from frep.hyperfun.library_noise import TEXTURES

__all__ = ["MODELLED"]

V = Any


def hfa_clamp(d: Any, f: V, a: V, b: V) -> V:
    """``f`` clamped to ``[a, b]`` (``a`` tested first)."""
    o = Ops(d)
    return o.sel(o.lt(f, a), a, o.sel(o.gt(f, b), b, f))


def hfa_pulse(d: Any, f: V, a: V, b: V) -> V:
    """1 where ``b <= f <= a``, else 0.

    The reference reads its two bounds in the opposite order to its documentation
    (``step(f, a) - step(b, f)``), so the pulse is 1 between the *second* and the
    *first* bound; reproduced as it behaves.
    """
    o = Ops(d)
    outside = d.bin(BinOp.MAX, o.lt(f, b), o.gt(f, a))
    return o.sub(o.c(1.0), outside)


def hfa_step(d: Any, f: V, a: V) -> V:
    """0 where ``f < a``, else 1."""
    o = Ops(d)
    return o.sub(o.c(1.0), o.lt(f, a))


def hfa_smoothstep(d: Any, f: V, a: V, b: V) -> V:
    """0 below ``a``, 1 above ``b``, the cubic ``t^2 (3 - 2t)`` between."""
    o = Ops(d)
    t = o.div(o.sub(f, a), o.sub(b, a))
    cubic = o.mul(t, t, o.sub(o.c(3.0), o.mul(o.c(2.0), t)))
    return o.sel(o.gt(f, b), o.c(1.0), o.sel(o.lt(f, a), o.c(0.0), cubic))


def hfa_modulo(d: Any, a: V, b: V) -> V:
    """``a`` modulo ``b``: ``a - trunc(a / b) * b``, plus ``b`` when negative."""
    o = Ops(d)
    r = o.sub(a, o.mul(ops.trunc(d, o.div(a, b)), b))
    return o.sel(o.lt(r, o.c(0.0)), o.add(r, b), r)


def hfa_floor(d: Any, a: V) -> V:
    """The integer part of ``a``, toward zero (a C ``(int)`` cast, not ``floor``)."""
    return ops.trunc(d, a)


MODELLED = {
    "hfa_clamp": hfa_clamp,
    "hfa_pulse": hfa_pulse,
    "hfa_step": hfa_step,
    "hfa_smoothstep": hfa_smoothstep,
    "hfa_modulo": hfa_modulo,
    "hfa_floor": hfa_floor,
}
assert set(MODELLED) == VALUE_ATTRIBUTES
assert set(MODELLED) | set(COLOUR) | set(TEXTURES) == ATTRIBUTES
LIBRARY_IMPL.update(MODELLED)
LIBRARY_IMPL.update(COLOUR)
LIBRARY_IMPL.update(TEXTURES)
