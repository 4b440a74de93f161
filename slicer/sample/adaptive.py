"""Adaptive layer sampling: interval quadtree, sparse marching squares, refined crossings."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon
from skimage import measure

from frep import jit
from frep.eval_array import evaluate_xyz
from frep.eval_interval import IntervalProgram, interval_sign, prepare
from frep.simplify import (
    POINT_REL,
    Mode,
    group,
    has_choices,
    interval_choices,
    sign_scale,
    worth_it,
)
from frep.tape import Tape
from frep.values import finite_field
from slicer.sample.signfirst import sign_first_samples

__all__ = ["LEAF", "ROOT", "GridSpec", "Leaves", "PlaneSample", "leaf_samples", "link_rings",
           "near_zero", "plane_occupied", "refine_crossings", "sample_adaptive", "settle"]

#: Root tile edge, in cells; tiles of this size are tested first.
ROOT = 64
#: Leaf tile edge, in cells: undecided leaves are sampled point by point.
LEAF = 8
#: Crossings are refined along their cell edge to this fraction of the pitch.
REFINE_TOL = 0.01
#: Iteration cap of the crossing refinement (Illinois regula falsi).
REFINE_ITER = 40
#: Sub-pitch search: boxes are split down to pitch / SUB before point tests, and
#: features found are contoured on a lattice SUB times finer than the pitch.
SUB = 4
#: Children per tile edge in the compiled quadtree (tiles of LEAF * CELL_SPLIT**k cells).
CELL_SPLIT = 4
#: The compiled quadtree is used where the programs two levels down are at most this
#: fraction of the whole (measured at 0.05 mm: colonnade.vm 7x and reptile-relief 6x
#: faster per layer; bear.vm 10% and day-and-night 24% slower, their programs barely
#: shortened).
PROBE_RATIO = 0.6
#: Where value-exact shortening does not pay, sign first (:mod:`slicer.sample.signfirst`)
#: is used if its programs two levels down are at most this fraction of the whole.
SIGN_PROBE_RATIO = 0.6
#: Smallest tile edge (cells) whose program is shortened; smaller tiles keep their parent's.
SHORTEN_MIN_SIZE = 8
#: Most sub-pitch boxes searched per leaf sample (see :func:`_subpitch_leaves`).
SUBPITCH_BUDGET = 2


@dataclass(frozen=True)
class GridSpec:
    """The sample lattice of one plane: sample ``(i, j)`` at ``((i0 + i) p, (j0 + j) p, z)``.

    Aligned to integer multiples of the pitch, as the dense sampler's grid.
    """

    i0: int
    j0: int
    nx: int  # samples per row
    ny: int  # rows
    pitch: float
    z: float

    def x(self, i: np.ndarray) -> np.ndarray:
        """x coordinates of sample columns ``i`` (any shape)."""
        return (self.i0 + np.asarray(i)).astype(np.float64) * self.pitch

    def y(self, j: np.ndarray) -> np.ndarray:
        """y coordinates of sample rows ``j`` (any shape)."""
        return (self.j0 + np.asarray(j)).astype(np.float64) * self.pitch


@dataclass(frozen=True)
class PlaneSample:
    """What the adaptive sampler found on one plane.

    ``rings`` are closed (first point repeated) in millimetres; ``border_inside``
    tells that the solid reaches the lattice's outer samples (a too small box).
    """

    rings: list[np.ndarray]
    evaluated: int
    border_inside: bool
    any_inside: bool
    #: Features thinner than the pitch that no lattice sample saw: solid pieces to
    #: add and hollow pieces to cut, contoured on a lattice SUB times finer.
    add: tuple[Polygon, ...] = ()
    cut: tuple[Polygon, ...] = ()


# ---- marching squares tables ----
# Cell corners a (i, j), b (i+1, j), c (i+1, j+1), d (i, j+1); edges counter-clockwise:
# 0 bottom a->b, 1 right b->c, 2 top c->d, 3 left d->a. A segment enters where the
# counter-clockwise walk leaves the inside and runs to the next crossing edge, so the
# inside lies on its left and saddles join the inside corners (skimage's
# fully_connected="high").

def _tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    start = np.full((16, 2), -1, dtype=np.int64)
    end = np.full((16, 2), -1, dtype=np.int64)
    count = np.zeros(16, dtype=np.int64)
    for case in range(16):
        inside = [(case >> k) & 1 for k in range(4)]  # a, b, c, d
        cross = [inside[k] != inside[(k + 1) % 4] for k in range(4)]
        for k in range(4):
            if inside[k] and not inside[(k + 1) % 4]:
                nxt = next(m % 4 for m in range(k + 1, k + 5) if cross[m % 4])
                start[case, count[case]] = k
                end[case, count[case]] = nxt
                count[case] += 1
    return start, end, count


_SEG_START, _SEG_END, _SEG_COUNT = _tables()


def _edge_ids(ci: np.ndarray, cj: np.ndarray, nx: int) -> np.ndarray:
    """Global ids of the four edges of cells ``(ci, cj)``, shape (n, 4).

    Horizontal edge from sample (i, j) to (i+1, j): ``2 (j nx + i)``; vertical edge
    from (i, j) to (i, j+1): ``2 (j nx + i) + 1``.
    """
    base = 2 * (cj * nx + ci)
    return np.stack((base, 2 * (cj * nx + ci + 1) + 1, 2 * ((cj + 1) * nx + ci), base + 1),
                    axis=1)


def refine_crossings(tape: Tape, grid: GridSpec, edge: np.ndarray, v0: np.ndarray,
                     v1: np.ndarray, tol: float = REFINE_TOL) -> np.ndarray:
    """Points where the field changes sign along lattice edges, to ``tol`` of the pitch.

    Parameters
    ----------
    edge : (n,) int
        Global edge ids (see :func:`_edge_ids`); the edge runs from its lower sample.
    v0, v1 : (n,) float
        Field at the edge's lower and upper sample.

    Returns
    -------
    (n, 2) float
        Crossing points in mm: linear interpolation, then Illinois regula falsi
        with the dense evaluator until the bracket is narrower than ``tol`` pitch.
        Edges whose ends do not straddle the inside/outside boundary keep the
        linear estimate.
    """
    edge = np.asarray(edge, dtype=np.int64)
    vert = (edge & 1).astype(bool)
    k = edge >> 1
    i, j = k % grid.nx, k // grid.nx
    x0, y0 = grid.x(i), grid.y(j)
    x1 = np.where(vert, x0, grid.x(i + 1))
    y1 = np.where(vert, grid.y(j + 1), y0)
    v0 = np.asarray(v0, dtype=np.float64)
    v1 = np.asarray(v1, dtype=np.float64)
    with np.errstate(all="ignore"):
        t = np.clip(np.nan_to_num(v0 / (v0 - v1), nan=0.5), 0.0, 1.0)
    # Bracket in t: ``lo`` keeps the end on v0's side, ``hi`` the other.
    side0 = v0 >= 0
    act = np.flatnonzero((side0 != (v1 >= 0)) & (v0 != 0) & (v1 != 0))
    ta, fa = np.zeros(act.size), v0[act].copy()
    tb, fb = np.ones(act.size), v1[act].copy()
    side = side0[act]
    last = np.zeros(act.size, dtype=np.int8)  # which end moved last, for Illinois
    for _ in range(REFINE_ITER):
        if act.size == 0:
            break
        with np.errstate(all="ignore"):
            tn = tb - fb * (tb - ta) / (fb - fa)
        tn = np.where(np.isfinite(tn) & (tn > ta) & (tn < tb), tn, 0.5 * (ta + tb))
        fn = evaluate_xyz(tape, x0[act] + tn * (x1[act] - x0[act]),
                          y0[act] + tn * (y1[act] - y0[act]), np.full(act.size, grid.z))
        fn = finite_field(fn)
        t[act] = tn
        same_a = (fn >= 0) == side
        # Illinois: halve the stale end's value when the same end moves twice.
        fb = np.where(same_a & (last == 1), fb * 0.5, fb)
        fa = np.where(~same_a & (last == -1), fa * 0.5, fa)
        ta, fa = np.where(same_a, tn, ta), np.where(same_a, fn, fa)
        tb, fb = np.where(same_a, tb, tn), np.where(same_a, fb, fn)
        last = np.where(same_a, 1, -1).astype(np.int8)
        keep = (tb - ta > tol) & (fn != 0)
        act, ta, fa, tb, fb, side, last = (a[keep] for a in (act, ta, fa, tb, fb, side, last))
    return np.column_stack((x0 + t * (x1 - x0), y0 + t * (y1 - y0)))


def _cycle_order(nxt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Order the nodes of a permutation's cycles by pointer jumping (no per-node loop).

    Returns
    -------
    order : (n,) int
        Node indices, cycle after cycle, each cycle in successor order.
    label : (n,) int
        Cycle label (smallest member) of each entry of ``order``.
    """
    n = nxt.size
    lab = np.arange(n)
    p = nxt.copy()
    rounds = max(1, math.ceil(math.log2(max(n, 2)))) + 1
    for _ in range(rounds):
        lab = np.minimum(lab, lab[p])
        p = p[p]
    # Cut each cycle before its leader, then rank by distance to the cut.
    succ = nxt.copy()
    tail = lab[nxt] == nxt  # the node whose successor is its cycle's leader
    succ[tail] = np.flatnonzero(tail)
    dist = np.where(tail, 0, 1)
    p = succ
    for _ in range(rounds):
        dist = dist + dist[p]
        p = p[p]
    order = np.lexsort((-dist, lab))
    return order, lab[order]


def link_rings(start: np.ndarray, end: np.ndarray, pos: np.ndarray) -> list[np.ndarray]:
    """Join oriented segments (edge id to edge id) into closed rings.

    Parameters
    ----------
    start, end : (m,) int
        Edge ids where each segment begins and ends.
    pos : (m, 2) float
        Point of each segment's start edge.

    Returns
    -------
    list of (k + 1, 2) float
        Rings, first point repeated; the inside is on the left.
    """
    if start.size == 0:
        return []
    order = np.argsort(start, kind="stable")
    at = np.searchsorted(start[order], end)
    at = np.minimum(at, start.size - 1)
    if not np.array_equal(start[order][at], end):
        raise ValueError("open contour: a segment ends on an edge no segment starts from")
    nxt = order[at]
    seq, lab = _cycle_order(nxt)
    cuts = np.flatnonzero(np.diff(lab)) + 1
    rings = []
    for part in np.split(seq, cuts):
        if part.size < 3:
            continue
        ring = pos[part]
        rings.append(np.vstack((ring, ring[:1])))
    return rings


@dataclass(frozen=True)
class Leaves:
    """Undecided leaf tiles and the (shortened) program each is evaluated with."""

    ti: np.ndarray  # (n,) int: cell origins
    tj: np.ndarray
    group: np.ndarray  # (n,) int: index into ``tapes``
    tapes: tuple[Tape, ...]

    def groups(self) -> list[tuple[Tape, np.ndarray]]:
        """(tape, indices of its leaves) for every tape in use."""
        order = np.argsort(self.group, kind="stable")
        cuts = np.flatnonzero(np.diff(self.group[order])) + 1
        return [(self.tapes[int(self.group[part[0]])], part)
                for part in np.split(order, cuts) if part.size]


def _start_size(grid: GridSpec, shorten: bool) -> int:
    """Root tile edge: ROOT, or with shortening one tile over the whole lattice, so the
    first programs are shortened where they are longest."""
    size = ROOT
    while shorten and size < max(grid.nx - 1, grid.ny - 1):
        size *= 2
    return size


def _test_tiles(tape: Tape, grid: GridSpec, ti: np.ndarray, tj: np.ndarray, size: int,
                mode: Mode | None) -> tuple[np.ndarray, list[Tape], np.ndarray]:
    """Sign of each tile (1, -1, 0) and the tape index each undecided tile continues with."""
    ncx, ncy = grid.nx - 1, grid.ny - 1
    i1, j1 = np.minimum(ti + size, ncx), np.minimum(tj + size, ncy)
    box = (grid.x(ti), grid.x(i1), grid.y(tj), grid.y(j1), grid.z, grid.z)
    if mode is None or not worth_it(tape):
        return interval_sign(tape, *box), [tape], np.zeros(ti.size, dtype=np.int64)
    lo, hi, choice = interval_choices(tape, *box)
    sign = np.where(lo >= 0, 1, np.where(hi < 0, -1, 0)).astype(np.int8)
    tapes, index = group(tape, choice, mode)
    return sign, tapes, index


def settle(tape: Tape, grid: GridSpec, mode: Mode | None = None,
            ) -> tuple[Leaves, bool, bool, list[tuple[np.ndarray, np.ndarray, int, np.ndarray]]]:
    """Quadtree over the cells; with ``mode``, each tile's program shortened by its intervals.

    Returns
    -------
    leaves : Leaves
        The undecided leaves, cell origins and programs.
    border_inside, any_inside : bool
        Whether a tile proven inside touches the lattice's border, or exists at all.
    decided : list of (ti, tj, size, sign)
        The tiles intervals decided, level by level.
    """
    ncx, ncy = grid.nx - 1, grid.ny - 1
    shorten = mode is not None and worth_it(tape)
    size = _start_size(grid, shorten)
    ti, tj = np.meshgrid(np.arange(0, ncx, size), np.arange(0, ncy, size))
    ti, tj = ti.ravel(), tj.ravel()
    gid = np.zeros(ti.size, dtype=np.int64)
    tapes: tuple[Tape, ...] = (tape,)
    border_inside = any_inside = False
    decided = []
    while True:
        sign = np.zeros(ti.size, dtype=np.int8)
        new_gid = np.zeros(ti.size, dtype=np.int64)
        new_tapes: list[Tape] = []
        for t, part in Leaves(ti, tj, gid, tapes).groups():
            sg, sub, index = _test_tiles(t, grid, ti[part], tj[part], size,
                                         mode if shorten and size >= SHORTEN_MIN_SIZE else None)
            sign[part] = sg
            new_gid[part] = len(new_tapes) + index
            new_tapes.extend(sub)
        i1, j1 = np.minimum(ti + size, ncx), np.minimum(tj + size, ncy)
        at_border = (ti == 0) | (tj == 0) | (i1 == ncx) | (j1 == ncy)
        border_inside |= bool(np.any((sign == 1) & at_border))
        any_inside |= bool(np.any(sign == 1))
        decided.append((ti[sign != 0], tj[sign != 0], size, sign[sign != 0]))
        und = sign == 0
        # One group per distinct program (patterns that shorten alike, or not at all).
        first: dict[int, int] = {}
        remap = np.array([first.setdefault(id(t), len(first)) for t in new_tapes],
                         dtype=np.int64)
        tapes = tuple({id(t): t for t in new_tapes}.values())
        ti, tj, gid = ti[und], tj[und], remap[new_gid[und]] if remap.size else new_gid[und]
        if size <= LEAF or ti.size == 0:
            return Leaves(ti, tj, gid, tapes), border_inside, any_inside, decided
        size //= 2
        ti = np.concatenate((ti, ti + size, ti, ti + size))
        tj = np.concatenate((tj, tj, tj + size, tj + size))
        gid = np.tile(gid, 4)
        keep = (ti < ncx) & (tj < ncy)
        ti, tj, gid = ti[keep], tj[keep], gid[keep]


def leaf_samples(leaves: Leaves, grid: GridSpec,
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Field at every sample of the leaves, each leaf with its own program.

    Returns
    -------
    vals, si, sj : (n, LEAF + 1, LEAF + 1)
        Values (non-finite read as -1, outside) and sample indices, ``[leaf, row, col]``.
    """
    ti, tj = leaves.ti, leaves.tj
    n, side = ti.size, LEAF + 1
    si, sj = _leaf_indices(ti, tj)
    vals = np.empty((n, side, side))
    for tape, part in leaves.groups():
        vals[part] = evaluate_xyz(tape, grid.x(si[part]).ravel(), grid.y(sj[part]).ravel(),
                                  np.full(part.size * side * side, grid.z)
                                  ).reshape(part.size, side, side)
    return finite_field(vals), si, sj


def _leaf_indices(ti: np.ndarray, tj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices (n, LEAF + 1, LEAF + 1) of the leaves at cell origins ``(ti, tj)``."""
    n, side = ti.size, LEAF + 1
    off = np.arange(side)
    si = np.broadcast_to(ti[:, None, None] + off[None, None, :], (n, side, side))
    sj = np.broadcast_to(tj[:, None, None] + off[None, :, None], (n, side, side))
    return si, sj


def _compiled_leaves(tape: Tape, grid: GridSpec,
                     ) -> tuple[Leaves, np.ndarray, bool, bool] | None:
    """The leaves and their samples by the compiled, shortened quadtree
    (:func:`frep.jit.render.sample_cells`), for programs the kernels run that have
    choices; value-exact where that shortens enough, else sign first
    (:mod:`slicer.sample.signfirst`) where that does; None otherwise."""
    if not (has_choices(tape) and jit.enabled() and jit.applies(tape)):
        return None
    from frep.jit.render import sample_cells, shortening_gain
    from frep.jit.ssa import encode_ssa

    prog = encode_ssa(tape)
    if prog is None:
        return None
    at = (grid.i0, grid.j0, grid.nx, grid.ny, grid.pitch, grid.z)
    if shortening_gain(prog, *at, LEAF, CELL_SPLIT) > PROBE_RATIO:
        # Small calls of barely shorter programs: the batched levels are faster.
        return _sign_first(tape, prog, grid) if shortening_gain(
            prog, *at, LEAF, CELL_SPLIT, sign_mode=True) <= SIGN_PROBE_RATIO else None
    got = sample_cells(prog, *at, LEAF, CELL_SPLIT)
    if got is None:
        return None
    ti, tj, raw, pending, border_inside, any_inside = got
    leaves = Leaves(ti, tj, np.zeros(ti.size, dtype=np.int64), (tape,))
    if pending.any():  # one batch with the whole program
        rest = Leaves(ti[pending], tj[pending], np.zeros(int(pending.sum()), dtype=np.int64),
                      (tape,))
        raw[pending] = leaf_samples(rest, grid)[0]
    return leaves, finite_field(raw), border_inside, any_inside


def _sign_first(tape: Tape, prog, grid: GridSpec) -> tuple[Leaves, np.ndarray, bool, bool] | None:
    got = sign_first_samples(tape, prog, grid, LEAF, CELL_SPLIT)
    if got is None:
        return None
    ti, tj, vals, border_inside, any_inside = got
    return Leaves(ti, tj, np.zeros(ti.size, dtype=np.int64), (tape,)), vals, border_inside, \
        any_inside


def near_zero(tape: Tape, grid: GridSpec) -> float:
    """Below this magnitude a sign-shortened value's sign is left to the whole program
    (:data:`frep.simplify.POINT_REL` of the R-functions' arguments over the plane)."""
    return float(POINT_REL * sign_scale(tape, grid.x(0), grid.x(grid.nx - 1), grid.y(0),
                                        grid.y(grid.ny - 1), grid.z, grid.z))


def plane_occupied(tape: Tape, grid: GridSpec, mode: Mode | None = None) -> bool:
    """Whether any lattice sample of the plane is inside; intervals settle most tiles.

    With ``mode``, tiles are evaluated with programs shortened by their intervals
    (:mod:`frep.simplify`); the answer is the same. Long programs the compiled kernels
    run take the compiled tile tree (:mod:`frep.jit.render`), shortened by sign.
    """
    if worth_it(tape) and jit.enabled() and jit.applies(tape):
        from frep.jit.render import any_inside as compiled_any_inside
        from frep.jit.ssa import encode_ssa

        prog = encode_ssa(tape)
        if prog is not None:
            near = near_zero(tape, grid)  # none finite: value-exact shortening only
            return compiled_any_inside(prog, grid.i0, grid.j0, grid.nx, grid.ny, grid.pitch,
                                       grid.z, math.isfinite(near), near)
    leaves, _, any_inside, _ = settle(tape, grid, mode)
    if any_inside:
        return True
    if leaves.ti.size == 0:
        return False
    vals, si, sj = leaf_samples(leaves, grid)
    return bool(np.any((vals >= 0) & (si < grid.nx) & (sj < grid.ny)))


def sample_adaptive(tape: Tape, grid: GridSpec, tol: float = REFINE_TOL,
                    subpitch: bool = True, shorten: bool = True) -> PlaneSample:
    """Contours of one plane, sampling only where intervals cannot settle the sign.

    ``rings`` equal marching squares over the full lattice
    (``fully_connected="high"``), with crossings refined by :func:`refine_crossings`.
    With ``subpitch``, leaves whose samples all agree but whose interval does not
    are searched below the pitch, and what is found goes to ``add`` / ``cut``.
    With ``shorten``, long programs are shortened per tile where intervals decide
    a min, max or select (:mod:`frep.simplify`, value-exact), or where that gains
    little, R-function unions and intersections by sign first
    (:mod:`slicer.sample.signfirst`): the same rings.
    """
    fast = _compiled_leaves(tape, grid) if shorten else None
    if fast is not None:
        leaves, vals, border_inside, any_inside = fast
    else:
        leaves, border_inside, any_inside, _ = settle(tape, grid, "exact" if shorten else None)
    ti, tj = leaves.ti, leaves.tj
    if ti.size == 0:
        return PlaneSample([], 0, border_inside, any_inside)
    if fast is not None:
        si, sj = _leaf_indices(ti, tj)
    else:
        vals, si, sj = leaf_samples(leaves, grid)
    real = (si < grid.nx) & (sj < grid.ny)
    inside = (vals >= 0) & real
    on_border = real & ((si == 0) | (sj == 0) | (si == grid.nx - 1) | (sj == grid.ny - 1))
    border_inside |= bool(np.any(inside & on_border))
    any_inside |= bool(inside.any())
    if border_inside:
        # The solid runs off the lattice, so its contours do not close: the caller
        # refuses the plane (the bounding box is too small), there is nothing to link.
        return PlaneSample([], int(vals.size), border_inside, any_inside)
    # Cells: corner a at [.., :-1, :-1]; only cells inside the lattice count.
    a, b = inside[:, :-1, :-1], inside[:, :-1, 1:]
    c, d = inside[:, 1:, 1:], inside[:, 1:, :-1]
    case = (a.astype(np.int64) | b.astype(np.int64) << 1 | c.astype(np.int64) << 2
            | d.astype(np.int64) << 3)
    cell_real = (si[:, :-1, :-1] < grid.nx - 1) & (sj[:, :-1, :-1] < grid.ny - 1)
    active = (case != 0) & (case != 15) & cell_real
    leaf, rr, cc = np.nonzero(active)
    cases = case[leaf, rr, cc]
    ci, cj = ti[leaf] + cc, tj[leaf] + rr
    ids = _edge_ids(ci, cj, grid.nx)  # (m, 4)
    va, vb = vals[leaf, rr, cc], vals[leaf, rr, cc + 1]
    vc, vd = vals[leaf, rr + 1, cc + 1], vals[leaf, rr + 1, cc]
    # Edge values from the edge's lower sample to its upper one.
    e_v0 = np.stack((va, vb, vd, va), axis=1)
    e_v1 = np.stack((vb, vc, vc, vd), axis=1)
    starts, ends, where = [], [], []
    for s in range(2):
        rows = np.flatnonzero(_SEG_COUNT[cases] > s)
        k = _SEG_START[cases[rows], s]
        starts.append(ids[rows, k])
        ends.append(ids[rows, _SEG_END[cases[rows], s]])
        where.append(4 * rows + k)
    start, end = np.concatenate(starts), np.concatenate(ends)
    # Every crossing edge starts a segment: refine each once, from its first cell.
    uniq, first = np.unique(start, return_index=True)
    at = np.concatenate(where)[first]
    pts = np.empty((uniq.size, 2))
    owner = leaves.group[leaf[at // 4]]  # the program of each crossing's leaf
    sub = Leaves(uniq, uniq, owner, leaves.tapes)
    for t, part in sub.groups():
        pts[part] = refine_crossings(t, grid, uniq[part], e_v0.ravel()[at[part]],
                                     e_v1.ravel()[at[part]], tol)
    pos = pts[np.searchsorted(uniq, start)]
    rings = link_rings(start, end, pos)
    add: list[Polygon] = []
    cut: list[Polygon] = []
    extra = 0
    if subpitch:
        real_in = np.where(real, inside, False).reshape(inside.shape[0], -1)
        real_out = np.where(real, ~inside, False).reshape(inside.shape[0], -1)
        uniform_out = ~real_in.any(axis=1)
        uniform_in = ~real_out.any(axis=1)
        for want, sign, pieces in ((uniform_out, -1, add), (uniform_in, 1, cut)):
            for t, part in leaves.groups():
                sel = part[want[part]]
                if sel.size:
                    found, count = _subpitch_leaves(prepare(t), grid, ti[sel], tj[sel], sign)
                    extra += count
                    pieces.extend(_fine_pieces(t, grid, ti[sel][found], tj[sel][found],
                                               negate=sign > 0))
    return PlaneSample(rings, int(vals.size) + extra, border_inside, any_inside | bool(add),
                       tuple(add), tuple(cut))


def _subpitch_leaves(prog: IntervalProgram, grid: GridSpec, ti: np.ndarray, tj: np.ndarray,
                     sign: int) -> tuple[np.ndarray, int]:
    """Which leaves, all of whose samples have ``sign``, hide the other sign between samples.

    Boxes that intervals cannot prove to have ``sign`` are split down to
    pitch / SUB; their centres are then evaluated. Where intervals prove nothing
    (a field they cannot bound), splitting stops once the boxes outnumber
    SUBPITCH_BUDGET times the leaves' own samples: the search then costs a few
    lattices, not SUB squared of them.

    Returns
    -------
    found : (k,) int
        Indices into ``ti`` of the leaves where a point of the other sign was found.
    evaluated : int
        Points evaluated.
    """
    p = grid.pitch
    ncx, ncy = grid.nx - 1, grid.ny - 1
    owner = np.arange(ti.size)
    x0, y0 = grid.x(ti), grid.y(tj)
    x1, y1 = grid.x(np.minimum(ti + LEAF, ncx)), grid.y(np.minimum(tj + LEAF, ncy))
    size = LEAF * p
    most = SUBPITCH_BUDGET * ti.size * (LEAF + 1) ** 2
    while True:
        last = size <= p / SUB
        # A box an interval decides has its points' sign, so where the next level is
        # the last and cannot be cut short by the budget, the centres of all its boxes
        # give the same leaves as intervals here and there: a point costs a few times
        # less than an interval on the long programs that get this far.
        if last or (size / 2 <= p / SUB and 4 * owner.size <= most):
            if not last:
                owner, x0, y0, x1, y1 = _quarters(owner, x0, y0, x1, y1)
            cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            v = evaluate_xyz(prog.tape, cx, cy, np.full(cx.size, grid.z))
            other = (finite_field(v) >= 0) != (sign > 0)
            return np.unique(owner[other]).astype(np.int64), int(cx.size)
        sg = interval_sign(prog, x0, x1, y0, y1, grid.z, grid.z)
        hit = sg == -sign
        if not np.any(sg != sign) or 4 * np.count_nonzero(sg != sign) > most:
            break
        keep = sg != sign
        owner, x0, y0, x1, y1 = _quarters(*(a[keep] for a in (owner, x0, y0, x1, y1)))
        size /= 2
    undecided = sg == 0
    cx, cy = 0.5 * (x0 + x1)[undecided], 0.5 * (y0 + y1)[undecided]
    v = evaluate_xyz(prog.tape, cx, cy, np.full(cx.size, grid.z))
    other = (finite_field(v) >= 0) != (sign > 0)
    found = np.union1d(owner[hit], owner[undecided][other])
    return found.astype(np.int64), int(cx.size)


def _quarters(owner: np.ndarray, x0: np.ndarray, y0: np.ndarray, x1: np.ndarray,
              y1: np.ndarray) -> tuple[np.ndarray, ...]:
    """Each box ``[x0, x1] x [y0, y1]`` split in four, with its owner repeated."""
    xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return (np.tile(owner, 4), np.concatenate((x0, xm, x0, xm)), np.concatenate((y0, y0, ym, ym)),
            np.concatenate((xm, x1, xm, x1)), np.concatenate((ym, ym, y1, y1)))


def _fine_pieces(tape: Tape, grid: GridSpec, ti: np.ndarray, tj: np.ndarray,
                 negate: bool) -> list[Polygon]:
    """Regions of one sign inside each leaf, contoured on a lattice SUB times finer."""
    pieces: list[Polygon] = []
    n = LEAF * SUB + 1
    step = grid.pitch / SUB
    k = np.arange(n)
    for i, j in zip(ti.tolist(), tj.tolist(), strict=True):
        xs = grid.x(i) + k * step
        ys = grid.y(j) + k * step
        gx, gy = np.meshgrid(xs, ys)
        v = evaluate_xyz(tape, gx.ravel(), gy.ravel(), np.full(gx.size, grid.z)).reshape(n, n)
        v = finite_field(v)
        v = -v if negate else v
        # A frame outside the leaf closes every ring; neighbouring leaves' pieces overlap.
        pad = np.pad(np.where(v == 0, np.finfo(np.float64).tiny, v), 1, constant_values=-1.0)
        for c in measure.find_contours(pad, 0.0, fully_connected="high"):
            if len(c) >= 4:
                poly = Polygon(np.column_stack((xs[0] + (c[:, 1] - 1) * step,
                                                ys[0] + (c[:, 0] - 1) * step)))
                if poly.is_valid and poly.area > 0:
                    pieces.append(poly)
    return pieces
