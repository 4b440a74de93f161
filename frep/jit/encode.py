"""Encode a tape once into flat integer and float arrays that the compiled kernels run."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from frep.jit.opcodes import (
    ABS,
    ACOS,
    ADD,
    ADDC,
    ASIN,
    ATAN,
    ATAN2,
    CEIL,
    COPY,
    COS,
    DIV,
    DIVC,
    EQ,
    EXP,
    FLOOR,
    GE,
    GT,
    LE,
    LOG,
    LT,
    MAX,
    MIN,
    MOD,
    MUL,
    MULC,
    NDIV,
    NE,
    NEG,
    POW,
    POWC,
    R_INTER,
    R_UNION,
    RDIVC,
    RSUBC,
    SELECT,
    SIGN,
    SIN,
    SQRT,
    SQUARE,
    SUB,
    SUBC,
    TAN,
    VAR,
)
from frep.tape import Tape

__all__ = ["OPCODES", "Program", "const_operand", "encode"]

OPCODES: dict[str, int] = {
    "var": VAR, "copy": COPY, "neg": NEG, "abs": ABS, "sqrt": SQRT, "square": SQUARE,
    "sin": SIN, "cos": COS, "tan": TAN, "asin": ASIN, "acos": ACOS, "atan": ATAN, "exp": EXP,
    "log": LOG, "floor": FLOOR, "ceil": CEIL, "sign": SIGN, "add": ADD, "sub": SUB, "mul": MUL,
    "div": DIV, "ndiv": NDIV, "pow": POW, "min": MIN, "max": MAX, "atan2": ATAN2, "mod": MOD,
    "lt": LT, "le": LE, "gt": GT, "ge": GE, "eq": EQ, "ne": NE, "select": SELECT,
    "r_union": R_UNION, "r_intersection": R_INTER,
}


@dataclass(frozen=True, eq=False)
class Program:
    """A tape as register code.

    ``code[k] = (op, dst, a, b, c)`` reads registers ``a, b, c`` (unused: 0) and
    writes ``dst``; ``value[k]`` is the constant operand, alpha or axis.
    ``const_reg`` registers hold ``const_val`` for the whole call; the result is
    in register ``out``. Registers are reused once their slot is dead, so a
    block of points needs ``nregs`` short rows, not one per tape slot.
    """

    code: np.ndarray  # (k, 5) int64
    value: np.ndarray  # (k,) float64
    const_reg: np.ndarray  # (c,) int64
    const_val: np.ndarray  # (c,) float64
    nregs: int
    out: int
    slot: np.ndarray  # (k,) int64: the tape slot each code row computes


def const_operand(tape: Tape, op: str, args: tuple[int, ...]) -> tuple[int, int, float] | None:
    """(opcode, register-operand slot, constant) when a binary op has a constant side."""
    ins = tape.instrs
    a, b = args
    ca, cb = ins[a].op == "const", ins[b].op == "const"
    if op == "pow" and cb:  # the interval rule depends on a constant exponent alone
        return POWC, a, ins[b].value
    if cb and not ca:
        vb = ins[b].value
        table = {"add": ADDC, "sub": SUBC, "mul": MULC}
        if op in table:
            return table[op], a, vb
        if op == "div" and vb != 0.0:  # division by a zero constant takes the general rule
            return DIVC, a, vb
    if ca and not cb:
        va = ins[a].value
        table = {"add": ADDC, "sub": RSUBC, "mul": MULC, "div": RDIVC}
        if op in table:
            return table[op], b, va
    return None


# Shortened programs (frep.simplify) are many and short-lived: room for a layer's worth.
@lru_cache(maxsize=4096)
def encode(tape: Tape) -> Program | None:
    """The register program of ``tape``, or None if it holds ``extern`` instructions.

    Externs are Python callables: such tapes stay on the numpy evaluators.
    """
    instrs = tape.instrs
    if any(ins.op == "extern" for ins in instrs):
        return None
    n = len(instrs)
    plan: list[tuple[int, tuple[int, ...], float]] = []  # (opcode, slot args, value)
    for ins in instrs:
        if ins.op == "const":
            plan.append((0, (), ins.value))
        elif ins.op == "var":
            plan.append((VAR, (), ins.value))
        elif ins.op in ("r_union", "r_intersection", "ndiv"):  # alpha, or the bound
            plan.append((OPCODES[ins.op], ins.args, ins.value))
        elif len(ins.args) == 2 and (c := const_operand(tape, ins.op, ins.args)) is not None:
            plan.append((c[0], (c[1],), c[2]))
        elif ins.op in OPCODES:
            plan.append((OPCODES[ins.op], ins.args, 0.0))
        else:
            raise ValueError(f"unknown opcode {ins.op!r}")
    # Constants needed in a register: read by a non-specialised op, or the output.
    needs_reg = [False] * n
    last = [-1] * n
    for k, (_, args, _) in enumerate(plan):
        for a in args:
            last[a] = k
            needs_reg[a] = True
    last[n - 1] = n
    reg = [-1] * n
    free: list[int] = []
    nregs = 0
    const_reg, const_val = [], []

    def alloc() -> int:
        nonlocal nregs
        if free:
            return free.pop()
        nregs += 1
        return nregs - 1

    code, value, slots = [], [], []
    for k, (op, args, val) in enumerate(plan):
        if op == 0:
            if needs_reg[k] or k == n - 1:
                reg[k] = nregs
                nregs += 1  # constants keep their register for the whole call
                const_reg.append(reg[k])
                const_val.append(val)
            continue
        if last[k] == -1 and k != n - 1:
            continue  # dead slot (e.g. a var no instruction reads)
        # The destination is taken before the arguments are freed: no op ever
        # writes a register it is still reading.
        reg[k] = alloc()
        regs = [reg[a] for a in args] + [0] * (3 - len(args))
        code.append((op, reg[k], *regs))
        value.append(val)
        slots.append(k)
        for a in set(args):
            if last[a] == k and instrs[a].op != "const":
                free.append(reg[a])
    return Program(np.asarray(code, dtype=np.int64).reshape(-1, 5),
                   np.asarray(value, dtype=np.float64),
                   np.asarray(const_reg, dtype=np.int64), np.asarray(const_val, dtype=np.float64),
                   max(nregs, 1), reg[n - 1], np.asarray(slots, dtype=np.int64))
