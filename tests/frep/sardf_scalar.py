"""A point-at-a-time transcription of the reference SARDF code, as a test oracle.

It follows the C control flow literally (early returns, the closed-form quartic),
so the vectorised masks in ``frep.hyperfun.sardf`` can be checked against it.
"""

from __future__ import annotations

import math

LARGE = 1e10


def _sign(v: float) -> int:
    return 0 if v == 0 else (-1 if v < 0 else 1)


def fdiv(a: float, b: float) -> float:
    if b == 0:
        return 0.0 if a == 0 else LARGE * _sign(a)
    if a == 0:
        return 0.0
    if a + b == a:
        return LARGE * _sign(a) * _sign(b)
    return a / b


def quadratic(c2: float, c1: float, c0: float) -> list[float]:
    d = c1 * c1 - 4 * c2 * c0
    if d == 0:
        return [fdiv(-c1, 2 * c2)]
    if d > 0:
        return [fdiv(-c1 + math.sqrt(d), 2 * c2), fdiv(-c1 - math.sqrt(d), 2 * c2)]
    return []


def cubic(c3: float, c2: float, c1: float, c0: float) -> list[float]:
    if c2 == 0 and c1 == 0:
        return [math.copysign(abs(fdiv(-c0, c3)) ** (1 / 3), fdiv(-c0, c3))]
    if c0 == 0:
        return [0.0] + [r for r in quadratic(c3, c2, c1) if r != 0]
    if c2 != 0:
        k = fdiv(-c2, 3 * c3)
        p = fdiv(3 * c3 * c1 - c2 * c2, -3 * c3 * c3)
        q = fdiv(2 * c2 ** 3 - 9 * c3 * c2 * c1 + 27 * c3 * c3 * c0, -27 * c3 ** 3)
    else:
        k, p, q = 0.0, fdiv(-c1, c3), fdiv(-c0, c3)
    pe = p * p / 27 * p
    w = q / 4 * q - pe
    cbrt = lambda v: math.copysign(abs(v) ** (1 / 3), v)  # noqa: E731
    if w < 0:
        a = math.acos(fdiv(q, 2 * math.sqrt(pe))) / 3
        t = math.sqrt(p * 1.33333333333333)
        return [t * math.cos(a + s) + k for s in (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)]
    if w == 0:
        return [2 * cbrt(q / 2) + k]
    return [cbrt(q / 2 + math.sqrt(w)) + cbrt(q / 2 - math.sqrt(w)) + k]


def quartic(c4: float, c3: float, c2: float, c1: float, c0: float) -> list[float]:
    a3, a2, a1, a0 = fdiv(c3, c4), fdiv(c2, c4), fdiv(c1, c4), fdiv(c0, c4)
    roots = cubic(-8, 4 * a2, 8 * a0 - 2 * a1 * a3, a1 * a1 - a0 * (4 * a2 - a3 * a3))
    hi = max(roots)
    if hi * hi <= a0:
        return []
    b = math.sqrt(hi * hi - a0)
    m = fdiv(a3 * hi - a1, 2 * b)
    return quadratic(1, a3 / 2 + m, hi + b) + quadratic(1, a3 / 2 - m, hi - b)


def _second(roots: list[float]) -> float:
    return roots[1] if len(roots) > 1 else math.nan


def uni(x: float, y: float, r: float, alpha: float) -> float:
    if abs(x) < 1e-7 and abs(y) < 1e-7:
        return 0.0
    if abs(x) < 1e-7:
        return y if y > 0 else 0.0
    if abs(y) < 1e-7:
        return x if x > 0 else 0.0
    if y > 0 and x < 0:
        return y
    if x > 0 and y < 0:
        return x
    if x > 0 and y > 0:
        t = math.tan(alpha)
        g, g2, gt = (1.0 / t if t else math.inf), t, x / y
        if g2 < gt < g:
            aa, b, c = t * t + 2 * t - 1, -2 * t * (x + y), x * x + y * y
            return (-b - math.sqrt(b * b - 4 * aa * c)) / (2 * aa)
        if gt >= g:
            return x
        if gt <= g2:
            return y
        return 0.0
    lim2 = (x + 2 * r) ** 2 + (y + 2 * r) ** 2
    if x >= -r or y >= -r or (x >= -2 * r and y >= -2 * r and lim2 >= r * r):
        xx, yy = -x * x / (4 * r), -y * y / (4 * r)
        if x <= yy and y <= xx:
            sr = math.sqrt(r)
            m = _second(quartic(1.0, -4 * sr, -4 * r, -4 * sr * (x + y), -(x * x + y * y)))
            return -m * m
        if y > xx:
            return y
        if yy < x:
            return x
        return 0.0
    if x - r <= y <= x + r:
        b = -2 * x - 4 * r - 2 * y
        c = x * x + y * y + r * r + 2 * x * r + 2 * y * r
        ds = b * b - 8 * c
        return (-b - math.sqrt(ds)) / 4 if ds >= 0 else 0.0
    return x if y < x - r else y


def inter(x: float, y: float, r: float, alpha: float) -> float:
    if abs(x) < 1e-7 and abs(y) < 1e-7:
        return 0.0
    if abs(y) < 1e-7:
        return 0.0 if x > 0 else x
    if abs(x) < 1e-7:
        return 0.0 if y > 0 else y
    if x < 0 and y > 0:
        return x
    if y < 0 and x > 0:
        return y
    if x > 0 and y > 0:
        lim = (x - 2 * r) ** 2 + (y - 2 * r) ** 2
        if x <= r or y <= r or (x <= 2 * r and y <= 2 * r and lim >= r * r):
            xx, yy = x * x / (4 * r), y * y / (4 * r)
            if xx <= y and yy <= x:
                sr = math.sqrt(r)
                m = _second(quartic(1.0, -4 * sr, -4 * r, 4 * (x + y) * sr, -(x * x + y * y)))
                return m * m
            if xx > y:
                return y
            if yy > x:
                return x
            return 0.0
        if x - r <= y <= x + r:
            b = -2 * x + 4 * r - 2 * y
            c = x * x + y * y + r * r - 2 * x * r - 2 * y * r
            ds = b * b - 8 * c
            return (-b + math.sqrt(ds)) / 4 if ds >= 0 else 0.0
        return y if y < x - r else x
    t = math.tan(alpha)
    g, g2, gt = (1.0 / t if t else math.inf), t, x / y
    if g2 < gt < g:
        aa, b, c = 1 - t * t - 2 * t, 2 * t * (x + y), -x * x - y * y
        return (-b - math.sqrt(b * b - 4 * aa * c)) / (2 * aa)
    if gt >= g:
        return x
    if gt <= g2:
        return y
    return 0.0
