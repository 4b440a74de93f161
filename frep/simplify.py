"""Shortened programs: a tape with the choices that intervals decide over a region taken.

Over a box where an interval proves ``a < b``, ``min(a, b)`` is ``a`` at every
point: the program for that box (and every box inside it) computes ``a`` there
and drops what only ``b`` used. Choices are min, max, R-functions of alpha 1 and
selects whose condition is decided (value-exact: mode ``"exact"``); in mode
``"sign"`` also R-functions of other alphas whose dropped side has one strict
sign over the box (a union with a negative side, an intersection with a
positive one), where their value reaches the output only through
sign-preserving ops (neg, min, max, R-functions, select branches): there the
strict sign of the output is unchanged in exact arithmetic.

Choice codes (per tape slot and box, int8): 0 undecided, 1 (2) the value is the
first (second) value argument, 3 (4) only its sign is.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np

from frep import jit
from frep.eval_interval import evaluate_interval, finish_bounds, prepare, step
from frep.jit.opcodes import KEEP_A, KEEP_B, SIGN_A, SIGN_B, SIGN_REL
from frep.tape import Instr, Tape

__all__ = ["MIN_LENGTH", "POINT_REL", "Mode", "group", "has_choices", "interval_choices",
           "shorten", "sign_scale", "worth_it"]

Mode = Literal["exact", "sign"]
#: Tapes shorter than this are evaluated whole: shortening costs more than it saves
#: (measured: the 652-instruction bear.vm samples a 0.05 mm layer in 0.19 s whole, 0.43 s
#: shortened, the overhead being a kernel call per distinct program).
MIN_LENGTH = 1024
#: A shortened program is used only if at most this fraction of its parent's length.
KEEP_RATIO = 0.75

#: Where a sign-shortened value is within this fraction of :func:`sign_scale` of 0, the
#: whole program decides the sign: each R-function dropped there rounds by a few 1e-16
#: of its arguments' size, which could turn 0 into a tiny value or back (chains of a
#: thousand stay below 1e-12).
POINT_REL = 1e-12

_CHOICE = frozenset({"min", "max", "r_union", "r_intersection", "select"})
# Ops through which the strict sign (-, 0, +) of the output depends only on the
# strict signs of these arguments (select: its branches, not its condition).
_TRANSPARENT = frozenset({"neg", "copy", "min", "max", "r_union", "r_intersection", "select"})
Arr = np.ndarray


@dataclass(frozen=True, eq=False)
class _Analysis:
    choice_slots: np.ndarray  # (c,) int64, ascending
    sign_safe: np.ndarray  # (c,) bool: the slot's value reaches the output only by its sign


@lru_cache(maxsize=4096)
def _analyse(tape: Tape) -> _Analysis:
    instrs = tape.instrs
    n = len(instrs)
    safe = [False] * n
    reached = [False] * n  # read by a sign-preserving op whose own sign is what counts
    blocked = [False] * n  # read by some op that needs its value
    for i in range(n - 1, -1, -1):  # every reader of slot i comes after it
        safe[i] = i == tape.output or (reached[i] and not blocked[i])
        ins = instrs[i]
        for pos, a in enumerate(ins.args):
            if safe[i] and ins.op in _TRANSPARENT and not (ins.op == "select" and pos == 0):
                reached[a] = True
            else:
                blocked[a] = True
    slots = np.array([i for i, ins in enumerate(instrs) if ins.op in _CHOICE], dtype=np.int64)
    return _Analysis(slots, np.array([safe[i] for i in slots.tolist()], dtype=bool))


def has_choices(tape: Tape) -> bool:
    """Whether ``tape`` holds a min, max, R-function or select."""
    return _analyse(tape).choice_slots.size > 0


def worth_it(tape: Tape) -> bool:
    """Whether ``tape`` is long enough and has choices to shorten."""
    return len(tape) >= MIN_LENGTH and _analyse(tape).choice_slots.size > 0


def _minmax(is_min: bool, al: Arr, ah: Arr, an: Arr | None, bl: Arr, bh: Arr,
            bn: Arr | None) -> Arr:
    a_wins = (ah < bl) if is_min else (al > bh)
    b_wins = (bh < al) if is_min else (bl > ah)
    if bn is not None:
        a_wins = a_wins & ~bn
    if an is not None:
        b_wins = b_wins & ~an
    return np.where(a_wins, KEEP_A, np.where(b_wins, KEEP_B, 0))


def _rfunc(union: bool, al: Arr, ah: Arr, an: Arr | None, bl: Arr, bh: Arr,
           bn: Arr | None) -> Arr:
    a_ok = np.isfinite(al) & np.isfinite(ah)
    b_ok = np.isfinite(bl) & np.isfinite(bh)
    if an is not None:
        a_ok = a_ok & ~an
    if bn is not None:
        b_ok = b_ok & ~bn
    # The dropped side's margin from 0 against the kept side's size (SIGN_REL).
    ma = SIGN_REL * np.maximum(np.abs(al), np.abs(ah))
    mb = SIGN_REL * np.maximum(np.abs(bl), np.abs(bh))
    keep_a = b_ok & ((bh < -ma) if union else (bl > ma))
    keep_b = a_ok & ((ah < -mb) if union else (al > mb))
    return np.where(keep_a, SIGN_A, np.where(keep_b, SIGN_B, 0))


def _choice(ins: Instr, slots: list) -> Arr:
    """Choice codes of one choice instruction from its arguments' intervals."""
    if ins.op == "select":
        (cl, ch, cn) = slots[ins.args[0]]
        take_a = (cl > 0) | (ch < 0)
        take_b = (cl == 0) & (ch == 0)
        if cn is not None:
            take_b = take_b & ~cn
        return np.where(take_a, KEEP_A, np.where(take_b, KEEP_B, 0))
    (al, ah, an), (bl, bh, bn) = slots[ins.args[0]], slots[ins.args[1]]
    if ins.op in ("min", "max"):
        return _minmax(ins.op == "min", al, ah, an, bl, bh, bn)
    union = ins.op == "r_union"
    if ins.value == 1.0:
        return _minmax(not union, al, ah, an, bl, bh, bn)
    if -1.0 < ins.value < 1.0:
        return _rfunc(union, al, ah, an, bl, bh, bn)
    return np.zeros(np.broadcast(al, bl).shape, dtype=np.int8)


def _record_numpy(tape: Tape, cols: list[Arr], n: int) -> tuple[Arr, Arr, Arr]:
    prog = prepare(tape)
    coords = ((cols[0], cols[1]), (cols[2], cols[3]), (cols[4], cols[5]))
    slots: list = [None] * len(tape)
    choice = np.zeros((len(tape), n), dtype=np.int8)
    with np.errstate(all="ignore"):
        for i, ins in enumerate(tape.instrs):
            slots[i] = step(ins, i, slots, coords, prog.expo, prog.unbounded)
            if ins.op in _CHOICE:
                choice[i] = np.broadcast_to(_choice(ins, slots), (n,))
            for a in ins.args:
                if prog.last[a] == i:
                    slots[a] = None
    lo, hi, nan = slots[tape.output]
    lo, hi = finish_bounds(lo, hi, nan, (n,))
    return lo, hi, choice


def interval_choices(tape: Tape, xlo: Arr, xhi: Arr, ylo: Arr, yhi: Arr, zlo: Arr,
                     zhi: Arr) -> tuple[Arr, Arr, Arr]:
    """Bounds of ``tape`` over boxes and the choices they decide.

    Parameters
    ----------
    xlo, xhi, ylo, yhi, zlo, zhi : (n,) float
        Box corners, mm; scalars broadcast.

    Returns
    -------
    lo, hi : (n,) float64
        As :func:`frep.eval_interval.evaluate_interval`.
    choice : (len(tape), n) int8
        Choice codes (module docstring) of every slot; 0 for slots that are no choice.
    """
    cols = [np.asarray(v, dtype=np.float64) for v in (xlo, xhi, ylo, yhi, zlo, zhi)]
    n = int(np.broadcast(*cols).size)
    if jit.enabled():
        box = np.empty((6, n))
        for k, c in enumerate(cols):
            box[k] = np.broadcast_to(c, (n,))
        fast = jit.evaluate_boxes_choices(tape, box)
        if fast is not None:
            return fast
    return _record_numpy(tape, [np.broadcast_to(c, (n,)) for c in cols], n)


def group(tape: Tape, choice: Arr, mode: Mode) -> tuple[list[Tape], Arr]:
    """The shortened tapes of boxes by their pattern of choices.

    Parameters
    ----------
    choice : (len(tape), n) int8
        From :func:`interval_choices`.

    Returns
    -------
    tapes : list of Tape
        One per distinct pattern (``tape`` itself where nothing is decided).
    index : (n,) int
        Which of ``tapes`` each box takes.
    """
    an = _analyse(tape)
    n = choice.shape[1]
    if an.choice_slots.size == 0 or n == 0:
        return [tape], np.zeros(n, dtype=np.int64)
    rows = np.ascontiguousarray(choice[an.choice_slots].T)  # (n, c)
    sign_only = rows >= SIGN_A
    if mode == "sign":
        rows = np.where(sign_only & ~an.sign_safe[None, :], 0, rows)
        rows = np.where(rows >= SIGN_A, rows - (SIGN_A - KEEP_A), rows).astype(np.int8)
    else:
        rows = np.where(sign_only, 0, rows).astype(np.int8)
    keys = rows.view(np.dtype((np.void, rows.shape[1]))).ravel()
    uniq, index = np.unique(keys, return_inverse=True)
    tapes = [shorten(tape, np.frombuffer(k.tobytes(), dtype=np.int8)) for k in uniq]
    # A program barely shorter is not worth a group of its own (a call per group).
    tapes = [t if len(t) <= KEEP_RATIO * len(tape) else tape for t in tapes]
    return tapes, index.reshape(-1).astype(np.int64)


def shorten(tape: Tape, codes: Arr) -> Tape:
    """``tape`` with the choices ``codes`` ((c,) int8, one per choice slot, 1 or 2 for the
    argument taken, 0 to keep the choice) taken and what no longer reaches the output
    dropped. The same arguments give the same tape object (cached)."""
    codes = np.asarray(codes, dtype=np.int8)
    if not codes.any():
        return tape
    return _shorten(tape, codes.tobytes())


@lru_cache(maxsize=256)
def _arrays(tape: Tape) -> tuple[np.ndarray, np.ndarray]:
    """Arguments of every slot, (n, 3) int64 padded with -1, and which slot each choice
    slot's code 1 and 2 take: (c, 2) int64."""
    args = np.full((len(tape), 3), -1, dtype=np.int64)
    for i, ins in enumerate(tape.instrs):
        args[i, :len(ins.args)] = ins.args
    slots = _analyse(tape).choice_slots
    sel = np.array([tape.instrs[s].op == "select" for s in slots.tolist()], dtype=bool)
    take = np.where(sel[:, None], args[slots][:, 1:3], args[slots][:, 0:2])
    return args, take.reshape(-1, 2)


@lru_cache(maxsize=8192)
def _shorten(tape: Tape, key: bytes) -> Tape:
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order

    instrs = tape.instrs
    n = len(instrs)
    args, take = _arrays(tape)
    codes = np.frombuffer(key, dtype=np.int8)
    slots = _analyse(tape).choice_slots
    rep = np.arange(n)
    on = codes > 0
    rep[slots[on]] = take[on, codes[on] - 1]
    while True:  # follow chains of taken choices to their end (pointer jumping)
        nxt = rep[rep]
        if np.array_equal(nxt, rep):
            break
        rep = nxt
    # Clauses reachable from the output through arguments, the taken choices skipped.
    own = np.flatnonzero(rep == np.arange(n))
    src = np.repeat(own, 3)
    dst = args[own].ravel()
    ok = dst >= 0
    graph = csr_matrix((np.ones(int(ok.sum()), dtype=np.int8), (src[ok], rep[dst[ok]])),
                       shape=(n, n))
    root = int(rep[tape.output])
    kept = np.sort(breadth_first_order(graph, root, directed=True, return_predecessors=False))
    new = np.full(n, -1, dtype=np.int64)
    new[kept] = np.arange(kept.size)
    mapped = np.where(args[kept] >= 0, new[rep[np.maximum(args[kept], 0)]], -1).tolist()
    out: list[Instr] = []
    for k, row in zip(kept.tolist(), mapped, strict=True):
        ins = instrs[k]
        if ins.args:
            ins = Instr(ins.op, tuple(row[:len(ins.args)]), ins.value, ins.fn)
        out.append(ins)
    last = int(new[root])
    if last != len(out) - 1:
        out.append(Instr("copy", (last,)))
    return Tape(tuple(out), tape.dispatch_length)


@lru_cache(maxsize=64)
def _scale_tape(tape: Tape) -> Tape | None:
    """``tape`` extended to output the largest |argument| of its R-functions that sign mode
    may drop (alpha in (-1, 1)); None if it has none."""
    args = sorted({a for ins in tape.instrs
                   if ins.op in ("r_union", "r_intersection") and -1.0 < ins.value < 1.0
                   for a in ins.args[:2]})
    if not args:
        return None
    instrs = list(tape.instrs)
    acc = -1
    for a in args:
        instrs.append(Instr("abs", (a,)))
        if acc >= 0:
            instrs.append(Instr("max", (acc, len(instrs) - 1)))
        acc = len(instrs) - 1
    return Tape(tuple(instrs), tape.dispatch_length)


def sign_scale(tape: Tape, xlo: Arr, xhi: Arr, ylo: Arr, yhi: Arr, zlo: Arr, zhi: Arr) -> Arr:
    """Bounds over boxes on |value| of every argument of an R-function that sign mode may
    drop: 0 if there is none, inf where intervals cannot bound them.

    Parameters
    ----------
    xlo, xhi, ylo, yhi, zlo, zhi : (n,) float
        Box corners, mm; scalars broadcast.

    Returns
    -------
    (n,) float64
    """
    n = np.broadcast(*(np.asarray(v) for v in (xlo, xhi, ylo, yhi, zlo, zhi))).shape
    aux = _scale_tape(tape)
    if aux is None:
        return np.zeros(n)
    _, hi = evaluate_interval(aux, xlo, xhi, ylo, yhi, zlo, zhi)
    return np.where(np.isfinite(hi), hi, np.inf)
