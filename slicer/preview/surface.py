"""Rays' first hits on a function's surface, bracketed by the sampled planes they cross."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frep.eval_array import evaluate_xyz
from frep.tape import Tape
from frep.values import inside
from slicer.preview.render import facing_unit

__all__ = ["MOVES", "Hits", "depth_normals", "surface_hits", "surface_normals", "window_hits"]

_Arr = np.ndarray
#: Planes a bracket may move up or down when the layers' answer was off (an edge the
#: polygons cut, a ray that only grazes the region it was given).
MOVES = 2
#: Most regula falsi steps (Illinois) a ray takes; it stops once the field over the
#: bracket's slope puts the root within the tolerance (one step on most smooth surfaces).
_STEPS = 4


@dataclass(frozen=True)
class Hits:
    """Rays' hits: ``hit`` (n,) bool; ``t`` (n,) the ray parameter (inf where none);
    ``f`` (n,) the field there (about 0, for differences from it)."""

    hit: _Arr
    t: _Arr
    f: _Arr


def surface_hits(tape: Tape, origins: _Arr, d: _Arr, levels: _Arr, first: _Arr,
                 tol: float) -> Hits:
    """Where rays first meet the solid, each between two sampled planes.

    Parameters
    ----------
    tape : Tape
        The solid's field (``>= 0`` inside).
    origins : (n, 3) float
        Ray origins, mm; rays go along ``d`` (3,), a unit vector pointing down.
    levels : (m,) float
        Plane heights, mm, rising; the first and last bound the solid below and above.
    first : (n,) int
        Per ray, the index in ``levels`` of the highest plane where it is thought
        inside (1 .. m-2): the surface should lie between it and the next one up.
    tol : float
        Depth precision wanted, mm.

    Returns
    -------
    Hits
        ``hit`` where a bracket held a sign change (after at most :data:`MOVES` moves).
    """
    n = len(origins)
    oz = origins[:, 2]
    at = lambda lvl: (levels[lvl] - oz[idx]) / d[2]  # noqa: E731
    idx = np.arange(n)
    up_l = np.asarray(first) + 1
    dn_l = np.asarray(first).copy()
    ta, tb = at(up_l), at(dn_l)
    both = _field(tape, np.concatenate([origins, origins]), d, np.concatenate([ta, tb]))
    fa, fb = both[:n], both[n:]
    for _ in range(MOVES):
        # Inside already at the upper plane: the surface is higher; outside at both: lower.
        up = inside(fa) & (up_l < len(levels) - 1)
        down = ~inside(fa) & ~inside(fb) & (dn_l > 0)
        if not (up.any() or down.any()):
            break
        dn_l = np.where(up, up_l, np.where(down, dn_l - 1, dn_l))
        up_l = np.where(up, up_l + 1, np.where(down, up_l - 1, up_l))
        tb = np.where(up, ta, tb)
        fb = np.where(up, fa, fb)
        ta = np.where(down, tb, ta)
        fa = np.where(down, fb, fa)
        for moved, lvl, t_end, f_end in ((up, up_l, ta, fa), (down, dn_l, tb, fb)):
            k = np.nonzero(moved)[0]
            t_end[k] = (levels[lvl[k]] - oz[k]) / d[2]
            f_end[k] = _field(tape, origins[k], d, t_end[k])
    # Still inside at the top plane: the solid reaches it there; take it as the hit.
    hit = inside(fb) & ~inside(fa)
    at_top = inside(fa)
    out = Hits(hit | at_top, np.full(n, np.inf), np.zeros(n))
    out.t[at_top], out.f[at_top] = ta[at_top], fa[at_top]
    k = np.nonzero(hit)[0]
    out.t[k], out.f[k] = _illinois(tape, origins[k], d, ta[k], tb[k], fa[k], fb[k], tol)
    return out


def _field(tape: Tape, o: _Arr, d: _Arr, t: _Arr) -> _Arr:
    """The field at ``o + t d`` (per ray)."""
    return evaluate_xyz(tape, o[:, 0] + t * d[0], o[:, 1] + t * d[1], o[:, 2] + t * d[2])


def _illinois(tape: Tape, o: _Arr, d: _Arr, ta: _Arr, tb: _Arr, fa: _Arr, fb: _Arr,
              tol: float) -> tuple[_Arr, _Arr]:
    """Narrow brackets ``f(ta) < 0 <= f(tb)`` by regula falsi, halving the weight of an end
    kept twice (the Illinois rule, so a curved field cannot pin one end).

    Returns the last point evaluated on each ray and the field there.
    """
    t, f = tb.copy(), fb.copy()
    live = np.arange(len(ta))
    side = np.zeros(len(ta), dtype=np.int8)  # which end the last step kept: -1 a, +1 b
    for _ in range(_STEPS):
        if not live.size:
            break
        a, b, va, vb = ta[live], tb[live], fa[live], fb[live]
        ok = np.isfinite(va) & np.isfinite(vb) & (vb > va)
        with np.errstate(invalid="ignore", divide="ignore"):
            guess = np.where(ok, a + (b - a) * (-va / np.where(ok, vb - va, 1.0)), (a + b) / 2)
        # Keep strictly inside the bracket so it always shrinks.
        span = b - a
        guess = np.clip(guess, a + 1e-3 * span, b - 1e-3 * span)
        vg = _field(tape, o[live], d, guess)
        ins = inside(vg)
        kept = side[live]
        # The inside end moves: the outside one was kept; halve its value if kept twice.
        fa_new = np.where(ins & (kept == -1), va / 2, va)
        fb_new = np.where(~ins & (kept == 1), vb / 2, vb)
        ta[live] = np.where(ins, a, guess)
        fa[live] = np.where(ins, fa_new, vg)
        tb[live] = np.where(ins, guess, b)
        fb[live] = np.where(ins, vg, fb_new)
        side[live] = np.where(ins, -1, 1)
        # How far the root may still be: the field over the bracket's secant slope.
        with np.errstate(invalid="ignore", divide="ignore"):
            left = np.abs(vg) * span / np.abs(vb - va)
        t[live], f[live] = guess, vg
        live = live[~(left <= tol)]
    return t, f


def surface_normals(tape: Tape, pts: _Arr, f: _Arr, frame: tuple[_Arr, _Arr, _Arr],
                    h: float) -> _Arr:
    """Outward unit normals (n, 3) at surface points ``pts`` (n, 3) with field ``f`` (n,),
    facing the viewer.

    Minus the gradient, by forward differences of step ``h`` (mm) from the field
    at the hit along the camera's ``frame`` (direction, right, up). Where the gradient
    vanishes or is not finite the normal faces the viewer (``-direction``).
    """
    if not len(pts):
        return np.zeros((0, 3))
    d, right, up = (np.asarray(v, dtype=float) for v in frame)
    q = np.concatenate([pts + h * d, pts + h * right, pts + h * up])
    fq = evaluate_xyz(tape, q[:, 0], q[:, 1], q[:, 2]).reshape(3, -1)
    g = sum(((fq[k] - f) / h)[:, None] * axis for k, axis in enumerate((d, right, up)))
    return facing_unit(-g, d)

def window_hits(tape: Tape, origins: _Arr, d: _Arr, t0: _Arr, t1: _Arr, step: float,
                tol: float) -> Hits:
    """The first inside point of each ray's window ``[t0, t1]``, sampled every ``step`` mm
    at most, narrowed to the surface; for rays whose planes missed a thin part.

    A window that starts inside gives its start.
    """
    n = len(origins)
    count = max(2, int(np.ceil(float(np.max(t1 - t0, initial=0.0)) / step)) + 1)
    ts = t0[:, None] + (t1 - t0)[:, None] * np.linspace(0.0, 1.0, count)[None, :]
    p = origins[:, None, :] + ts[..., None] * d
    fs = evaluate_xyz(tape, p[..., 0].ravel(), p[..., 1].ravel(), p[..., 2].ravel())
    fs = fs.reshape(n, count)
    ins = inside(fs)
    hit = ins.any(axis=1)
    j = np.argmax(ins, axis=1)
    out = Hits(hit, np.full(n, np.inf), np.zeros(n))
    start = hit & (j == 0)
    out.t[start], out.f[start] = ts[start, 0], fs[start, 0]
    k = np.nonzero(hit & (j > 0))[0]
    jk = j[k]
    out.t[k], out.f[k] = _illinois(tape, origins[k], d, ts[k, jk - 1].copy(),
                                   ts[k, jk].copy(), fs[k, jk - 1].copy(), fs[k, jk].copy(),
                                   tol)
    return out


def depth_normals(depth: _Arr, ids: _Arr, frame: tuple[_Arr, _Arr, _Arr], spacing: float,
                  jump: float) -> tuple[_Arr, _Arr]:
    """Unit normals from the hits themselves: the plane through neighbouring hit points.

    The hits lie on the exact surface, so the chord between a sample's two
    neighbours (one sample each side, along the rows and the columns) is a
    tangent to it, smoothed over a sample as a difference of that step would be.
    A side whose depth differs by more than ``jump`` (mm) lies on another surface
    and is left out (a one-sided chord).

    Parameters
    ----------
    depth : (h, w) float
        Ray parameter of each sample's hit, mm; inf where none.
    ids : (k,) int
        The samples wanted, as flat indices (row by row).
    frame : (3,) float each
        The camera's direction, right and up.
    spacing : float
        Distance between neighbouring rays, mm.

    Returns
    -------
    normals : (k, 3) float
        Facing the viewer; meaningless where ``ok`` is false.
    ok : (k,) bool
        Samples with a neighbour on the same surface along both image axes.
    """
    d, right, up = (np.asarray(v, dtype=float) for v in frame)
    h, w = depth.shape
    pad = np.pad(depth, 1, constant_values=np.inf).reshape(-1)
    row, col = np.divmod(np.asarray(ids, dtype=np.int64), w)
    at = (row + 1) * (w + 2) + col + 1  # the samples in the padded image
    here = pad[at]

    def slope(ahead: _Arr, behind: _Arr) -> tuple[_Arr, _Arr]:
        """Depth change per ray spacing towards ``ahead``, central where both sides count."""
        with np.errstate(invalid="ignore"):
            fa = np.abs(ahead - here) <= jump
            fb = np.abs(here - behind) <= jump
            out = np.where(fa & fb, (ahead - behind) / 2,
                           np.where(fa, ahead - here, np.where(fb, here - behind, 0.0)))
        return out / spacing, fa | fb

    sc, okc = slope(pad[at + 1], pad[at - 1])  # along ``right``
    sr, okr = slope(pad[at - (w + 2)], pad[at + (w + 2)])  # along ``up`` (rows run down)
    # Tangents right + sc d and up + sr d; their cross product, facing the viewer.
    tc = right + sc[:, None] * d
    tr = up + sr[:, None] * d
    n = np.stack([tc[:, 1] * tr[:, 2] - tc[:, 2] * tr[:, 1],
                  tc[:, 2] * tr[:, 0] - tc[:, 0] * tr[:, 2],
                  tc[:, 0] * tr[:, 1] - tc[:, 1] * tr[:, 0]], axis=1)
    n /= np.maximum(np.sqrt((n * n).sum(axis=1)), 1e-12)[:, None]
    n[n @ d > 0] *= -1
    return n, okc & okr & np.isfinite(here)
