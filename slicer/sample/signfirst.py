"""Leaf samples by sign first: sign-shortened programs everywhere, the whole one where it counts.

An R-function union whose other side is strictly negative over a tile has the sign
of its kept side (in exact arithmetic; an intersection likewise with a positive
side), but not its value: sign mode (:mod:`frep.simplify`) shortens such unions,
which value-exact shortening must keep. Contours need values only at the corners
of cells whose corners differ in sign, so the leaves are sampled with the
sign-shortened programs, and the whole program is evaluated again only

- where a shortened value is within :data:`frep.simplify.POINT_REL` of the
  R-functions' argument bound of 0, or not finite (rounding in the dropped
  R-functions could give the whole program the other sign there), and
- at the corners of the cells whose corners then differ in sign.

Marching squares and the crossing refinement thus see the values the whole
program gives wherever they read one, and the same signs everywhere else.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from frep.eval_array import evaluate_xyz
from frep.simplify import POINT_REL, sign_scale
from frep.tape import Tape
from frep.values import finite_field

if TYPE_CHECKING:
    from slicer.sample.adaptive import GridSpec

__all__ = ["BLOCKS", "NEAR_MAX", "sign_first_samples"]

#: The plane is cut in BLOCKS x BLOCKS blocks, each with its own bound for ``near``.
BLOCKS = 8
#: Sign first is used only where every block's ``near`` is at most this fraction of the
#: pitch: tiles whose sign-shortened bounds come closer to 0 are not decided, and the
#: intervals of long R0 chains can be loose enough to leave most tiles so (a union of
#: 64 discs: 10x slower without this limit).
NEAR_MAX = 1e-3


def _corner_indices(ti: np.ndarray, tj: np.ndarray, leaf: int,
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices (n, leaf + 1, leaf + 1) of the leaves at cell origins ``(ti, tj)``."""
    n, side = ti.size, leaf + 1
    off = np.arange(side)
    si = np.broadcast_to(ti[:, None, None] + off[None, None, :], (n, side, side))
    sj = np.broadcast_to(tj[:, None, None] + off[None, :, None], (n, side, side))
    return si, sj


def _whole(tape: Tape, grid: GridSpec, vals: np.ndarray, si: np.ndarray, sj: np.ndarray,
           where: np.ndarray) -> int:
    """Overwrite ``vals[where]`` with the whole program's values; how many."""
    k = int(np.count_nonzero(where))
    if k:
        vals[where] = evaluate_xyz(tape, grid.x(si[where]), grid.y(sj[where]),
                                   np.full(k, grid.z))
    return k


def _straddling(inside: np.ndarray, si: np.ndarray, sj: np.ndarray, grid: GridSpec,
                ) -> np.ndarray:
    """Samples (same shape as ``inside``) at a corner of a lattice cell whose corners differ."""
    a, b = inside[:, :-1, :-1], inside[:, :-1, 1:]
    c, d = inside[:, 1:, 1:], inside[:, 1:, :-1]
    real = (si[:, :-1, :-1] < grid.nx - 1) & (sj[:, :-1, :-1] < grid.ny - 1)
    mixed = ((a != b) | (b != c) | (c != d)) & real
    need = np.zeros(inside.shape, dtype=bool)
    need[:, :-1, :-1] |= mixed
    need[:, :-1, 1:] |= mixed
    need[:, 1:, 1:] |= mixed
    need[:, 1:, :-1] |= mixed
    return need


def _near(tape: Tape, grid: GridSpec, leaf: int) -> tuple[np.ndarray, int]:
    """The magnitude below which shortened values are evaluated again, per block
    ``[bj, bi]`` of cells: POINT_REL of the R-functions' argument bound over each of
    BLOCKS x BLOCKS blocks of whole leaves (one interval call; bounds that stay small and
    finite where the plane's would not); and the block edge in cells."""
    ncx, ncy = grid.nx - 1, grid.ny - 1
    bs = leaf * max(1, -(-max(ncx, ncy) // (BLOCKS * leaf)))
    bi, bj = np.meshgrid(np.arange(0, ncx, bs), np.arange(0, ncy, bs))
    scale = sign_scale(tape, grid.x(bi.ravel()), grid.x(bi.ravel() + bs), grid.y(bj.ravel()),
                       grid.y(bj.ravel() + bs), grid.z, grid.z)
    return POINT_REL * scale.reshape(bi.shape), bs


def sign_first_samples(tape: Tape, prog, grid: GridSpec, leaf: int, split: int,
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool, bool] | None:
    """The undecided leaves of the compiled sign-shortened quadtree and their samples.

    Parameters
    ----------
    prog
        ``tape`` as single-assignment code (:func:`frep.jit.ssa.encode_ssa`).

    Returns
    -------
    ti, tj : (n,) int
        Cell origins of the leaves.
    vals : (n, leaf + 1, leaf + 1) float
        ``[leaf, row, col]``: the sign of ``tape``'s value at every sample (non-finite
        read as -1, outside) and its value at every corner of a cell whose corners
        differ in sign.
    border_inside, any_inside : bool
        As :func:`frep.jit.render.sample_cells`.

    None where the compiled quadtree does not apply.
    """
    from frep.jit.render import sample_cells

    near, bs = _near(tape, grid, leaf)
    if not near.max() <= NEAR_MAX * grid.pitch:
        return None  # tiles this close to 0 stay undecided: too many (or no bound at all)
    got = sample_cells(prog, grid.i0, grid.j0, grid.nx, grid.ny, grid.pitch, grid.z, leaf,
                       split, sign_mode=True, nears=near, block=bs)
    if got is None:
        return None
    ti, tj, raw, pending, border_inside, any_inside = got
    near = near[tj // bs, ti // bs]
    si, sj = _corner_indices(ti, tj, leaf)
    exact = np.zeros(raw.shape, dtype=bool)
    exact[pending] = True  # sampled below with the whole program, in one batch
    with np.errstate(invalid="ignore"):
        exact |= ~(np.abs(raw) > near[:, None, None])
    _whole(tape, grid, raw, si, sj, exact)
    real = (si < grid.nx) & (sj < grid.ny)
    inside = (finite_field(raw) >= 0) & real
    _whole(tape, grid, raw, si, sj, _straddling(inside, si, sj, grid) & ~exact)
    return ti, tj, finite_field(raw), border_inside, any_inside
