"""SARDF set operations (hfDUni, hfDInt, hfDSub) over arrays, branch for branch.

Fayolle, Pasko, Schmitt and Mirenkov's C1 approximations of min/max close to the
signed distance. The reference evaluates them one point at a time with early
returns and a closed-form quartic solver whose root order decides the result; the
functions here apply the same branches as masks over whole arrays, in the same
order, so every point takes the path the reference takes.
"""

from __future__ import annotations

import numpy as np

__all__ = ["int_sardf", "quartic_roots", "uni_sardf"]

_SMALL = 1e-7
_LARGE = 1e10  # what the reference's division returns on overflow
_NAN = np.nan


def _fdiv(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The reference's guarded division: 0/0 = 0, x/0 and overflow = +-1e10."""
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    with np.errstate(all="ignore"):
        q = a / b
    big = _LARGE * np.sign(a)
    out = np.where(b == 0, np.where(a == 0, 0.0, big), q)
    out = np.where((b != 0) & (a == 0), 0.0, out)
    return np.where((b != 0) & (a != 0) & (a + b == a), big * np.sign(b), out)


def _quadratic(c2: np.ndarray, c1: np.ndarray, c0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real roots of ``c2 x^2 + c1 x + c0`` (c2 != 0) as (count, (n, 2) values)."""
    d = c1 * c1 - 4 * c2 * c0
    sq = np.sqrt(np.where(d > 0, d, 0.0))
    vals = np.full(d.shape + (2,), _NAN)
    vals[..., 0] = np.where(d == 0, _fdiv(-c1, 2 * c2), _fdiv(-c1 + sq, 2 * c2))
    vals[..., 1] = np.where(d > 0, _fdiv(-c1 - sq, 2 * c2), _NAN)
    vals[..., 0] = np.where(d < 0, _NAN, vals[..., 0])
    count = np.where(d > 0, 2, np.where(d == 0, 1, 0))
    return count, vals


def _append(vals: np.ndarray, count: np.ndarray, new: np.ndarray, keep: np.ndarray) -> None:
    """Append ``new`` where ``keep`` at each row's next free place (in place)."""
    rows = np.nonzero(keep)[0]
    vals[rows, count[rows]] = new[rows]
    count[rows] += 1


def _cubic(c3: np.ndarray, c2: np.ndarray, c1: np.ndarray,
           c0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real roots of ``c3 x^3 + c2 x^2 + c1 x + c0`` (c3 != 0) as (count, (n, 3))."""
    n = c0.shape[0]
    vals = np.full((n, 3), _NAN)
    count = np.zeros(n, dtype=np.int64)
    with np.errstate(all="ignore"):
        only = (c2 == 0) & (c1 == 0)
        vals[only, 0] = np.cbrt(_fdiv(-c0, c3))[only]
        count[only] = 1
        zero = ~only & (c0 == 0)
        if zero.any():
            vals[zero, 0] = 0.0
            count[zero] = 1
            qn, qv = _quadratic(c3, c2, c1)
            for i in range(2):
                _append(vals, count, qv[:, i], zero & (qn > i) & (qv[:, i] != 0))
        gen = ~only & ~zero
        k = np.where(c2 != 0, _fdiv(-c2, 3 * c3), 0.0)
        p = np.where(c2 != 0, _fdiv(3 * c3 * c1 - c2 * c2, -3 * c3 * c3), _fdiv(-c1, c3))
        q = np.where(c2 != 0, _fdiv(2 * c2 ** 3 - 9 * c3 * c2 * c1 + 27 * c3 * c3 * c0,
                                    -27 * c3 ** 3), _fdiv(-c0, c3))
        pe = p * p / 27 * p
        w = q / 4 * q - pe
        three = gen & (w < 0)
        a = np.arccos(_fdiv(q, 2 * np.sqrt(pe))) / 3
        t = np.sqrt(p * 1.33333333333333)
        for i, turn in enumerate((0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0)):
            vals[three, i] = (t * np.cos(a + turn) + k)[three]
        count[three] = 3
        one = gen & (w == 0)
        vals[one, 0] = (2 * np.cbrt(q / 2) + k)[one]
        pos = gen & (w > 0)
        sw = np.sqrt(np.where(w > 0, w, 0.0))
        vals[pos, 0] = (np.cbrt(q / 2 + sw) + np.cbrt(q / 2 - sw) + k)[pos]
        count[one | pos] = 1
    return count, vals


def quartic_roots(c4: np.ndarray, c3: np.ndarray, c2: np.ndarray, c1: np.ndarray,
                  c0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real roots of a quartic with ``c0 != 0``, in the reference solver's order.

    Returns
    -------
    count : (n,) int
    values : (n, 4) float
        Roots, NaN past ``count`` (where the reference leaves memory unset).
    """
    c4, c3, c2, c1, c0 = (np.atleast_1d(np.asarray(v, float)) for v in
                          np.broadcast_arrays(c4, c3, c2, c1, c0))
    a3, a2, a1, a0 = _fdiv(c3, c4), _fdiv(c2, c4), _fdiv(c1, c4), _fdiv(c0, c4)
    n = c0.shape[0]
    cn, cv = _cubic(np.full(n, -8.0), 4 * a2, 8 * a0 - 2 * a1 * a3,
                    a1 * a1 - a0 * (4 * a2 - a3 * a3))
    hi = cv[:, 0].copy()
    hi = np.where((cn == 2) & (cv[:, 1] > hi), cv[:, 1], hi)
    upper = np.where(cv[:, 1] > cv[:, 2], cv[:, 1], cv[:, 2])
    hi = np.where((cn == 3) & (upper > hi), upper, hi)
    vals = np.full((n, 4), _NAN)
    count = np.zeros(n, dtype=np.int64)
    ok = hi * hi > a0
    with np.errstate(all="ignore"):
        b = np.sqrt(np.where(ok, hi * hi - a0, 0.0))
        m = _fdiv(a3 * hi - a1, 2 * b)
        ones = np.ones(n)
        for c1q, c0q in ((a3 / 2 + m, hi + b), (a3 / 2 - m, hi - b)):
            qn, qv = _quadratic(ones, c1q, c0q)
            for i in range(2):
                _append(vals, count, qv[:, i], ok & (qn > i))
    return count, vals


class _Picker:
    """First-match assignment: a point keeps the value of the first branch it enters."""

    def __init__(self, n: int) -> None:
        self.out = np.zeros(n)
        self.done = np.zeros(n, dtype=bool)

    def take(self, mask: np.ndarray, value: np.ndarray | float) -> None:
        m = mask & ~self.done
        self.out[m] = np.broadcast_to(value, self.out.shape)[m]
        self.done |= m

    def stop(self, mask: np.ndarray) -> None:
        """Points that fall through to the reference's final ``return d`` (0)."""
        self.done |= mask


def _prepare(x, y, r, alpha):  # type: ignore[no-untyped-def]
    arrs = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, float)) for v in (x, y, r, alpha)))
    return [a.ravel() for a in arrs]


def _edges(p: _Picker, x: np.ndarray, y: np.ndarray, union: bool) -> np.ndarray:
    sx, sy = np.abs(x) < _SMALL, np.abs(y) < _SMALL
    p.take(sx & sy, 0.0)
    if union:
        p.take(sx & (y > 0), y)
        p.take(sx & (y < 0), 0.0)
        p.take(sy & (x > 0), x)
        p.take(sy & (x < 0), 0.0)
    else:
        p.take(sy & (x > 0), 0.0)
        p.take(sy & (x < 0), x)
        p.take(sx & (y > 0), 0.0)
        p.take(sx & (y < 0), y)
    body = (np.abs(x) > _SMALL) & (np.abs(y) > _SMALL)
    p.stop(~body)
    return body


def _stripe(p: _Picker, x: np.ndarray, y: np.ndarray, r: np.ndarray, zone: np.ndarray,
            union: bool) -> None:
    """The fixed-radius fillet in the diagonal stripe, or max/min beside it."""
    sgn = 1.0 if union else -1.0
    inside = zone & (y <= x + r) & (y >= x - r)
    b = -2 * x - sgn * 4 * r - 2 * y
    c = x * x + y * y + r * r + sgn * (2 * x * r + 2 * y * r)
    ds = b * b - 8 * c
    root = (-b - sgn * np.sqrt(np.where(ds >= 0, ds, 0.0))) / 4
    p.take(inside & (ds >= 0), root)
    p.stop(inside)
    p.take(zone & (y < x - r), x if union else y)
    p.take(zone & (y > x + r), y if union else x)
    p.stop(zone)


def _angle(p: _Picker, x: np.ndarray, y: np.ndarray, alpha: np.ndarray, zone: np.ndarray,
           union: bool) -> None:
    """The unbounded approach inside the wedge of half-angle ``alpha``."""
    with np.errstate(all="ignore"):
        t = np.tan(alpha)
        g, g2, gt = 1.0 / t, t, x / y
        wedge = zone & (gt < g) & (gt > g2)
        if union:
            aa, b, c = t * t + 2 * t - 1, -2 * t * (x + y), x * x + y * y
        else:
            aa, b, c = 1 - t * t - 2 * t, 2 * t * (x + y), -x * x - y * y
        p.take(wedge, (-b - np.sqrt(b * b - 4 * aa * c)) / (2 * aa))
    p.take(zone & (gt >= g), x)
    p.take(zone & (gt <= g2), y)
    p.stop(zone)


def _bounded(p: _Picker, x: np.ndarray, y: np.ndarray, r: np.ndarray, zone: np.ndarray,
             union: bool) -> None:
    """The bounded approach: a quartic inside a parabolic wedge near the origin."""
    if union:  # quadrant III of the union
        lim2 = (x + 2 * r) ** 2 + (y + 2 * r) ** 2
        near = zone & ((x >= -r) | (y >= -r) | ((x >= -2 * r) & (y >= -2 * r) & (lim2 >= r * r)))
        xx, yy = -x * x / (4 * r), -y * y / (4 * r)
        wedge = near & (x <= yy) & (y <= xx)
        sr = np.sqrt(r)
        coefs = (1.0, -4 * sr, -4 * r, -4 * sr * (x + y), -(x * x + y * y))
    else:  # quadrant I of the intersection
        lim = (x - 2 * r) ** 2 + (y - 2 * r) ** 2
        near = zone & ((x <= r) | (y <= r) | ((x <= 2 * r) & (y <= 2 * r) & (lim >= r * r)))
        xx, yy = x * x / (4 * r), y * y / (4 * r)
        wedge = near & (xx <= y) & (yy <= x)
        sr = np.sqrt(r)
        coefs = (1.0, -4 * sr, -4 * r, 4 * (x + y) * sr, -(x * x + y * y))
    rows = np.nonzero(wedge & ~p.done)[0]
    if rows.size:
        _, roots = quartic_roots(*(np.broadcast_to(c, x.shape)[rows] for c in coefs))
        m = roots[:, 1]
        value = np.zeros(x.shape)
        value[rows] = -m * m if union else m * m
        p.take(wedge, value)
    if union:
        p.take(near & (y > xx), y)
        p.take(near & (yy < x), x)
    else:
        p.take(near & (xx > y), y)
        p.take(near & (yy > x), x)
    p.stop(near)
    _stripe(p, x, y, r, zone & ~near, union)


def uni_sardf(x, y, r, alpha):  # type: ignore[no-untyped-def]
    """``hfDUni``: SARDF union of field values ``x`` and ``y`` (arrays or floats)."""
    x, y, r, alpha = _prepare(x, y, r, alpha)
    p = _Picker(x.size)
    body = _edges(p, x, y, union=True)
    p.take(body & (y > 0) & (x < 0), y)
    p.take(body & (x > 0) & (y < 0), x)
    _angle(p, x, y, alpha, body & (x > 0) & (y > 0), union=True)
    _bounded(p, x, y, r, body & (x < 0) & (y < 0), union=True)
    return p.out


def int_sardf(x, y, r, alpha):  # type: ignore[no-untyped-def]
    """``hfDInt``: SARDF intersection (``hfDSub`` is this with ``-y``)."""
    x, y, r, alpha = _prepare(x, y, r, alpha)
    p = _Picker(x.size)
    body = _edges(p, x, y, union=False)
    p.take(body & (x < 0) & (y > 0), x)
    p.take(body & (y < 0) & (x > 0), y)
    _bounded(p, x, y, r, body & (x > 0) & (y > 0), union=False)
    _angle(p, x, y, alpha, body & (x < 0) & (y < 0), union=False)
    return p.out
