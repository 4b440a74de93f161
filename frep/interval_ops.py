"""Interval arithmetic for the interval evaluator: each op's bounds over arrays of boxes.

Every kernel takes and returns ``(lo, hi)`` arrays, with a ``maybe_nan`` flag array
(None when no point can be NaN) where the op can fail.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from frep.ratios import FORM_SLACK, RATIO_SLACK, TINY_QUOTIENT, TINY_REST, TINY_ROOT

Arr = np.ndarray
#: ``(lo, hi, maybe_nan)``; ``maybe_nan`` is None when no point can be NaN.
Interval = tuple[Arr, Arr, "Arr | None"]

INF = np.inf
_PI = math.pi
_TWO_PI = 2 * math.pi
# Absolute slack per unit of operand magnitude for formulas evaluated with
# several roundings (R-functions): covers the dense evaluator's own rounding.
_REL = 8 * np.finfo(np.float64).eps


def _widen(lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    # libm functions are faithfully but not monotonically rounded: one ulp out.
    return np.nextafter(lo, -INF), np.nextafter(hi, INF)


def any_nan(*flags: Arr | None) -> Arr | None:
    """Union of the "may be NaN" flags given (None where none can be)."""
    out = None
    for f in flags:
        if f is not None:
            out = f if out is None else (out | f)
    return out


def is_unbounded(lo: Arr, hi: Arr) -> Arr:
    """Where the interval ``[lo, hi]`` reaches an infinity."""
    return ~(np.isfinite(lo) & np.isfinite(hi))


def either_flag(a: Arr | None, b: Arr | None) -> Arr | None:
    """Elementwise ``a | b`` of two optional flag arrays."""
    if b is None:
        return a
    return b if a is None else (a | b)


# ---- unary operations: (lo, hi) -> (lo, hi, new nan condition or None) ----

def _neg(lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr | None]:
    return -hi, -lo, None


def _abs(lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr | None]:
    out_lo = np.where(lo >= 0, lo, np.where(hi <= 0, -hi, 0.0))
    return out_lo, np.maximum(np.abs(lo), np.abs(hi)), None


def _square(lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr | None]:
    l2, h2 = lo * lo, hi * hi
    out_lo = np.where(lo >= 0, l2, np.where(hi <= 0, h2, 0.0))
    return out_lo, np.maximum(l2, h2), None


def _sqrt(lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr | None]:
    a, b = _widen(np.sqrt(np.maximum(lo, 0.0)), np.sqrt(np.maximum(hi, 0.0)))
    return np.maximum(a, 0.0), b, lo < 0


def _periodic(lo: Arr, hi: Arr, phase: float) -> tuple[Arr, Arr, Arr | None]:
    """Bounds of cos(t - phase): maxima at phase + 2k pi, minima at phase + pi + 2k pi."""
    f = np.cos if phase == 0.0 else np.sin
    a, b = f(lo), f(hi)
    out_lo, out_hi = _widen(np.minimum(a, b), np.maximum(a, b))
    k_max = np.ceil((lo - phase) / _TWO_PI)
    has_max = phase + k_max * _TWO_PI <= hi
    k_min = np.ceil((lo - phase - _PI) / _TWO_PI)
    has_min = phase + _PI + k_min * _TWO_PI <= hi
    wide = (hi - lo >= _TWO_PI) | is_unbounded(lo, hi)
    out_hi = np.where(has_max | wide, 1.0, np.minimum(out_hi, 1.0))
    out_lo = np.where(has_min | wide, -1.0, np.maximum(out_lo, -1.0))
    return out_lo, out_hi, is_unbounded(lo, hi)


def _cos(lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr | None]:
    return _periodic(lo, hi, 0.0)


def _sin(lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr | None]:
    # sin(t) = cos(t - pi/2): maxima at pi/2 + 2k pi; endpoints use sin itself.
    return _periodic(lo, hi, _PI / 2)


def _tan(lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr | None]:
    a, b = _widen(np.tan(lo), np.tan(hi))
    k = np.ceil((lo - _PI / 2) / _PI)
    # A pole inside, or rounding that makes the endpoints disagree: unbounded.
    pole = (_PI / 2 + k * _PI <= hi) | (hi - lo >= _PI) | (a > b) | is_unbounded(lo, hi)
    return np.where(pole, -INF, a), np.where(pole, INF, b), is_unbounded(lo, hi)


def _monotone(fn: Callable[[Arr], Arr], dom_lo: float = -INF,
              dom_hi: float = INF, decreasing: bool = False,
              exact: bool = False) -> Callable[[Arr, Arr], tuple[Arr, Arr, Arr | None]]:
    """A monotone function on [dom_lo, dom_hi]; NaN possible outside the domain."""

    def op(lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr | None]:
        a = fn(np.clip(lo, dom_lo, dom_hi))
        b = fn(np.clip(hi, dom_lo, dom_hi))
        if decreasing:
            a, b = b, a
        if not exact:
            a, b = _widen(a, b)
        nan = None
        if dom_lo > -INF or dom_hi < INF:
            nan = (lo < dom_lo) | (hi > dom_hi)
        return a, b, nan

    return op


UNARY_BOUNDS: dict[str, Callable[[Arr, Arr], tuple[Arr, Arr, Arr | None]]] = {
    "neg": _neg,
    "abs": _abs,
    "square": _square,
    "sqrt": _sqrt,
    "sin": _sin,
    "cos": _cos,
    "tan": _tan,
    "asin": _monotone(np.arcsin, -1.0, 1.0),
    "acos": _monotone(np.arccos, -1.0, 1.0, decreasing=True),
    "atan": _monotone(np.arctan),
    "exp": _monotone(np.exp),
    "log": _monotone(np.log, 0.0),
    "floor": _monotone(np.floor, exact=True),
    "ceil": _monotone(np.ceil, exact=True),
    "sign": _monotone(np.sign, exact=True),
    "copy": lambda lo, hi: (lo, hi, None),
}


# ---- binary operations ----

def interval_mul(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> tuple[Arr, Arr]:
    """Bounds of ``a * b`` over intervals ``a = [al, ah]`` and ``b = [bl, bh]``."""
    if np.ndim(bl) == 0 and bl == bh:  # times a constant: most products in models
        return (al * bl, ah * bl) if bl >= 0 else (ah * bl, al * bl)
    if np.ndim(al) == 0 and al == ah:
        return (bl * al, bh * al) if al >= 0 else (bh * al, bl * al)
    p1, p2, p3, p4 = al * bl, al * bh, ah * bl, ah * bh
    return (np.minimum(np.minimum(p1, p2), np.minimum(p3, p4)),
            np.maximum(np.maximum(p1, p2), np.maximum(p3, p4)))


def interval_div(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> tuple[Arr, Arr, Arr | None]:
    """Bounds of ``a / b`` and where they may be NaN (``b`` straddling zero)."""
    if np.ndim(bl) == 0 and bl == bh and bl != 0:
        return ((al / bl, ah / bl) if bl > 0 else (ah / bl, al / bl)) + (None,)
    zero = (bl <= 0) & (bh >= 0)
    q1, q2, q3, q4 = al / bl, al / bh, ah / bl, ah / bh
    lo = np.minimum(np.minimum(q1, q2), np.minimum(q3, q4))
    hi = np.maximum(np.maximum(q1, q2), np.maximum(q3, q4))
    nan = zero & (al <= 0) & (ah >= 0)
    return np.where(zero, -INF, lo), np.where(zero, INF, hi), nan


def _ndiv_form(a: Arr, t: Arr, scale: float) -> Arr:
    """``a / sqrt((a / scale)^2 + t)`` as the point evaluator computes it; ``+-scale`` at
    infinite ``a``, 0 at ``a = 0``."""
    v = a / np.sqrt(np.square(a / scale) + t)
    return np.where(np.isnan(v), np.where(a == 0, 0.0, np.sign(a) * scale), v)


def interval_ndiv(al: Arr, ah: Arr, dl: Arr, dh: Arr, tl: Arr, th: Arr,
                  value: float) -> tuple[Arr, Arr, Arr]:
    """Bounds of ``a / d``, ``d = sqrt((a / L)^2 + t)`` with ``t >= 0`` (:mod:`frep.ratios`).

    ``value`` is ``L`` when ``t`` is known (its interval ``[tl, th]``), ``-L`` when
    not. Pointwise the quotient has the sign of ``a``, is at least ``|a| / d`` and
    at most ``L`` in size (evaluators make it NaN beyond: only underflow gets
    there), increases with ``a`` and shrinks with ``t``; NaN only where ``a`` is
    NaN or infinite, ``a = d = 0``, or ``a`` and ``d`` are tiny.
    """
    scale = abs(value)
    away = (al >= scale * TINY_QUOTIENT) | (ah <= -scale * TINY_QUOTIENT)
    cap = scale * RATIO_SLACK
    # The largest magnitudes are a / dl (a / 0 is +-inf); for a of one sign the
    # smallest is a / dh (a / inf is 0). inf / inf and 0 / 0 are read as the bound.
    ql, qh = np.where(al == 0, 0.0, al / dl), np.where(ah == 0, 0.0, ah / dl)
    pl, ph = al / dh, ah / dh
    lo = np.where(al > 0, np.minimum(np.where(np.isnan(pl), 0.0, pl), cap),
                  np.maximum(np.where(np.isnan(ql), -INF, ql), -cap))
    hi = np.where(ah < 0, np.maximum(np.where(np.isnan(ph), 0.0, ph), -cap),
                  np.minimum(np.where(np.isnan(qh), INF, qh), cap))
    if value > 0:
        tl0 = np.maximum(tl, 0.0)
        exact = ((tl0 >= TINY_REST) | away) & ~np.isnan(tl) & ~np.isnan(th)
        f_lo = _ndiv_form(al, np.where(al > 0, th, tl0), scale)
        f_hi = _ndiv_form(ah, np.where(ah > 0, tl0, th), scale)
        lo = np.where(exact, np.maximum(lo, f_lo - np.abs(f_lo) * FORM_SLACK), lo)
        hi = np.where(exact, np.minimum(hi, f_hi + np.abs(f_hi) * FORM_SLACK), hi)
    nan = (((dl <= 0) & (al <= 0) & (ah >= 0)) | is_unbounded(al, ah)
           | ~((dl >= TINY_ROOT) | away))
    return lo, hi, nan


def _int_pow(lo: Arr, hi: Arr, n: int) -> tuple[Arr, Arr, Arr | None]:
    if n == 0:
        one = np.ones_like(lo + hi)
        return one, one, None
    a, b = np.power(lo, float(n)), np.power(hi, float(n))
    out_lo, out_hi = _widen(np.minimum(a, b), np.maximum(a, b))
    spans = (lo <= 0) & (hi >= 0)
    if n > 0:
        if n % 2 == 0:
            out_lo = np.where(spans, 0.0, out_lo)
        return out_lo, out_hi, None
    return np.where(spans, -INF, out_lo), np.where(spans, INF, out_hi), None


def interval_pow(al: Arr, ah: Arr, bl: Arr, bh: Arr,
         exponent: float | None) -> tuple[Arr, Arr, Arr | None]:
    """Bounds of ``a ** b`` and where they may be NaN."""
    if exponent is not None and float(exponent).is_integer() and abs(exponent) < 2**31:
        return _int_pow(al, ah, int(exponent))
    if exponent is not None:
        a = np.power(np.maximum(al, 0.0), exponent)
        b = np.power(np.maximum(ah, 0.0), exponent)
        lo, hi = _widen(np.minimum(a, b), np.maximum(a, b))
        return np.maximum(lo, 0.0), hi, al < 0
    # Variable exponent: a^b = exp(b log a) where a > 0; otherwise unknown.
    pos = al > 0
    ll, lh, _ = UNARY_BOUNDS["log"](np.where(pos, al, 1.0), np.where(pos, ah, 1.0))
    ml, mh = interval_mul(ll, lh, bl, bh)
    el, eh, _ = UNARY_BOUNDS["exp"](ml, mh)
    # Rounding of b log a is relative to its size; power rounds once.
    el = el * (1 - _REL * (1 + np.abs(ml)))
    eh = eh * (1 + _REL * (1 + np.abs(mh)))
    return np.where(pos, el, -INF), np.where(pos, eh, INF), ~pos


def interval_mod(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> tuple[Arr, Arr, Arr | None]:
    """np.fmod: the sign of the dividend, magnitude below |divisor| and |dividend|."""
    m = np.maximum(np.abs(bl), np.abs(bh))
    lo = np.where(al >= 0, 0.0, np.maximum(al, -m))
    hi = np.where(ah <= 0, 0.0, np.minimum(ah, m))
    # One period and a fixed divisor: fmod is a plain shift there.
    fixed = bl == bh
    with np.errstate(all="ignore"):
        kl, kh = np.trunc(al / bl), np.trunc(ah / bl)
    same = fixed & (kl == kh) & np.isfinite(kl)
    # x - k b rounds at the scale of x, not of the (small) result.
    slack = _REL * (np.maximum(np.abs(al), np.abs(ah)) + np.abs(kl * bl))
    sl, sh = al - kl * bl - slack, ah - kl * bl + slack
    lo = np.where(same, np.maximum(sl, lo), lo)
    hi = np.where(same, np.minimum(sh, hi), hi)
    nan = ((bl <= 0) & (bh >= 0)) | is_unbounded(al, ah)
    return lo, hi, nan


def interval_atan2(yl: Arr, yh: Arr, xl: Arr, xh: Arr) -> tuple[Arr, Arr, Arr | None]:
    """np.arctan2(y, x): continuous on a box missing the cut {x <= 0, y = 0}."""
    c = [np.arctan2(y, x) for y in (yl, yh) for x in (xl, xh)]
    lo = np.minimum(np.minimum(c[0], c[1]), np.minimum(c[2], c[3]))
    hi = np.maximum(np.maximum(c[0], c[1]), np.maximum(c[2], c[3]))
    lo, hi = _widen(lo, hi)
    cut = (xl <= 0) & (yl <= 0) & (yh >= 0)
    lo = np.where(cut, -_PI, np.maximum(lo, -_PI))
    hi = np.where(cut, _PI, np.minimum(hi, _PI))
    return lo, hi, None


def interval_compare(op: str, al: Arr, ah: Arr, bl: Arr, bh: Arr) -> tuple[Arr, Arr]:
    """Bounds (0 or 1) of the comparison ``a op b``."""
    if op == "lt":
        yes, no = ah < bl, al >= bh
    elif op == "le":
        yes, no = ah <= bl, al > bh
    elif op == "gt":
        yes, no = al > bh, ah <= bl
    elif op == "ge":
        yes, no = al >= bh, ah < bl
    else:
        point = (al == ah) & (bl == bh) & (al == bl)
        apart = (ah < bl) | (bh < al)
        yes, no = (point, apart) if op == "eq" else (apart, point)
    return np.where(yes, 1.0, 0.0), np.where(no, 0.0, 1.0)


def interval_r_func(union: bool, alpha: float, al: Arr, ah: Arr, bl: Arr,
            bh: Arr) -> tuple[Arr, Arr]:
    """R-functions are increasing in each argument: [R(lo1, lo2), R(hi1, hi2)]."""
    if alpha == 1.0:
        return (np.maximum(al, bl), np.maximum(ah, bh)) if union else \
            (np.minimum(al, bl), np.minimum(ah, bh))
    s = 1.0 if union else -1.0

    def r(a: Arr, b: Arr) -> Arr:
        if alpha == 0.0:
            return a + b + s * np.sqrt(a * a + b * b)
        q = np.maximum(a * a + b * b - 2 * alpha * a * b, 0.0)
        return (a + b + s * np.sqrt(q)) / (1 + alpha)

    lo, hi = r(al, bl), r(ah, bh)
    slack_lo = _REL * (np.abs(al) + np.abs(bl))
    slack_hi = _REL * (np.abs(ah) + np.abs(bh))
    # Rounding slack on finite bounds only: an overflowed bound stays infinite, not NaN.
    return (np.where(np.isfinite(lo), lo - slack_lo, lo),
            np.where(np.isfinite(hi), hi + slack_hi, hi))


# Ops whose result stays finite on finite arguments (float overflow aside), and
# ops whose result is finite whatever the arguments.
