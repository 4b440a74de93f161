"""Encode a tape as single-assignment register code, the form the compiled shortening rewrites."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from frep.jit.encode import OPCODES, Program, const_operand
from frep.jit.opcodes import VAR
from frep.tape import Tape

__all__ = ["encode_ssa"]


@lru_cache(maxsize=16)
def encode_ssa(tape: Tape) -> Program | None:
    """``tape`` as a :class:`~frep.jit.encode.Program` in which no register is written twice.

    Constants read by a register operand come first (registers ``0..c-1``), then one
    register per code row, in order. None if ``tape`` holds externs.
    """
    instrs = tape.instrs
    if any(ins.op == "extern" for ins in instrs):
        return None
    reg = [-1] * len(instrs)
    const_val: list[float] = []
    rows: list[tuple[int, tuple[int, ...], float, int]] = []  # (opcode, slot args, value, slot)
    for k, ins in enumerate(instrs):
        if ins.op == "const":
            continue
        if ins.op == "var":
            rows.append((VAR, (), ins.value, k))
        elif ins.op in ("r_union", "r_intersection", "ndiv"):  # alpha, or the bound
            rows.append((OPCODES[ins.op], ins.args, ins.value, k))
        elif len(ins.args) == 2 and (c := const_operand(tape, ins.op, ins.args)) is not None:
            rows.append((c[0], (c[1],), c[2], k))
        elif ins.op in OPCODES:
            rows.append((OPCODES[ins.op], ins.args, 0.0, k))
        else:
            raise ValueError(f"unknown opcode {ins.op!r}")
    needed = {a for _, args, _, _ in rows for a in args} | {tape.output}
    for k in sorted(needed):
        if instrs[k].op == "const":
            reg[k] = len(const_val)
            const_val.append(instrs[k].value)
    nc = len(const_val)
    code = np.zeros((len(rows), 5), dtype=np.int64)
    value = np.zeros(len(rows))
    for r, (op, args, val, k) in enumerate(rows):
        reg[k] = nc + r
        code[r, :2 + len(args)] = (op, nc + r, *(reg[a] for a in args))
        value[r] = val
    return Program(code, value, np.arange(nc, dtype=np.int64), np.asarray(const_val),
                   max(nc + len(rows), 1), reg[tape.output],
                   np.asarray([k for *_, k in rows], dtype=np.int64))
