"""Compiled tile tree over one plane: each tile's program shortened by its intervals (numba).

A tile's four children are bounded in one interval call that also records which
side of each min, max, R-function and select decides them; an undecided child
continues with its program shortened (:func:`shorten`), down to leaves sampled
point by point. The choice codes are those of :mod:`frep.simplify`.

These kernels inline the dense and interval interpreters: numba's cache, which checks
only this file, lives in a directory named by all the kernels' sources
(:mod:`frep.jit.cachedir`), so editing any of them starts it afresh.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from frep.jit import cachedir  # noqa: F401  (before any @njit: where numba caches)
from frep.jit.dense import run_dense, run_dense_into
from frep.jit.interval import run_interval, run_interval_into
from frep.jit.opcodes import (
    ADDC,
    COPY,
    KEEP_A,
    MAX,
    MIN,
    NDIV,
    NEG,
    POWC,
    R_INTER,
    R_UNION,
    SELECT,
    SIGN,
    SIGN_A,
    VAR,
)

__all__ = ["LEAF", "SPLIT", "any_inside", "render_signs", "sample_cells", "shorten",
           "shortening_gain"]

#: Leaf tile edge in samples, sampled point by point, and children per tile edge:
#: prospero.vm at 1024^2 took 35 ms CPU with 16 and 4, 45 ms with 16 and 2, 47 ms with
#: 8 and 4, 58 ms with 8 and 8 (the interval kernel's cost per instruction and call
#: against the dense kernel's per point).
LEAF = 16
SPLIT = 4


@njit(cache=True, inline="always")
def _arity(op: int) -> int:
    if op == VAR:
        return 0
    if op == SELECT or op == NDIV:
        return 3
    if op == COPY or NEG <= op <= SIGN or ADDC <= op <= POWC:
        return 1
    return 2


#: Arguments of each opcode (:func:`_arity`), for loops without a branch per row.
_ARITY = np.array([_arity.py_func(op) for op in range(64)], dtype=np.int64)


@njit(cache=True)
def _sign_safe(code: np.ndarray, nregs: int, out: int, reached: np.ndarray,
               blocked: np.ndarray, safe: np.ndarray) -> None:
    """Mark in ``safe`` the registers whose value reaches the output only through
    sign-preserving ops (``reached``, ``blocked``: scratch of at least ``nregs``)."""
    reached[:nregs] = False
    blocked[:nregs] = False
    for r in range(code.shape[0] - 1, -1, -1):  # every reader of a register comes after it
        op, d = code[r, 0], code[r, 1]
        s = d == out or (reached[d] and not blocked[d])
        safe[d] = s
        for q in range(_arity(op)):
            a = code[r, 2 + q]
            through = op == NEG or op == COPY or op == MIN or op == MAX or op == R_UNION \
                or op == R_INTER or (op == SELECT and q > 0)
            if s and through:
                reached[a] = True
            else:
                blocked[a] = True


@njit(cache=True)
def _shorten_into(code, value, const_val, nregs, out, choice, col, sign_mode, safe, live, alias,
                  newreg, keep, code2, value2, cval2):
    """:func:`shorten` into ``code2``, ``value2``, ``cval2`` (room for the whole program):
    returns (rows, constants, out). ``live``, ``alias``, ``newreg`` (at least ``nregs``)
    and ``keep`` (rows) are scratch; ``safe`` is :func:`_sign_safe`'s, read in sign mode.

    The backward pass lists the rows kept, so the forward pass renumbers only those: at
    the leaves most rows of the parent's program are dropped."""
    k, nc = code.shape[0], const_val.shape[0]
    live[:nregs] = False
    live[out] = True
    nk = 0
    for r in range(k - 1, -1, -1):  # every reader of a register comes after it
        d = code[r, 1]
        if not live[d]:
            continue
        c = choice[r, col]
        if c >= SIGN_A:
            c = c - (SIGN_A - KEEP_A) if sign_mode and safe[d] else 0
        if c != 0:  # a taken choice: its register is the one it takes
            src = code[r, 2 + c] if code[r, 0] == SELECT else code[r, 1 + c]
            alias[d] = src
            live[src] = True
        else:
            alias[d] = d
            keep[nk] = r
            nk += 1
            # Unrolled over the three operand slots, unused ones masked: a loop over the
            # row's arity would mispredict its exit on most rows (the ops are mixed).
            ar = _ARITY[code[r, 0]]
            live[code[r, 2]] |= ar > 0
            live[code[r, 3]] |= ar > 1
            live[code[r, 4]] |= ar > 2
    nc2 = 0
    for g in range(nc):
        if live[g]:
            alias[g] = g
            newreg[g] = nc2
            cval2[nc2] = const_val[g]
            nc2 += 1
    for j in range(nk):
        r = keep[nk - 1 - j]
        op = code[r, 0]
        newreg[code[r, 1]] = nc2 + j
        code2[j, 0], code2[j, 1] = op, nc2 + j
        code2[j, 2], code2[j, 3], code2[j, 4] = 0, 0, 0
        for q in range(_arity(op)):
            a = code[r, 2 + q]
            while alias[a] != a:  # chains of taken choices end at a kept row or constant
                a = alias[a]
            code2[j, 2 + q] = newreg[a]
        value2[j] = value[r]
    a = out
    while alias[a] != a:
        a = alias[a]
    return nk, nc2, newreg[a]


@njit(cache=True)
def shorten(code: np.ndarray, value: np.ndarray, const_val: np.ndarray, nregs: int, out: int,
            choice: np.ndarray, col: int, sign_mode: bool):
    """The single-assignment program with the choices ``choice[:, col]`` taken and dead rows
    and constants dropped, renumbered: (code, value, const_reg, const_val, nregs, out).

    One backward pass finds what reaches the output, a taken choice passing its register
    on to the argument it takes; one forward pass renumbers what is kept."""
    k, nc = code.shape[0], const_val.shape[0]
    safe = np.zeros(nregs, dtype=np.bool_)
    if sign_mode:
        _sign_safe(code, nregs, out, np.empty(nregs, dtype=np.bool_),
                   np.empty(nregs, dtype=np.bool_), safe)
    code2, value2, cval2 = np.zeros((k, 5), dtype=np.int64), np.empty(k), np.empty(nc)
    k2, nc2, out2 = _shorten_into(code, value, const_val, nregs, out, choice, col, sign_mode,
                                  safe, np.empty(nregs, dtype=np.bool_),
                                  np.empty(nregs, dtype=np.int64),
                                  np.empty(nregs, dtype=np.int64), np.empty(k, dtype=np.int64),
                                  code2, value2, cval2)
    return code2[:k2], value2[:k2], np.arange(nc2), cval2[:nc2], max(nc2 + k2, 1), out2


def _workspace(prog, size: int, split: int, boxes: int, points: int) -> tuple:
    """Buffers the tile tree reuses instead of allocating per tile: per level (a tile's
    children's programs are needed only while its subtree runs) the shortened program,
    the children's choices and the program's sign-safe registers; shared, the scratch of
    :func:`_shorten_into`, the interval registers and the leaves' dense registers."""
    levels = 1
    while size > 1:
        size //= split
        levels += 1
    k, nc, nregs = prog.code.shape[0], prog.const_val.shape[0], prog.nregs
    rows, consts = max(k, 1), max(nc, 1)
    return (np.zeros((levels, rows, 5), dtype=np.int64), np.zeros((levels, rows)),
            np.zeros((levels, consts)), np.zeros((levels, rows, boxes), dtype=np.int8),
            np.zeros((levels, nregs), dtype=np.bool_), np.zeros((3, nregs), dtype=np.bool_),
            np.zeros((2, nregs), dtype=np.int64), np.zeros(rows, dtype=np.int64),
            np.zeros((nregs, boxes)), np.zeros((nregs, boxes)),
            np.zeros((nregs, boxes), dtype=np.bool_), np.empty((nregs, points)),
            np.zeros((4, points)), np.arange(consts))


@njit(cache=True)
def _shorten_child(code, value, cval, nregs, out, choice, c, sign_mode, level, ws):
    """Child ``c``'s program, shortened into level ``level``'s buffers of ``ws``:
    (code, value, const_reg, const_val, nregs, out)."""
    codes, values, cvals, _, safes, flags, regs, keep = ws[:8]
    k2, nc2, out2 = _shorten_into(code, value, cval, nregs, out, choice, c, sign_mode,
                                  safes[level], flags[0], regs[0], regs[1], keep, codes[level],
                                  values[level], cvals[level])
    return (codes[level, :k2], values[level, :k2], ws[13][:nc2], cvals[level, :nc2],
            max(nc2 + k2, 1), out2)


@njit(cache=True)
def _children_bounds(code, value, creg, cval, out, box, level, sign_mode, nregs, ws):
    """Bounds and choices of the children ``box`` (6, n) with this level's program; in
    sign mode also its sign-safe registers (:func:`_sign_safe`)."""
    n = box.shape[1]
    lo, hi = np.empty(n), np.empty(n)
    choice = ws[3][level, :code.shape[0]]
    choice[:, :] = 0
    run_interval_into(code, value, creg, cval, out, box, lo, hi, choice, ws[8], ws[9], ws[10])
    if sign_mode:
        _sign_safe(code, nregs, out, ws[5][1], ws[5][2], ws[4][level])
    return lo, hi, choice


@njit(cache=True, inline="always")
def _inside(lo: float, near: float) -> bool:
    """Whether a tile's lower bound proves it inside; with sign mode's ``near`` >= 0, only
    more than ``near`` from 0 (a sign-shortened program's bound near 0 proves nothing)."""
    return lo >= 0 if near < 0 else lo > near


@njit(cache=True, inline="always")
def _outside(hi: float, near: float) -> bool:
    """Whether a tile's upper bound proves it outside (see :func:`_inside`)."""
    return hi < 0 if near < 0 else hi < -near


@njit(cache=True)
def _margin(nears: np.ndarray, block: int, i0: int, j0: int, size: int) -> float:
    """The largest of ``nears`` over the blocks of ``block`` cells that tile
    ``[i0, i0 + size]^2`` meets (its last sample may start the next block)."""
    nby, nbx = nears.shape
    b0, b1 = min(i0 // block, nbx - 1), min((i0 + size - 1) // block, nbx - 1)
    c0, c1 = min(j0 // block, nby - 1), min((j0 + size - 1) // block, nby - 1)
    m = -1.0
    for bj in range(c0, c1 + 1):
        for bi in range(b0, b1 + 1):
            m = max(m, nears[bj, bi])
    return m


def _nears(nears, sign_mode: bool) -> np.ndarray:
    """Margins for :func:`_cells`: none (-1) outside sign mode; infinite if none given."""
    if not sign_mode:
        return np.full((1, 1), -1.0)
    if nears is None:
        return np.full((1, 1), math.inf)
    return np.ascontiguousarray(nears, dtype=np.float64)


@njit(cache=True)
def _leaf(code, value, creg, cval, out, i0, j0, i1, j1, gi0, gj0, pitch, z, img, root, near, ws):
    """Samples ``[i0, i1) x [j0, j1)`` into ``img``. Values of the shortened program with
    magnitude at most ``near`` (or not finite) are taken again from the ``root`` program:
    a sign-shortened program's sign is the root's only away from 0 (rounding)."""
    m = (i1 - i0) * (j1 - j0)
    pts = ws[12]
    x, y, zz, v = pts[0, :m], pts[1, :m], pts[2, :m], pts[3, :m]
    p = 0
    for j in range(j0, j1):
        for i in range(i0, i1):
            x[p], y[p], zz[p] = (gi0 + i) * pitch, (gj0 + j) * pitch, z
            p += 1
    run_dense_into(code, value, creg, cval, out, x, y, zz, v, ws[11])
    if near >= 0 and code.shape[0] != root[0].shape[0]:
        redo = np.flatnonzero(~(np.abs(v) > near))
        if redo.size:
            v2 = np.empty(redo.size)
            run_dense(root[0], root[1], root[2], root[3], root[4], root[5], x[redo], y[redo],
                      zz[redo], v2)
            v[redo] = v2
    p = 0
    found = 0
    for j in range(j0, j1):
        for i in range(i0, i1):
            img[j, i] = v[p] >= 0 and v[p] < math.inf  # NaN and infinities: outside
            found |= img[j, i]
            p += 1
    return found


@njit(cache=True)
def _tile(code, value, creg, cval, nregs, out, level, i0, j0, size, gi0, gj0, pitch, z, img,
          sign_mode, leaf, split, long_leaf, stop, root, near, ws):
    ny, nx = img.shape
    if size <= leaf and (code.shape[0] <= long_leaf or size <= split):
        return _leaf(code, value, creg, cval, out, i0, j0, min(i0 + size, nx),
                     min(j0 + size, ny), gi0, gj0, pitch, z, img, root, near, ws)
    half = size // split
    ci = np.empty(split * split, dtype=np.int64)
    cj = np.empty(split * split, dtype=np.int64)
    n = 0
    for dj in range(0, size, half):
        for di in range(0, size, half):
            if i0 + di < nx and j0 + dj < ny:
                ci[n], cj[n] = i0 + di, j0 + dj
                n += 1
    box = np.empty((6, n))
    for c in range(n):
        box[0, c] = (gi0 + ci[c]) * pitch
        box[1, c] = (gi0 + min(ci[c] + half, nx) - 1) * pitch
        box[2, c] = (gj0 + cj[c]) * pitch
        box[3, c] = (gj0 + min(cj[c] + half, ny) - 1) * pitch
        box[4, c] = z
        box[5, c] = z
    lo, hi, choice = _children_bounds(code, value, creg, cval, out, box, level, sign_mode, nregs,
                                      ws)
    found = 0
    for c in range(n):
        if _inside(lo[c], near):
            img[cj[c]:min(cj[c] + half, ny), ci[c]:min(ci[c] + half, nx)] = True
            found = 1
        elif not _outside(hi[c], near):
            code2, value2, creg2, cval2, nregs2, out2 = _shorten_child(
                code, value, cval, nregs, out, choice, c, sign_mode, level, ws)
            found |= _tile(code2, value2, creg2, cval2, nregs2, out2, level + 1, ci[c], cj[c],
                           half, gi0, gj0, pitch, z, img, sign_mode, leaf, split, long_leaf,
                           stop, root, near, ws)
        if found and stop:
            return found
    return found


def _root(prog) -> tuple:
    return (prog.code, prog.value, prog.const_reg, prog.const_val, prog.nregs, prog.out)


def _run_tile(prog, gi0, gj0, nx, ny, pitch, z, sign_mode, leaf, split, long_leaf, stop,
              near) -> np.ndarray:
    """The image of :func:`render_signs` (all False past the first inside with ``stop``)."""
    img = np.zeros((ny, nx), dtype=np.bool_)
    size = leaf
    while size < max(nx, ny):
        size *= split
    _tile(prog.code, prog.value, prog.const_reg, prog.const_val, prog.nregs, prog.out, 0, 0, 0,
          size, gi0, gj0, float(pitch), float(z), img, bool(sign_mode), leaf, split, long_leaf,
          stop, _root(prog), float(near) if sign_mode else -1.0,
          _workspace(prog, size, split, split * split, leaf * leaf))
    return img


def any_inside(prog, gi0: int, gj0: int, nx: int, ny: int, pitch: float, z: float,
               sign_mode: bool, near: float = math.inf) -> bool:
    """Whether any sample of the lattice of :func:`render_signs` is inside; stops at the
    first one found."""
    return bool(_run_tile(prog, gi0, gj0, nx, ny, pitch, z, sign_mode, LEAF, SPLIT, 1 << 30,
                          True, near).any())


def render_signs(prog, gi0: int, gj0: int, nx: int, ny: int, pitch: float, z: float,
                 sign_mode: bool, leaf: int = LEAF, split: int = SPLIT,
                 long_leaf: int = 1 << 30, near: float = math.inf) -> np.ndarray:
    """Inside (field >= 0) of lattice samples ``((gi0 + i) pitch, (gj0 + j) pitch, z)``.

    Tiles of ``leaf * split**k`` samples are split in ``split`` x ``split`` children.
    With ``sign_mode``, samples whose shortened value is within ``near`` of 0 (or not
    finite) are evaluated again with the whole program (see
    :data:`frep.simplify.POINT_REL`).

    ``prog`` is a single-assignment program (:func:`frep.jit.ssa.encode_ssa`).

    Returns
    -------
    (ny, nx) bool
    """
    return _run_tile(prog, gi0, gj0, nx, ny, pitch, z, sign_mode, leaf, split, long_leaf,
                     False, near)


@njit(cache=True)
def _cells(code, value, creg, cval, nregs, out, level, ti, tj, size, gi0, gj0, pitch, z, ncx,
           ncy, leaf, split, sign_mode, origins, vals, count, flags, full, nears, block, ws):
    """The tile of ``size`` cells at cell ``(ti, tj)``: its children bounded, undecided leaves
    sampled on their (leaf + 1)^2 samples into ``vals``, except those whose program is
    still over half of ``full`` rows (marked in ``origins[:, 2]``: they are sampled in one
    batch, which costs less per point). Returns False when full."""
    half = size // split
    ci = np.empty(split * split, dtype=np.int64)
    cj = np.empty(split * split, dtype=np.int64)
    n = 0
    for dj in range(0, size, half):
        for di in range(0, size, half):
            if ti + di < ncx and tj + dj < ncy:
                ci[n], cj[n] = ti + di, tj + dj
                n += 1
    box = np.empty((6, n))
    for c in range(n):
        box[0, c] = (gi0 + ci[c]) * pitch
        box[1, c] = (gi0 + min(ci[c] + half, ncx)) * pitch
        box[2, c] = (gj0 + cj[c]) * pitch
        box[3, c] = (gj0 + min(cj[c] + half, ncy)) * pitch
        box[4, c] = z
        box[5, c] = z
    lo, hi, choice = _children_bounds(code, value, creg, cval, out, box, level, sign_mode, nregs,
                                      ws)
    side = leaf + 1
    for c in range(n):
        near = _margin(nears, block, ci[c], cj[c], half)
        if _inside(lo[c], near):
            flags[1] = True
            if ci[c] == 0 or cj[c] == 0 or min(ci[c] + half, ncx) == ncx \
                    or min(cj[c] + half, ncy) == ncy:
                flags[0] = True
        elif not _outside(hi[c], near):
            code2, value2, creg2, cval2, nregs2, out2 = _shorten_child(
                code, value, cval, nregs, out, choice, c, sign_mode, level, ws)
            if half > leaf:
                if not _cells(code2, value2, creg2, cval2, nregs2, out2, level + 1, ci[c], cj[c],
                              half, gi0, gj0, pitch, z, ncx, ncy, leaf, split, sign_mode,
                              origins, vals, count, flags, full, nears, block, ws):
                    return False
                continue
            k = count[0]
            if k >= origins.shape[0]:
                return False
            origins[k, 0], origins[k, 1] = ci[c], cj[c]
            count[0] = k + 1
            origins[k, 2] = 2 * code2.shape[0] > full
            if origins[k, 2]:
                continue
            pts = ws[12]
            x, y, zz, v = pts[0], pts[1], pts[2], pts[3]  # (leaf + 1)^2 points
            p = 0
            for r in range(side):
                for q in range(side):
                    x[p], y[p] = (gi0 + ci[c] + q) * pitch, (gj0 + cj[c] + r) * pitch
                    zz[p] = z
                    p += 1
            run_dense_into(code2, value2, creg2, cval2, out2, x, y, zz, v, ws[11])
            p = 0
            for r in range(side):
                for q in range(side):
                    vals[k, r, q] = v[p]
                    p += 1
    return True


def sample_cells(prog, gi0: int, gj0: int, nx: int, ny: int, pitch: float, z: float,
                 leaf: int, split: int = 2, sign_mode: bool = False, nears=None,
                 block: int = 1 << 30):
    """The cell quadtree of :func:`slicer.sample.adaptive.settle`, compiled and shortened
    per tile (value-exact, or with ``sign_mode`` sign-exact away from 0: the samples'
    signs, not their values, are the whole program's): undecided leaves of ``leaf``
    cells and their samples. In sign mode, tiles are decided only by bounds more than
    ``nears[bj, bi]`` away from 0 (the largest of the blocks of ``block`` cells a tile
    meets; None: no tile is decided by a sign-shortened bound).

    Returns
    -------
    ti, tj : (n,) int
        Cell origins of the undecided leaves.
    vals : (n, leaf + 1, leaf + 1) float
        Their samples ``[leaf, row, col]`` (raw field values), where not ``pending``.
    pending : (n,) bool
        Leaves left for the caller to sample (their programs barely shortened).
    border_inside, any_inside : bool
        Whether a tile proven inside touches the lattice's border, or exists at all.
    """
    ncx, ncy = nx - 1, ny - 1
    size = leaf
    while size < max(ncx, ncy):
        size *= split
    cap = 1024
    ws = _workspace(prog, size, split, split * split, (leaf + 1) ** 2)
    while True:
        origins = np.empty((cap, 3), dtype=np.int64)
        vals = np.empty((cap, leaf + 1, leaf + 1))
        count = np.zeros(1, dtype=np.int64)
        flags = np.zeros(2, dtype=np.bool_)
        if size <= leaf:  # a lattice of one leaf: sample it whole
            break
        if _cells(prog.code, prog.value, prog.const_reg, prog.const_val, prog.nregs, prog.out,
                  0, 0, 0, size, gi0, gj0, float(pitch), float(z), ncx, ncy, leaf, split,
                  bool(sign_mode), origins, vals, count, flags, prog.code.shape[0],
                  _nears(nears, sign_mode), int(block), ws):
            k = int(count[0])
            return (origins[:k, 0], origins[:k, 1], vals[:k], origins[:k, 2].astype(bool),
                    bool(flags[0]), bool(flags[1]))
        cap *= 4
    return None


@njit(cache=True)
def _probe(code, value, creg, cval, nregs, out, ti, tj, size, gi0, gj0, pitch, z, ncx, ncy,
           split, depth, acc, sign_mode):
    """Add (rows of the shortened program, 1) of every undecided tile ``depth`` levels down
    to ``acc``."""
    half = size // split
    for dj in range(0, size, half):
        for di in range(0, size, half):
            i0, j0 = ti + di, tj + dj
            if i0 >= ncx or j0 >= ncy:
                continue
            box = np.empty((6, 1))
            box[0, 0], box[1, 0] = (gi0 + i0) * pitch, (gi0 + min(i0 + half, ncx)) * pitch
            box[2, 0], box[3, 0] = (gj0 + j0) * pitch, (gj0 + min(j0 + half, ncy)) * pitch
            box[4, 0], box[5, 0] = z, z
            lo, hi = np.empty(1), np.empty(1)
            choice = np.zeros((code.shape[0], 1), dtype=np.int8)
            run_interval(code, value, creg, cval, nregs, out, box, lo, hi, choice)
            if lo[0] >= 0 or hi[0] < 0:
                continue
            code2, value2, creg2, cval2, nregs2, out2 = shorten(code, value, cval, nregs, out,
                                                                choice, 0, sign_mode)
            if depth <= 1 or half <= split:
                acc[0] += code2.shape[0]
                acc[1] += 1
            else:
                _probe(code2, value2, creg2, cval2, nregs2, out2, i0, j0, half, gi0, gj0, pitch,
                       z, ncx, ncy, split, depth - 1, acc, sign_mode)
    return 0


def shortening_gain(prog, gi0: int, gj0: int, nx: int, ny: int, pitch: float, z: float,
                    leaf: int, split: int, depth: int = 2, sign_mode: bool = False) -> float:
    """Mean length of the programs of the undecided tiles ``depth`` levels below the
    root of :func:`sample_cells`, as a fraction of the whole program (1: nothing
    shortened); 0 when every such tile is decided."""
    ncx, ncy = nx - 1, ny - 1
    size = leaf
    while size < max(ncx, ncy):
        size *= split
    acc = np.zeros(2, dtype=np.int64)
    _probe(prog.code, prog.value, prog.const_reg, prog.const_val, prog.nregs, prog.out, 0, 0,
           size, gi0, gj0, float(pitch), float(z), ncx, ncy, split, depth, acc, bool(sign_mode))
    if acc[1] == 0:
        return 0.0
    return float(acc[0]) / float(acc[1]) / max(prog.code.shape[0], 1)
