"""Ray marching by interval arithmetic: safe on any field, distance or not.

Samples are read as everywhere in frep (:mod:`frep.values`): inside where the field
is a finite number >= 0; NaN and infinities are outside.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from frep.box import Box
from frep.eval_array import evaluate_xyz
from frep.eval_interval import IntervalProgram, interval_sign, prepare
from frep.shape import Shape
from frep.tape import Tape
from frep.values import inside

__all__ = ["first_hits", "ray_box", "tight_box"]

_Arr = np.ndarray
#: Bisection steps once a sign change is bracketed: leaves 2**-14 of a pixel.
_BISECT = 14


def ray_box(origins: _Arr, direction: _Arr, box: Box) -> tuple[_Arr, _Arr]:
    """Parameter range where rays ``origins + t * direction`` cross ``box``.

    Parameters
    ----------
    origins : (n, 3) float
    direction : (3,) float

    Returns
    -------
    t0, t1 : (n,) float
        Entry and exit; ``t0 > t1`` where a ray misses the box.
    """
    lo, hi = np.asarray(box.lo), np.asarray(box.hi)
    t0 = np.full(len(origins), -np.inf)
    t1 = np.full(len(origins), np.inf)
    for k in range(3):
        o, dk = origins[:, k], direction[k]
        if dk == 0.0:
            # A ray parallel to the slab is in it everywhere or nowhere.
            out = (o < lo[k]) | (o > hi[k])
            t0 = np.where(out, np.inf, t0)
            t1 = np.where(out, -np.inf, t1)
            continue
        a, b = (lo[k] - o) / dk, (hi[k] - o) / dk
        t0 = np.maximum(t0, np.minimum(a, b))
        t1 = np.minimum(t1, np.maximum(a, b))
    return t0, t1


def _segment_sign(prog: IntervalProgram, lo: list[_Arr], hi: list[_Arr], d: _Arr, a: _Arr,
                  b: _Arr) -> _Arr:
    """Interval sign over the boxes swept by origin boxes moved from ``t = a`` to ``t = b``.

    ``lo``, ``hi`` are the origin boxes' corners per axis, three (k,) arrays each;
    with ``a <= b`` the sign of ``d`` says which end of the segment bounds which side.
    """
    box: list[_Arr] = []
    for k in range(3):
        if d[k] >= 0:
            box += [lo[k] + a * d[k], hi[k] + b * d[k]]
        else:
            box += [lo[k] + b * d[k], hi[k] + a * d[k]]
    return interval_sign(prog, *box)


def _sweep(prog: IntervalProgram, tape: Tape | None, olo: _Arr, ohi: _Arr, d: _Arr, t0: _Arr,
           t1: _Arr, leaf: float) -> tuple[_Arr, _Arr, _Arr]:
    """Walk each ray (or beam of rays) from ``t0`` towards ``t1``, all rays per step.

    A segment proven outside by interval arithmetic is skipped whole and the next
    one is twice as long; an undecided one is halved until it is ``leaf`` long.
    With ``tape`` None (beams), the walk stops at the first undecided leaf and
    reports where it starts: nothing before it is inside. With a tape (single
    rays), an undecided leaf is sampled at its ends and middle; a sign change
    brackets the hit, else the walk goes on (what hides in it is thinner than a
    leaf).

    Returns
    -------
    found : (n,) bool
        False where the ray (beam) reached ``t1`` with everything proven or sampled outside.
    ta, tb : (n,) float
        Bracket of the first hit: ``f(ta) < 0 <= f(tb)``, or ``ta == tb`` for a hit
        known exactly (a segment proven inside, or a start inside); for beams ``ta``
        is the start of the undecided leaf.
    """
    n = len(t0)
    found = np.zeros(n, dtype=bool)
    ta, tb = np.full(n, np.inf), np.full(n, np.inf)
    # State of the rays still walking, kept compact (no gathers through an index per step).
    ids = np.nonzero(t0 <= t1)[0]
    t = t0[ids].astype(np.float64)
    end = t1[ids].astype(np.float64)
    step = np.maximum((end - t) / 4, leaf)
    lo = [np.ascontiguousarray(olo[ids, k]) for k in range(3)]
    hi = lo if ohi is olo else [np.ascontiguousarray(ohi[ids, k]) for k in range(3)]
    while ids.size:
        b = np.minimum(t + step, end)
        sign = _segment_sign(prog, lo, hi, d, t, b)
        inside, undecided = sign > 0, sign == 0
        is_leaf = undecided & (b - t <= leaf * 1.0001)
        # proven inside right after an outside stretch: the surface is at t
        done = inside.copy()
        if tape is None:
            done |= is_leaf
        hit = ids[done]
        found[hit], ta[hit], tb[hit] = True, t[done], t[done]
        advance = sign < 0  # proven outside: skip it, and try a longer step next
        step = np.where(advance, step * 2, np.where(undecided & ~is_leaf, step / 2, step))
        if tape is not None and is_leaf.any():
            li = np.nonzero(is_leaf)[0]
            in_leaf, bra, brb = _sample_leaves(tape, [v[li] for v in lo], d, t[li], b[li])
            got = li[in_leaf]
            found[ids[got]], ta[ids[got]], tb[ids[got]] = True, bra[in_leaf], brb[in_leaf]
            done[got] = True
            advance[li[~in_leaf]] = True  # nothing in the leaf: walk on
        t = np.where(advance, b, t)
        done |= t >= end
        keep = ~done
        ids, t, end, step = ids[keep], t[keep], end[keep], step[keep]
        lo = [v[keep] for v in lo]
        hi = lo if tape is not None else [v[keep] for v in hi]
    return found, ta, tb


def _sample_leaves(tape: Tape, o: list[_Arr], d: _Arr, a: _Arr,
                   b: _Arr) -> tuple[_Arr, _Arr, _Arr]:
    """Sample leaves ``[a, b]`` at start, middle and end.

    Returns, per leaf, whether a sample is inside and the bracket ``(ta, tb)``
    round the first inside sample (``ta == tb`` when it is the start).
    """
    ts = np.stack([a, (a + b) / 2, b], axis=1)  # (k, 3)
    f = evaluate_xyz(tape, *((o[k][:, None] + ts * d[k]).ravel() for k in range(3)))
    ins = inside(f.reshape(-1, 3))
    first = np.argmax(ins, axis=1)
    rows = np.arange(len(a))
    return ins.any(axis=1), ts[rows, np.maximum(first - 1, 0)], ts[rows, first]


def first_hits(shape: Shape, origins: _Arr, direction: _Arr, box: Box, pixel: float,
               beams: tuple[_Arr, _Arr, _Arr] | None = None) -> tuple[_Arr, _Arr]:
    """Where rays first meet the solid, to a small fraction of ``pixel``.

    Parameters
    ----------
    shape : Shape
    origins : (n, 3) float
        Ray origins, mm; all rays share ``direction`` (3,), a unit vector.
    box : Box
        Holds the solid; rays are clipped to it.
    pixel : float
        Ray spacing, mm: the leaf length of the walk (features thinner than it may
        be missed, as a pixel would miss them).
    beams : (owner, lo, hi), optional
        Groups of rays walked first as one: ``owner`` (n,) int is each ray's group,
        ``lo``, ``hi`` (g, 3) hold each group's origins. A group proven empty
        spares its rays the walk; otherwise they start where the group's walk stopped.

    Returns
    -------
    hit : (n,) bool
    t : (n,) float
        Ray parameter of the hit (inf where none).
    """
    prog = prepare(shape.tape)
    d = np.asarray(direction, dtype=np.float64)
    t0, t1 = ray_box(origins, d, box)
    if beams is not None:
        owner, blo, bhi = beams
        g = len(blo)
        valid = t0 <= t1
        gt0 = np.full(g, np.inf)
        gt1 = np.full(g, -np.inf)
        np.minimum.at(gt0, owner[valid], t0[valid])
        np.maximum.at(gt1, owner[valid], t1[valid])
        bfound, bstart, _ = _sweep(prog, None, blo, bhi, d, gt0, gt1, pixel * 8)
        start = np.where(bfound, bstart, np.inf)[owner]
        t0 = np.maximum(t0, start)
    found, ta, tb = _sweep(prog, shape.tape, origins, origins, d, t0, t1, pixel)
    t = _bisect(shape.tape, origins, d, found, ta, tb)
    return found, t


def _bisect(tape: Tape, o: _Arr, d: _Arr, found: _Arr, ta: _Arr, tb: _Arr) -> _Arr:
    """Narrow each bracket ``f(ta) < 0 <= f(tb)`` by bisection; returns the inside end."""
    t = np.full(len(found), np.inf)
    idx = np.nonzero(found & (tb > ta))[0]
    exact = found & (tb <= ta)
    t[exact] = tb[exact]
    lo, hi = ta[idx], tb[idx]
    oo = o[idx]
    for _ in range(_BISECT):
        mid = (lo + hi) / 2
        p = oo + mid[:, None] * d
        ins = inside(evaluate_xyz(tape, p[:, 0], p[:, 1], p[:, 2]))
        hi = np.where(ins, mid, hi)
        lo = np.where(ins, lo, mid)
    t[idx] = hi
    return t


@lru_cache(maxsize=16)  # thumbnails render one model at several sizes
def tight_box(shape: Shape, depth: int = 7) -> Box:
    """A box round the solid, from an interval octree ``depth`` levels deep.

    Cells proven outside are dropped level by level, so the box exceeds the
    solid by at most one finest cell (``1 / 2**depth`` of ``shape.bbox``) a side.
    When intervals prove no cell inside (a field they cannot bound, such as one
    that overflows), the undecided cells are sampled at their centres, and a
    solid none of those samples is inside counts as empty, as the slicer finds
    it. ValueError if the solid is unbounded or empty.
    """
    if shape.bbox is None:
        raise ValueError("the model is unbounded: give it a bounding box (Shape.bounded)")
    prog = prepare(shape.tape)
    lo0, hi0 = np.asarray(shape.bbox.lo), np.asarray(shape.bbox.hi)
    lo, size = lo0[None, :], (hi0 - lo0)
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    # Cells proven inside are part of the solid: they bound it as they are.
    kept_lo: list[np.ndarray] = []
    kept_hi: list[np.ndarray] = []
    for level in range(depth + 1):
        hi = lo + size
        s = interval_sign(prog, lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1], lo[:, 2], hi[:, 2])
        kept_lo.append(lo[s > 0])
        kept_hi.append(hi[s > 0])
        lo = lo[s == 0]
        if level == depth or not len(lo) or len(lo) > 250_000:
            kept_lo.append(lo)
            kept_hi.append(lo + size)
            break
        size = size / 2
        lo = (lo[:, None, :] + corners[None, :, :] * size).reshape(-1, 3)
    all_lo, all_hi = np.concatenate(kept_lo), np.concatenate(kept_hi)
    proven = sum(len(k) for k in kept_lo[:-1])
    if len(all_lo) and not proven and not _any_sample_inside(shape, all_lo, all_hi):
        all_lo = all_lo[:0]
    if not len(all_lo):
        raise ValueError("the model is empty: no point of its bounding box is inside")
    return Box.of(all_lo.min(axis=0), all_hi.max(axis=0))


def _any_sample_inside(shape: Shape, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the centre of any cell ``[lo, hi]`` (k, 3) is inside."""
    mid = (lo + hi) / 2
    return bool(inside(evaluate_xyz(shape.tape, mid[:, 0], mid[:, 1], mid[:, 2])).any())
