"""The inside/outside image of one plane by the interval quadtree (bitmaps, benchmarks)."""

from __future__ import annotations

import math

import numpy as np

from frep import jit
from frep.simplify import Mode
from frep.tape import Tape
from slicer.sample.adaptive import GridSpec, leaf_samples, near_zero, settle

__all__ = ["sign_image"]


def sign_image(tape: Tape, grid: GridSpec, mode: Mode | None = "sign") -> np.ndarray:
    """Which lattice samples are inside (field >= 0), as a dense evaluation would say.

    Tiles that intervals decide are filled; undecided leaves are sampled, each
    with its program shortened by its intervals (``mode``, :mod:`frep.simplify`;
    None: the whole program everywhere). Where the compiled kernels apply, the
    quadtree runs compiled, shortening each tile's program as it descends
    (:mod:`frep.jit.render`); otherwise tiles are tested level by level.

    Returns
    -------
    (ny, nx) bool
        ``[j, i]`` is sample ``(i, j)`` of ``grid``.
    """
    if mode is not None and jit.enabled() and jit.applies(tape):
        from frep.jit.render import render_signs
        from frep.jit.ssa import encode_ssa

        prog = encode_ssa(tape)
        if prog is not None:
            near = near_zero(tape, grid) if mode == "sign" else math.inf
            # Without a finite bound no sign-shortened value could be trusted: value-exact.
            sign = mode == "sign" and math.isfinite(near)
            return render_signs(prog, grid.i0, grid.j0, grid.nx, grid.ny, grid.pitch, grid.z,
                                sign, near=near)
    out = np.zeros((grid.ny, grid.nx), dtype=bool)
    leaves, _, _, decided = settle(tape, grid, mode)
    for ti, tj, size, sign in decided:
        for i, j in zip(ti[sign > 0].tolist(), tj[sign > 0].tolist(), strict=True):
            out[j:j + size + 1, i:i + size + 1] = True
    if leaves.ti.size:
        vals, si, sj = leaf_samples(leaves, grid)
        real = (si < grid.nx) & (sj < grid.ny)
        out[sj[real], si[real]] = vals[real] >= 0
    return out
