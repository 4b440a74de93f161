"""HyperFun's procedural texture attributes: Gardner and Perlin noise, waves, rings, blocks.

Perlin's gradient noise (``hfA_NoiseP``, ``hfA_Turbulence``) is the classic lattice
noise of Ebert et al., *Texturing and Modeling* (B = 256, offset N = 4096, the cubic
``3t^2 - 2t^3``), computed with numpy over all points at once. Its tables are built
the way the reference builds them (gradient components ``(rand() % 512 - 256) / 256``
normalised, then a shuffled permutation), but the reference seeds ``rand()`` from
the clock, so its noise differs from run to run and no table can match "the"
reference. Ours use glibc's ``rand()`` seeded with 1 (C's default seed): they equal
the reference's on glibc when that seed is fixed to 1, and are the same on every run.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from frep.expr import BinOp, UnOp
from frep.hyperfun.domain import HFExtern, NotLowerable
from frep.hyperfun.library import Degenerate, Ops

__all__ = ["GRAD3", "NOISE_SEED", "PERM", "TEXTURES", "glibc_rand", "noise3", "turbulence"]

V = Any
NOISE_SEED = 1
_B, _BM, _N = 256, 255, 4096.0
#: |noise3| <= sqrt(3) (unit gradients, offsets within the unit cube), with room to spare.
_NOISE_BOUND = 1.75


def glibc_rand(seed: int, count: int) -> list[int]:
    """The first ``count`` values of glibc's ``rand()`` after ``srand(seed)`` (TYPE_3)."""
    r = [0] * (344 + count)
    r[0] = seed if seed else 1
    for i in range(1, 31):
        hi, lo = divmod(r[i - 1], 127773)
        word = 16807 * lo - 2836 * hi
        r[i] = word + 2147483647 if word < 0 else word
    for i in range(31, 34):
        r[i] = r[i - 31]
    for i in range(34, 344 + count):
        r[i] = (r[i - 31] + r[i - 3]) & 0xFFFFFFFF
    return [v >> 1 for v in r[344:]]


def _tables(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The permutation (514,) and 3D gradients (514, 3), drawn in the reference's order."""
    rand = iter(glibc_rand(seed, 6 * _B + _B - 1))
    perm = list(range(_B))
    grad = np.zeros((2 * _B + 2, 3))
    for i in range(_B):
        next(rand)                      # g1[i], unused by 3D noise but drawn first
        next(rand), next(rand)          # g2[i]
        g = np.array([float((next(rand) % (2 * _B)) - _B) / _B for _ in range(3)])
        grad[i] = g / math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
    for i in range(_B - 1, 0, -1):      # the reference's shuffle, swap by swap
        j = next(rand) % _B
        perm[i], perm[j] = perm[j], perm[i]
    p = np.array(perm + perm + perm[:2], dtype=np.int64)
    grad[_B:2 * _B] = grad[:_B]
    grad[2 * _B:] = grad[:2]  # the reference copies in order: items 256, 257 are 0, 1 by then
    return p, grad


PERM, GRAD3 = _tables(NOISE_SEED)
"""The permutation (514,) and unit gradients (514, 3) that :func:`noise3` uses."""


def _setup(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    t = v + _N
    whole = np.trunc(t)                 # C's (int) conversion
    safe = np.where(np.isfinite(whole) & (np.abs(whole) < 2.0 ** 31), whole, 0.0)
    b0 = safe.astype(np.int64) & _BM
    r0 = t - whole
    return b0, (b0 + 1) & _BM, r0, r0 - 1.0


def noise3(x: Any, y: Any, z: Any) -> np.ndarray:
    """Perlin's 3D gradient noise at points (n,) x, y, z, as the reference's ``noise3``."""
    with np.errstate(all="ignore"):
        x, y, z = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (x, y, z)))
        bx0, bx1, rx0, rx1 = _setup(x)
        by0, by1, ry0, ry1 = _setup(y)
        bz0, bz1, rz0, rz1 = _setup(z)
        i, j = PERM[bx0], PERM[bx1]
        b00, b10, b01, b11 = PERM[i + by0], PERM[j + by0], PERM[i + by1], PERM[j + by1]
        t = rx0 * rx0 * (3.0 - 2.0 * rx0)
        sy = ry0 * ry0 * (3.0 - 2.0 * ry0)
        sz = rz0 * rz0 * (3.0 - 2.0 * rz0)

        def at(b: np.ndarray, rx: np.ndarray, ry: np.ndarray, rz: np.ndarray) -> np.ndarray:
            q = GRAD3[b]
            return rx * q[..., 0] + ry * q[..., 1] + rz * q[..., 2]

        def lerp(w: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return a + w * (b - a)

        face = []
        for bz, rz in ((bz0, rz0), (bz1, rz1)):
            a = lerp(t, at(b00 + bz, rx0, ry0, rz), at(b10 + bz, rx1, ry0, rz))
            b = lerp(t, at(b01 + bz, rx0, ry1, rz), at(b11 + bz, rx1, ry1, rz))
            face.append(lerp(sy, a, b))
        return lerp(sz, face[0], face[1])


MAX_OCTAVES = 1100
"""More halvings than any finite double needs to fall below 1."""


def turbulence(x: Any, y: Any, z: Any, freq: Any) -> np.ndarray:
    """``sum |2 noise3(f p) - 1| / f`` for f = freq, freq/2, ... while f >= 1 (per point)."""
    with np.errstate(all="ignore"):
        x, y, z, f = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64)
                                           for v in (x, y, z, freq)))
        f = f.copy()
        total = np.zeros(x.shape)
        for _ in range(MAX_OCTAVES):
            on = f >= 1.0
            if not on.any():
                break
            n = noise3(x[on] * f[on], y[on] * f[on], z[on] * f[on])
            total[on] += np.abs(2 * n - 1.0) / f[on]
            f[on] /= 2
        total[~np.isfinite(f)] = np.nan  # the reference never returns for an infinite frequency
        return total


def _noise_bounds(scale: float, bound: float, floor: float) -> Any:
    def bounds(*pairs: tuple[Any, Any]) -> tuple[np.ndarray, np.ndarray]:
        # Past -4096 the lattice offset goes negative and the cubic extrapolates.
        ok = np.ones(np.broadcast(*(p[0] for p in pairs)).shape, dtype=bool)
        for lo, hi in pairs:
            ok &= (np.minimum(lo * scale, hi * scale) > -4000.0) & np.isfinite(lo) \
                & np.isfinite(hi)
        return np.where(ok, floor, -np.inf), np.where(ok, bound, np.inf)
    return bounds


def _extern(d: Any, name: str, fn: Any, args: list[V], bounds: Any) -> V:
    consts = [d.const_of(a) for a in args]
    if all(c is not None for c in consts):
        return d.const(float(fn(*(np.array([c]) for c in consts))[0]))
    if not d.symbolic:
        n = d.n
        arrays = [np.broadcast_to(np.asarray(a, dtype=np.float64), (n,)) for a in args]
        return fn(*arrays)
    return d.count(HFExtern(lambda x, y, z: fn(x, y, z), name=name, bounds=bounds,
                            x=args[0], y=args[1], z=args[2]))


def _x3(x: list[V], name: str) -> list[V]:
    if len(x) < 3:
        raise Degenerate(f"{name} needs a point array of 3 items")
    return x[:3]


def hfa_noisep(d: Any, x: list[V]) -> V:
    """Perlin noise at ``x[1..3]``, in about [-1, 1]."""
    return _extern(d, "hfA_NoiseP", noise3, _x3(x, "hfA_NoiseP"),
                   _noise_bounds(1.0, _NOISE_BOUND, -_NOISE_BOUND))


def hfa_turbulence(d: Any, x: list[V], freq: V) -> V:
    """Perlin turbulence ``sum |2 noise - 1| / f`` from ``freq`` halving down to 1."""
    x3 = _x3(x, "hfA_Turbulence")
    fc = d.const_of(freq)
    if fc is None:
        if d.symbolic:  # the octave count would vary from point to point
            raise NotLowerable("hfA_Turbulence with a point-dependent frequency")
        n = d.n
        arrays = [np.broadcast_to(np.asarray(a, dtype=np.float64), (n,)) for a in x3]
        return turbulence(*arrays, freq)
    # Each octave adds at most (2 sqrt(3) + 1) / f, and the 1/f sum to less than 2.
    bound = 2.0 * (2.0 * _NOISE_BOUND + 1.0) if fc >= 1.0 else 0.0
    return _extern(d, f"hfA_Turbulence({fc:g})", lambda a, b, c: turbulence(a, b, c, fc), x3,
                   _noise_bounds(max(fc, 1.0), bound, 0.0))


# -- Gardner's sine series -----------------------------------------------------------------
_GC = 2.17 / 1.17
_G_MIN = math.pow(-_GC, 3)   # the reference's pow(-a1 * c, 3), a1 = 1
_G_MAX = -_G_MIN


def _gardner(o: Ops, p: list[V], freq: V, phase: V) -> V:
    """Gardner's series with unit amplitude, scaled from [-c^3, c^3] to [0, 1]."""
    arg = [o.mul(freq, t) for t in p]
    s = [o.un(UnOp.SIN, t) for t in arg]
    a1d = o.c(1.0 / 1.17)
    ser = []
    for i in range(3):  # cyclic: x is perturbed by z, y by x, z by y
        s2 = o.mul(a1d, o.un(UnOp.SIN, o.add(o.div(arg[i], o.c(1.35)),
                                             o.mul(phase, s[(i + 2) % 3]))))
        ser.append(o.add(s[i], s2))  # a1 * s with a1 = 1
    ss = o.mul(ser[0], ser[1], ser[2])
    return o.div(o.sub(ss, o.c(_G_MIN)), o.c(_G_MAX - _G_MIN))


def hfa_noiseg(d: Any, x: list[V], freq: V, phase: V) -> V:
    """Gardner's solid noise at ``x[1..3]``, normalised to [0, 1]."""
    return _gardner(Ops(d), _x3(x, "hfA_NoiseG"), freq, phase)


def hfa_wave(d: Any, t: V, c1: V, c2: V, freq: V) -> V:
    """``(1 + sin(freq t)) / 2`` mapped onto the interval between ``c1`` and ``c2``."""
    o = Ops(d)
    c = o.div(o.add(o.c(1.0), o.un(UnOp.SIN, o.mul(freq, t))), o.c(2.0))
    down = o.add(o.mul(c, o.sub(c1, c2)), c2)
    up = o.add(o.mul(c, o.sub(c2, c1)), c1)
    return o.sel(o.gt(c1, c2), down, up)


def _cycle(o: Ops, v: V) -> V:
    """``(1 + sin(2 pi i / 1000)) / 2``, i the first three decimals of frac(v)."""
    i = o.un(UnOp.FLOOR, o.mul(o.sub(v, o.un(UnOp.FLOOR, v)), o.c(1000.0)))
    return o.div(o.add(o.c(1.0), o.un(UnOp.SIN, o.div(o.mul(i, o.c(2.0), o.c(math.pi)),
                                                     o.c(1000.0)))), o.c(2.0))


def _crackles(o: Ops, p: list[V], freq: V) -> V:
    ab = [o.sqrt(o.mul(v, v)) for v in p]
    phase = o.div(o.add(ab[0], ab[1], ab[2]), o.c(3.0))
    x, y, z = p
    total = None
    for a, b in ((x, z), (y, x), (z, y)):
        n = o.add(o.c(-1.0), o.mul(_gardner(o, [a, a, b], freq, phase), o.c(2.0)))
        total = n if total is None else o.add(total, n)
    return _cycle(o, total)


def _banded(d: Any, name: str, noise: V, out: list[V], colour: list[V], prob: list[V],
            first_wins: bool) -> V:
    """Set ``out`` to the attribute set of the band of ``prob`` holding ``noise``."""
    o = Ops(d)
    n_prob, dim = len(prob), len(out)
    if len(colour) < dim * max(n_prob - 1, 0):
        raise Degenerate(f"{name}: the attribute array needs {dim} items per band "
                          f"({dim * (n_prob - 1)})")
    if n_prob < len(colour):
        colour[n_prob] = o.c(1.1)  # the reference marks the item after the bands, every call
    bands = list(range(n_prob - 1))
    order = reversed(bands) if first_wins else bands
    for i in order:
        hit = o.mul(d.bin(BinOp.GE, noise, prob[i]), o.lt(noise, prob[i + 1]))
        for j in range(dim):
            out[j] = o.sel(hit, colour[dim * i + j], out[j])
    return o.c(1.0)


def hfa_crackles(d: Any, x: list[V], out: list[V], freq: V, colour: list[V],
                 prob: list[V]) -> V:
    """Crackle pattern: bands of ``prob`` pick sets of ``colour`` (the last band hit wins)."""
    noise = _crackles(Ops(d), _x3(x, "hfA_Crackles"), freq)
    return _banded(d, "hfA_Crackles", noise, out, colour, prob, first_wins=False)


def hfa_circles(d: Any, x: list[V], out: list[V], colour: list[V], prob: list[V]) -> V:
    """Concentric shells: frac(|x|) picks a band of ``prob``, hence a set of ``colour``."""
    o = Ops(d)
    p = _x3(x, "hfA_Circles")
    r = o.sqrt(o.add(o.mul(p[0], p[0]), o.mul(p[1], p[1]), o.mul(p[2], p[2])))
    noise = d.bin(BinOp.MOD, r, o.c(1.0))
    return _banded(d, "hfA_Circles", noise, out, colour, prob, first_wins=True)


def hfa_checkerboard(d: Any, x: list[V], block: list[V], gap: list[V], out: list[V],
                     c_block: list[V], c_gap: list[V]) -> V:
    """Blocks of size ``block`` repeating every ``block + gap``: ``c_block`` inside, else ``c_gap``.

    A point is in a block when strictly inside it on all three axes. The reference
    writes nothing when the two attribute arrays differ in size.
    """
    o = Ops(d)
    p = _x3(x, "hfA_CheckerBoard")
    if len(block) < 3 or len(gap) < 3:
        raise Degenerate("hfA_CheckerBoard needs block and gap sizes of 3 items")
    if len(c_block) != len(c_gap):
        return o.c(1.0)
    if len(out) < len(c_block):
        raise Degenerate("hfA_CheckerBoard: the output array is shorter than the attributes")
    inside: V = o.c(1.0)
    for i in range(3):
        period = o.add(gap[i], block[i])
        lo = o.mul(period, o.un(UnOp.FLOOR, o.div(p[i], period)))
        hi = o.add(lo, block[i])
        inside = o.mul(inside, o.gt(p[i], lo), o.lt(p[i], hi))
    for j in range(len(c_block)):
        out[j] = o.sel(inside, c_block[j], c_gap[j])
    return o.c(1.0)


TEXTURES = {
    "hfa_noisep": hfa_noisep,
    "hfa_turbulence": hfa_turbulence,
    "hfa_noiseg": hfa_noiseg,
    "hfa_wave": hfa_wave,
    "hfa_crackles": hfa_crackles,
    "hfa_circles": hfa_circles,
    "hfa_checkerboard": hfa_checkerboard,
}
