"""Compiled interval interpreter: the rules of frep.eval_interval over blocks of boxes (numba)."""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from frep.jit import cachedir  # noqa: F401  (before any @njit: where numba caches)
from frep.jit.dense import fmax, fmin
from frep.jit.opcodes import (
    ABS,
    ACOS,
    ADD,
    ADDC,
    ASIN,
    ATAN,
    ATAN2,
    CEIL,
    COPY,
    COS,
    DIV,
    DIVC,
    EQ,
    EXP,
    FLOOR,
    GE,
    GT,
    KEEP_A,
    KEEP_B,
    LE,
    LOG,
    LT,
    MAX,
    MIN,
    MOD,
    MUL,
    MULC,
    NDIV,
    NE,
    NEG,
    POW,
    POWC,
    R_INTER,
    R_UNION,
    RDIVC,
    RSUBC,
    SELECT,
    SIGN,
    SIGN_A,
    SIGN_B,
    SIGN_REL,
    SIN,
    SQRT,
    SQUARE,
    SUB,
    SUBC,
    TAN,
    VAR,
)
from frep.ratios import FORM_SLACK, RATIO_SLACK, TINY_QUOTIENT, TINY_REST, TINY_ROOT

__all__ = ["next_down", "next_up", "run_interval", "run_interval_into"]

#: Boxes per block (three rows per register: lo, hi, may-be-NaN).
BLK = 256

_INF = np.inf
_PI = math.pi
_TWO_PI = 2 * math.pi
_HALF_PI = math.pi / 2
_REL = 8 * np.finfo(np.float64).eps


@njit(cache=True, inline="always")
def _unb(lo: float, hi: float) -> bool:
    return not (math.isfinite(lo) & math.isfinite(hi))


@intrinsic
def _bits(typingctx, v):
    """The IEEE 754 bits of a float64 as an int64 (no conversion)."""
    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, b):
    """The float64 whose IEEE 754 bits are the int64 ``b``."""
    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


# np.nextafter toward -inf and +inf, bit for bit, without its call into libm: sqrt rounds
# outward with it on every box, and the call cost about a tenth of prospero.vm's bounds.
@njit(cache=True, inline="always")
def _down(v: float) -> float:
    if v != v or v == -_INF:
        return v
    if v == 0.0:
        return -5e-324
    b = _bits(v)
    return _from_bits(b - 1 if v > 0 else b + 1)


@njit(cache=True, inline="always")
def _up(v: float) -> float:
    if v != v or v == _INF:
        return v
    if v == 0.0:
        return 5e-324
    b = _bits(v)
    return _from_bits(b + 1 if v > 0 else b - 1)


@njit(cache=True, inline="always")
def _clip(v: float, lo: float, hi: float) -> float:
    return fmin(fmax(v, lo), hi)


@njit(cache=True, inline="always")
def _unary_fn(op: int, v: float) -> float:
    if op == ASIN:
        return math.asin(v)
    if op == ACOS:
        return math.acos(v)
    if op == ATAN:
        return math.atan(v)
    if op == EXP:
        return math.exp(v)
    if op == LOG:
        return math.log(v)
    if op == FLOOR:
        return np.floor(v)
    if op == CEIL:
        return np.ceil(v)
    return np.sign(v)


@njit(cache=True)
def _monotone(op: int, lo: float, hi: float) -> tuple[float, float, bool]:
    """asin, acos, atan, exp, log, floor, ceil, sign: monotone on their domain."""
    dlo, dhi = -_INF, _INF
    if op == ASIN or op == ACOS:
        dlo, dhi = -1.0, 1.0
    elif op == LOG:
        dlo = 0.0
    a = _unary_fn(op, _clip(lo, dlo, dhi))
    b = _unary_fn(op, _clip(hi, dlo, dhi))
    if op == ACOS:
        a, b = b, a
    if op != FLOOR and op != CEIL and op != SIGN:
        a, b = _down(a), _up(b)
    return a, b, (lo < dlo) or (hi > dhi)


@njit(cache=True)
def _periodic(lo: float, hi: float, phase: float) -> tuple[float, float, bool]:
    """cos(t - phase): maxima at phase + 2k pi, minima at phase + pi + 2k pi."""
    if phase == 0.0:
        a, b = math.cos(lo), math.cos(hi)
    else:
        a, b = math.sin(lo), math.sin(hi)
    out_lo, out_hi = _down(fmin(a, b)), _up(fmax(a, b))
    k_max = np.ceil((lo - phase) / _TWO_PI)
    has_max = phase + k_max * _TWO_PI <= hi
    k_min = np.ceil((lo - phase - _PI) / _TWO_PI)
    has_min = phase + _PI + k_min * _TWO_PI <= hi
    unb = _unb(lo, hi)
    wide = (hi - lo >= _TWO_PI) or unb
    out_hi = 1.0 if (has_max or wide) else fmin(out_hi, 1.0)
    out_lo = -1.0 if (has_min or wide) else fmax(out_lo, -1.0)
    return out_lo, out_hi, unb


@njit(cache=True)
def _tan(lo: float, hi: float) -> tuple[float, float, bool]:
    a, b = _down(math.tan(lo)), _up(math.tan(hi))
    k = np.ceil((lo - _HALF_PI) / _PI)
    unb = _unb(lo, hi)
    if (_HALF_PI + k * _PI <= hi) or (hi - lo >= _PI) or (a > b) or unb:
        return -_INF, _INF, unb
    return a, b, unb


@njit(cache=True, inline="always")
def _mul(al: float, ah: float, bl: float, bh: float) -> tuple[float, float]:
    if bl == bh:
        return (al * bl, ah * bl) if bl >= 0 else (ah * bl, al * bl)
    if al == ah:
        return (bl * al, bh * al) if al >= 0 else (bh * al, bl * al)
    p1, p2, p3, p4 = al * bl, al * bh, ah * bl, ah * bh
    return fmin(fmin(p1, p2), fmin(p3, p4)), fmax(fmax(p1, p2), fmax(p3, p4))


@njit(cache=True)
def _div(al: float, ah: float, bl: float, bh: float) -> tuple[float, float, bool]:
    if bl == bh and bl != 0:
        if bl > 0:
            return al / bl, ah / bl, False
        return ah / bl, al / bl, False
    if bl <= 0 and bh >= 0:
        return -_INF, _INF, al <= 0 and ah >= 0
    q1, q2, q3, q4 = al / bl, al / bh, ah / bl, ah / bh
    return fmin(fmin(q1, q2), fmin(q3, q4)), fmax(fmax(q1, q2), fmax(q3, q4)), False


# As frep.interval_ops.interval_ndiv (see there).


@njit(cache=True, inline="always")
def _ndiv_form(a: float, t: float, scale: float) -> float:
    v = a / math.sqrt((a / scale) * (a / scale) + t)
    if math.isnan(v):
        return 0.0 if a == 0 else math.copysign(scale, a)
    return v


@njit(cache=True)
def _ndiv(al: float, ah: float, dl: float, dh: float, tl: float, th: float,
          value: float) -> tuple[float, float, bool]:
    """Bounds of ``a / d``, ``d = sqrt((a / L)^2 + t)``, ``t >= 0``: sign of a, |.| <= L."""
    scale = abs(value)
    away = al >= scale * TINY_QUOTIENT or ah <= -scale * TINY_QUOTIENT
    cap = scale * RATIO_SLACK
    if al > 0:
        q = al / dh
        lo = min(0.0 if math.isnan(q) else q, cap)
    else:
        q = 0.0 if al == 0 else al / dl
        lo = max(-_INF if math.isnan(q) else q, -cap)
    if ah < 0:
        q = ah / dh
        hi = max(0.0 if math.isnan(q) else q, -cap)
    else:
        q = 0.0 if ah == 0 else ah / dl
        hi = min(_INF if math.isnan(q) else q, cap)
    if value > 0 and not (math.isnan(tl) or math.isnan(th)):
        tl0 = max(tl, 0.0)
        if tl0 >= TINY_REST or away:
            f = _ndiv_form(al, th if al > 0 else tl0, scale)
            lo = max(lo, f - abs(f) * FORM_SLACK)
            f = _ndiv_form(ah, tl0 if ah > 0 else th, scale)
            hi = min(hi, f + abs(f) * FORM_SLACK)
    nan = (dl <= 0 and al <= 0 and ah >= 0) or not (math.isfinite(al) and math.isfinite(ah)) \
        or not (dl >= TINY_ROOT or away)
    return lo, hi, nan


@njit(cache=True)
def _powc(lo: float, hi: float, e: float) -> tuple[float, float, bool]:
    if e == np.floor(e) and abs(e) < 2.0 ** 31:
        if e == 0.0:
            return 1.0, 1.0, False
        a, b = np.power(lo, e), np.power(hi, e)
        out_lo, out_hi = _down(fmin(a, b)), _up(fmax(a, b))
        spans = lo <= 0 and hi >= 0
        if e > 0:
            if spans and np.fmod(e, 2.0) == 0.0:
                out_lo = 0.0
            return out_lo, out_hi, False
        if spans:
            return -_INF, _INF, False
        return out_lo, out_hi, False
    a, b = np.power(fmax(lo, 0.0), e), np.power(fmax(hi, 0.0), e)
    out_lo, out_hi = _down(fmin(a, b)), _up(fmax(a, b))
    return fmax(out_lo, 0.0), out_hi, lo < 0


@njit(cache=True)
def _pow(al: float, ah: float, bl: float, bh: float) -> tuple[float, float, bool]:
    # Variable exponent: a^b = exp(b log a) where a > 0; otherwise unknown.
    if not al > 0:
        return -_INF, _INF, True
    ll, lh, _ = _monotone(LOG, al, ah)
    ml, mh = _mul(ll, lh, bl, bh)
    el, eh, _ = _monotone(EXP, ml, mh)
    return el * (1 - _REL * (1 + abs(ml))), eh * (1 + _REL * (1 + abs(mh))), False


@njit(cache=True)
def _mod(al: float, ah: float, bl: float, bh: float) -> tuple[float, float, bool]:
    m = fmax(abs(bl), abs(bh))
    lo = 0.0 if al >= 0 else fmax(al, -m)
    hi = 0.0 if ah <= 0 else fmin(ah, m)
    if bl == bh:
        kl, kh = np.trunc(al / bl), np.trunc(ah / bl)
        if kl == kh and math.isfinite(kl):
            slack = _REL * (fmax(abs(al), abs(ah)) + abs(kl * bl))
            lo = fmax(al - kl * bl - slack, lo)
            hi = fmin(ah - kl * bl + slack, hi)
    return lo, hi, (bl <= 0 and bh >= 0) or _unb(al, ah)


@njit(cache=True)
def _atan2(yl: float, yh: float, xl: float, xh: float) -> tuple[float, float]:
    c0, c1 = math.atan2(yl, xl), math.atan2(yl, xh)
    c2, c3 = math.atan2(yh, xl), math.atan2(yh, xh)
    lo = _down(fmin(fmin(c0, c1), fmin(c2, c3)))
    hi = _up(fmax(fmax(c0, c1), fmax(c2, c3)))
    if xl <= 0 and yl <= 0 and yh >= 0:
        return -_PI, _PI
    return fmax(lo, -_PI), fmin(hi, _PI)


@njit(cache=True, inline="always")
def _r(a: float, b: float, alpha: float, s: float) -> float:
    if alpha == 0.0:
        return a + b + s * math.sqrt(a * a + b * b)
    q = fmax(a * a + b * b - 2.0 * alpha * a * b, 0.0)
    return (a + b + s * math.sqrt(q)) / (1.0 + alpha)


@njit(cache=True)
def _compare(op: int, al: float, ah: float, bl: float, bh: float) -> tuple[float, float]:
    if op == LT:
        yes, no = ah < bl, al >= bh
    elif op == LE:
        yes, no = ah <= bl, al > bh
    elif op == GT:
        yes, no = al > bh, ah <= bl
    elif op == GE:
        yes, no = al >= bh, ah < bl
    else:
        point = al == ah and bl == bh and al == bl
        apart = ah < bl or bh < al
        yes, no = (point, apart) if op == EQ else (apart, point)
    return (1.0 if yes else 0.0), (0.0 if no else 1.0)


@njit(cache=True, inline="always")
def _minmax_choice(is_min: bool, al: float, ah: float, an: bool, bl: float, bh: float,
                   bn: bool) -> int:
    """Which side min (max) equals on the whole box: the other may not be NaN."""
    if is_min:
        if ah < bl and not bn:
            return KEEP_A
        if bh < al and not an:
            return KEEP_B
    else:
        if al > bh and not bn:
            return KEEP_A
        if bl > ah and not an:
            return KEEP_B
    return 0


@njit(cache=True, inline="always")
def _rfunc_choice(union: bool, al: float, ah: float, an: bool, bl: float, bh: float,
                  bn: bool) -> int:
    """Which side decides an R-function's sign on the box: the other is of one strict
    sign (negative for a union, positive for an intersection), finite, never NaN."""
    b_ok = not bn and math.isfinite(bl) and math.isfinite(bh)
    a_ok = not an and math.isfinite(al) and math.isfinite(ah)
    # The dropped side's margin from 0 against the kept side's size (SIGN_REL).
    ma, mb = SIGN_REL * fmax(abs(al), abs(ah)), SIGN_REL * fmax(abs(bl), abs(bh))
    if union:
        if b_ok and bh < -ma:
            return SIGN_A
        if a_ok and ah < -mb:
            return SIGN_B
    else:
        if b_ok and bl > ma:
            return SIGN_A
        if a_ok and al > mb:
            return SIGN_B
    return 0


@njit(cache=True, error_model="numpy", nogil=True)
def run_interval(code: np.ndarray, value: np.ndarray, const_reg: np.ndarray,
                 const_val: np.ndarray, nregs: int, out_reg: int, box: np.ndarray,
                 lo_out: np.ndarray, hi_out: np.ndarray, choice: np.ndarray) -> None:
    """Bounds of the program over boxes ``box[:, k] = (xlo, xhi, ylo, yhi, zlo, zhi)``.

    ``box`` is (6, n); results go to ``lo_out``, ``hi_out`` (n,), with the final
    rule of :func:`frep.eval_interval.evaluate_interval`: where a point may give
    NaN or an infinity, ``lo`` is at most -1. ``choice`` is (k, n) int8 for the
    ``k`` code rows, or (0, 0) to skip: which argument of a min, max, R-function or
    select decides it over each box (the codes of :mod:`frep.simplify`).
    """
    blk = max(1, min(BLK, box.shape[1]))  # few boxes (a quadtree's children): short rows
    run_interval_into(code, value, const_reg, const_val, out_reg, box, lo_out, hi_out, choice,
                      np.empty((nregs, blk)), np.empty((nregs, blk)),
                      np.empty((nregs, blk), dtype=np.bool_))


@njit(cache=True, error_model="numpy", nogil=True)
def run_interval_into(code: np.ndarray, value: np.ndarray, const_reg: np.ndarray,
                      const_val: np.ndarray, out_reg: int, box: np.ndarray, lo_out: np.ndarray,
                      hi_out: np.ndarray, choice: np.ndarray, L: np.ndarray, H: np.ndarray,
                      N: np.ndarray) -> None:
    """:func:`run_interval` in the registers ``L``, ``H`` (float) and ``N`` (bool), each
    at least (nregs, block): boxes go in blocks of ``L.shape[1]``. The tile tree passes
    the same registers to every call."""
    record = choice.shape[0] > 0
    n = box.shape[1]
    blk = L.shape[1]
    for k in range(const_reg.shape[0]):
        L[const_reg[k], :] = const_val[k]
        H[const_reg[k], :] = const_val[k]
        N[const_reg[k], :] = False
    for start in range(0, n, blk):
        m = min(blk, n - start)
        for k in range(code.shape[0]):
            op = code[k, 0]
            # Rows are indexed in place: a view per operand costs reference counting
            # per instruction, which dominates calls of a few boxes.
            rd, ra, rb, rc = code[k, 1], code[k, 2], code[k, 3], code[k, 4]
            v = value[k]
            if op == VAR:
                ax = 2 * int(v)
                for i in range(m):
                    L[rd, i] = box[ax, start + i]
                    H[rd, i] = box[ax + 1, start + i]
                    N[rd, i] = False
            elif op == ADDC or op == SUBC or op == RSUBC or op == MULC or op == DIVC:
                # One loop per op, without branches: a third of a large model's rows.
                cinf = not math.isfinite(v)
                if op == ADDC:
                    for i in range(m):
                        x0, x1 = L[ra, i], H[ra, i]
                        L[rd, i], H[rd, i] = x0 + v, x1 + v
                        N[rd, i] = N[ra, i] | cinf | _unb(x0, x1)
                elif op == SUBC:
                    for i in range(m):
                        x0, x1 = L[ra, i], H[ra, i]
                        L[rd, i], H[rd, i] = x0 - v, x1 - v
                        N[rd, i] = N[ra, i] | cinf | _unb(x0, x1)
                elif op == RSUBC:
                    for i in range(m):
                        x0, x1 = L[ra, i], H[ra, i]
                        L[rd, i], H[rd, i] = v - x1, v - x0
                        N[rd, i] = N[ra, i] | cinf | _unb(x0, x1)
                else:
                    for i in range(m):
                        x0, x1 = L[ra, i], H[ra, i]
                        if op == MULC:
                            r0, r1 = (x0 * v, x1 * v) if v >= 0 else (x1 * v, x0 * v)
                        else:
                            r0, r1 = (x0 / v, x1 / v) if v > 0 else (x1 / v, x0 / v)
                        L[rd, i], H[rd, i] = r0, r1
                        N[rd, i] = N[ra, i] | cinf | _unb(x0, x1)
            elif op == ADD:
                for i in range(m):
                    x0, x1, y0, y1 = L[ra, i], H[ra, i], L[rb, i], H[rb, i]
                    L[rd, i], H[rd, i] = x0 + y0, x1 + y1
                    N[rd, i] = N[ra, i] | N[rb, i] | _unb(x0, x1) | _unb(y0, y1)
            elif op == SUB:
                for i in range(m):
                    x0, x1, y0, y1 = L[ra, i], H[ra, i], L[rb, i], H[rb, i]
                    L[rd, i], H[rd, i] = x0 - y1, x1 - y0
                    N[rd, i] = N[ra, i] | N[rb, i] | _unb(x0, x1) | _unb(y0, y1)
            elif op == MUL:
                for i in range(m):
                    x0, x1, y0, y1 = L[ra, i], H[ra, i], L[rb, i], H[rb, i]
                    L[rd, i], H[rd, i] = _mul(x0, x1, y0, y1)
                    N[rd, i] = N[ra, i] | N[rb, i] | _unb(x0, x1) | _unb(y0, y1)
            elif op == R_UNION or op == R_INTER:
                union = op == R_UNION
                s = 1.0 if union else -1.0
                for i in range(m):
                    x0, x1, y0, y1 = L[ra, i], H[ra, i], L[rb, i], H[rb, i]
                    if not (-1.0 < v <= 1.0):  # outside the monotone family: know nothing
                        L[rd, i], H[rd, i], N[rd, i] = -_INF, _INF, False
                        continue
                    if v == 1.0:
                        if union:
                            L[rd, i], H[rd, i] = fmax(x0, y0), fmax(x1, y1)
                        else:
                            L[rd, i], H[rd, i] = fmin(x0, y0), fmin(x1, y1)
                    else:
                        r0, r1 = _r(x0, y0, v, s), _r(x1, y1, v, s)
                        # Rounding slack on finite bounds only (inf - inf would be NaN).
                        L[rd, i] = r0 - _REL * (abs(x0) + abs(y0)) if math.isfinite(r0) else r0
                        H[rd, i] = r1 + _REL * (abs(x1) + abs(y1)) if math.isfinite(r1) else r1
                    N[rd, i] = N[ra, i] or N[rb, i] or _unb(x0, x1) or _unb(y0, y1)
                    if record and -1.0 < v <= 1.0:
                        if v == 1.0:
                            choice[k, start + i] = _minmax_choice(not union, x0, x1, N[ra, i],
                                                                  y0, y1, N[rb, i])
                        else:
                            choice[k, start + i] = _rfunc_choice(union, x0, x1, N[ra, i],
                                                                 y0, y1, N[rb, i])
            elif op == MIN:
                # Branch-free: which side wins varies from box to box, so branches on it
                # would be mispredicted (min and max are most of a large model's rows).
                for i in range(m):
                    x0, x1, y0, y1 = L[ra, i], H[ra, i], L[rb, i], H[rb, i]
                    xn, yn = N[ra, i], N[rb, i]
                    L[rd, i], H[rd, i], N[rd, i] = fmin(x0, y0), fmin(x1, y1), xn | yn
                    if record:  # the choice of _minmax_choice
                        ka = (x1 < y0) & (not yn)
                        kb = (y1 < x0) & (not xn) & (not ka)
                        choice[k, start + i] = ka * KEEP_A + kb * KEEP_B
            elif op == MAX:
                for i in range(m):
                    x0, x1, y0, y1 = L[ra, i], H[ra, i], L[rb, i], H[rb, i]
                    xn, yn = N[ra, i], N[rb, i]
                    L[rd, i], H[rd, i], N[rd, i] = fmax(x0, y0), fmax(x1, y1), xn | yn
                    if record:
                        ka = (x0 > y1) & (not yn)
                        kb = (y0 > x1) & (not xn) & (not ka)
                        choice[k, start + i] = ka * KEEP_A + kb * KEEP_B
            elif op == SQUARE:
                for i in range(m):
                    x0, x1 = L[ra, i], H[ra, i]
                    l2, h2 = x0 * x0, x1 * x1
                    L[rd, i] = l2 if x0 >= 0 else (h2 if x1 <= 0 else 0.0)
                    H[rd, i] = fmax(l2, h2)
                    N[rd, i] = N[ra, i]
            elif op == NEG:
                for i in range(m):
                    L[rd, i], H[rd, i], N[rd, i] = -H[ra, i], -L[ra, i], N[ra, i]
            elif op == ABS or op == COPY:
                for i in range(m):
                    x0, x1 = L[ra, i], H[ra, i]
                    if op == ABS:
                        L[rd, i] = x0 if x0 >= 0 else (-x1 if x1 <= 0 else 0.0)
                        H[rd, i] = fmax(abs(x0), abs(x1))
                    else:
                        L[rd, i], H[rd, i] = x0, x1
                    N[rd, i] = N[ra, i]
            elif op == SQRT:
                for i in range(m):
                    x0, x1 = L[ra, i], H[ra, i]
                    L[rd, i] = fmax(_down(math.sqrt(fmax(x0, 0.0))), 0.0)
                    H[rd, i] = _up(math.sqrt(fmax(x1, 0.0)))
                    N[rd, i] = N[ra, i] or x0 < 0
            elif op == COS or op == SIN or op == TAN:
                phase = 0.0 if op == COS else _HALF_PI
                for i in range(m):
                    if op == TAN:
                        r0, r1, nan = _tan(L[ra, i], H[ra, i])
                    else:
                        r0, r1, nan = _periodic(L[ra, i], H[ra, i], phase)
                    L[rd, i], H[rd, i], N[rd, i] = r0, r1, N[ra, i] or nan
            elif op == ASIN or op == ACOS or op == ATAN or op == EXP or op == LOG \
                    or op == FLOOR or op == CEIL or op == SIGN:
                for i in range(m):
                    r0, r1, nan = _monotone(op, L[ra, i], H[ra, i])
                    L[rd, i], H[rd, i], N[rd, i] = r0, r1, N[ra, i] or nan
            elif op == SELECT:
                # condition in a, then-branch in b, else-branch in c
                for i in range(m):
                    # NaN != 0 is true: a NaN condition picks the first branch.
                    take_a = L[ra, i] > 0 or H[ra, i] < 0
                    take_b = L[ra, i] == 0 and H[ra, i] == 0 and not N[ra, i]
                    if take_a:
                        L[rd, i], H[rd, i] = L[rb, i], H[rb, i]
                    elif take_b:
                        L[rd, i], H[rd, i] = L[rc, i], H[rc, i]
                    else:
                        L[rd, i], H[rd, i] = fmin(L[rb, i], L[rc, i]), fmax(H[rb, i], H[rc, i])
                    N[rd, i] = N[rb, i] or N[rc, i]
                    if record:
                        choice[k, start + i] = KEEP_A if take_a else (KEEP_B if take_b else 0)
            elif op == LT or op == LE or op == GT or op == GE or op == EQ or op == NE:
                for i in range(m):
                    if N[ra, i] or N[rb, i]:  # NaN compares false (ne: true): anything in [0, 1]
                        L[rd, i], H[rd, i] = 0.0, 1.0
                    else:
                        L[rd, i], H[rd, i] = _compare(op, L[ra, i], H[ra, i], L[rb, i], H[rb, i])
                    N[rd, i] = False
            elif op == POWC:
                for i in range(m):
                    x0, x1 = L[ra, i], H[ra, i]
                    r0, r1, nan = _powc(x0, x1, v)
                    L[rd, i], H[rd, i] = r0, r1
                    N[rd, i] = N[ra, i] or nan or _unb(x0, x1) or not math.isfinite(v)
            elif op == RDIVC:
                cinf = not math.isfinite(v)
                for i in range(m):
                    r0, r1, nan = _div(v, v, L[ra, i], H[ra, i])
                    L[rd, i], H[rd, i] = r0, r1
                    N[rd, i] = N[ra, i] or nan or cinf or _unb(L[ra, i], H[ra, i])
            elif op == NDIV:
                for i in range(m):
                    r0, r1, nan = _ndiv(L[ra, i], H[ra, i], L[rb, i], H[rb, i], L[rc, i],
                                        H[rc, i], v)
                    L[rd, i], H[rd, i] = r0, r1
                    N[rd, i] = N[ra, i] or N[rb, i] or N[rc, i] or nan
            elif op == DIV or op == POW or op == MOD or op == ATAN2:
                for i in range(m):
                    x0, x1, y0, y1 = L[ra, i], H[ra, i], L[rb, i], H[rb, i]
                    if op == DIV:
                        r0, r1, nan = _div(x0, x1, y0, y1)
                    elif op == POW:
                        r0, r1, nan = _pow(x0, x1, y0, y1)
                    elif op == MOD:
                        r0, r1, nan = _mod(x0, x1, y0, y1)
                    else:
                        r0, r1 = _atan2(x0, x1, y0, y1)
                        nan = False
                    L[rd, i], H[rd, i] = r0, r1
                    N[rd, i] = N[ra, i] or N[rb, i] or nan or _unb(x0, x1) or _unb(y0, y1)
        ol, oh, on = L[out_reg], H[out_reg], N[out_reg]
        for i in range(m):
            lo, hi = ol[i], oh[i]
            if lo == _INF or hi == -_INF:  # no point gives a finite value: outside
                lo, hi = -1.0, -1.0
            elif on[i] or not math.isfinite(lo) or not math.isfinite(hi):
                lo = min(-_INF if math.isnan(lo) else lo, -1.0)
                if math.isnan(hi):
                    hi = _INF
            lo_out[start + i] = lo
            hi_out[start + i] = hi


@njit(cache=True)
def next_down(v: float) -> float:
    """The float64 before ``v`` (np.nextafter(v, -inf)), as the kernel rounds."""
    return _down(v)


@njit(cache=True)
def next_up(v: float) -> float:
    """The float64 after ``v`` (np.nextafter(v, inf)), as the kernel rounds."""
    return _up(v)
