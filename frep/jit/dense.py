"""Compiled dense interpreter: a register program over blocks of points (numba)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from frep.jit import cachedir  # noqa: F401  (before any @njit: where numba caches)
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
from frep.ratios import RATIO_SLACK

__all__ = ["BLK", "fmax", "fmin", "run_dense", "run_dense_into"]

#: Points per block: a program's live registers stay in the L1/L2 cache.
BLK = 512


@njit(cache=True, inline="always")
def fmin(a: float, b: float) -> float:
    """np.minimum: NaN if either is NaN."""
    if a < b:
        return a
    if b <= a:
        return b
    return a + b


@njit(cache=True, inline="always")
def fmax(a: float, b: float) -> float:
    """np.maximum: NaN if either is NaN."""
    if a > b:
        return a
    if b >= a:
        return b
    return a + b


@njit(cache=True, inline="always")
def _rfunc(a: float, b: float, alpha: float, s: float) -> float:
    # The same operation order as frep.eval_array, so results agree bit for bit.
    if alpha == 1.0:
        return fmax(a, b) if s > 0 else fmin(a, b)
    if alpha == 0.0:
        return a + b + s * math.sqrt(a * a + b * b)
    q = fmax(a * a + b * b - 2.0 * alpha * a * b, 0.0)
    return (a + b + s * math.sqrt(q)) / (1.0 + alpha)


@njit(cache=True, error_model="numpy", nogil=True)
def run_dense(code: np.ndarray, value: np.ndarray, const_reg: np.ndarray, const_val: np.ndarray,
              nregs: int, out_reg: int, x: np.ndarray, y: np.ndarray, z: np.ndarray,
              out: np.ndarray) -> None:
    """Evaluate the program at points ``(x[i], y[i], z[i])`` into ``out`` (all (n,) float64)."""
    blk = max(1, min(BLK, x.shape[0]))  # few points (a quadtree's leaf): short rows
    run_dense_into(code, value, const_reg, const_val, out_reg, x, y, z, out,
                   np.empty((nregs, blk)))


@njit(cache=True, error_model="numpy", nogil=True)
def run_dense_into(code: np.ndarray, value: np.ndarray, const_reg: np.ndarray,
                   const_val: np.ndarray, out_reg: int, x: np.ndarray, y: np.ndarray,
                   z: np.ndarray, out: np.ndarray, buf: np.ndarray) -> None:
    """:func:`run_dense` in the registers ``buf`` (at least nregs, block): points go in
    blocks of ``buf.shape[1]``. The tile tree passes one buffer to all its leaves."""
    n = x.shape[0]
    blk = buf.shape[1]
    for k in range(const_reg.shape[0]):
        buf[const_reg[k], :] = const_val[k]
    for start in range(0, n, blk):
        m = min(blk, n - start)
        for k in range(code.shape[0]):
            op = code[k, 0]
            # Rows are indexed in place: a view per operand would cost reference counting
            # per instruction (a fifth of a leaf's time in the tile tree).
            rd, ra, rb = code[k, 1], code[k, 2], code[k, 3]
            v = value[k]
            if op == VAR:
                src = x if v == 0.0 else (y if v == 1.0 else z)
                for i in range(m):
                    buf[rd, i] = src[start + i]
            elif op == ADDC:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] + v
            elif op == SUBC:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] - v
            elif op == RSUBC:
                for i in range(m):
                    buf[rd, i] = v - buf[ra, i]
            elif op == MULC:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] * v
            elif op == DIVC:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] / v
            elif op == RDIVC:
                for i in range(m):
                    buf[rd, i] = v / buf[ra, i]
            elif op == POWC:
                for i in range(m):
                    buf[rd, i] = np.power(buf[ra, i], v)
            elif op == ADD:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] + buf[rb, i]
            elif op == SUB:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] - buf[rb, i]
            elif op == MUL:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] * buf[rb, i]
            elif op == DIV:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] / buf[rb, i]
            elif op == NDIV:
                cap = abs(v) * RATIO_SLACK
                for i in range(m):
                    q = buf[ra, i] / buf[rb, i]
                    buf[rd, i] = q if abs(q) <= cap else np.nan
            elif op == SQUARE:
                for i in range(m):
                    buf[rd, i] = buf[ra, i] * buf[ra, i]
            elif op == SQRT:
                for i in range(m):
                    buf[rd, i] = math.sqrt(buf[ra, i])
            elif op == NEG:
                for i in range(m):
                    buf[rd, i] = -buf[ra, i]
            elif op == ABS:
                for i in range(m):
                    buf[rd, i] = abs(buf[ra, i])
            elif op == MIN:
                for i in range(m):
                    buf[rd, i] = fmin(buf[ra, i], buf[rb, i])
            elif op == MAX:
                for i in range(m):
                    buf[rd, i] = fmax(buf[ra, i], buf[rb, i])
            elif op == R_UNION or op == R_INTER:
                s = 1.0 if op == R_UNION else -1.0
                for i in range(m):
                    buf[rd, i] = _rfunc(buf[ra, i], buf[rb, i], v, s)
            elif op == COPY:
                for i in range(m):
                    buf[rd, i] = buf[ra, i]
            elif op == SELECT:
                rc = code[k, 4]
                for i in range(m):
                    buf[rd, i] = buf[rb, i] if buf[ra, i] != 0.0 else buf[rc, i]
            elif op == SIN:
                for i in range(m):
                    buf[rd, i] = math.sin(buf[ra, i])
            elif op == COS:
                for i in range(m):
                    buf[rd, i] = math.cos(buf[ra, i])
            elif op == TAN:
                for i in range(m):
                    buf[rd, i] = math.tan(buf[ra, i])
            elif op == ASIN:
                for i in range(m):
                    buf[rd, i] = math.asin(buf[ra, i])
            elif op == ACOS:
                for i in range(m):
                    buf[rd, i] = math.acos(buf[ra, i])
            elif op == ATAN:
                for i in range(m):
                    buf[rd, i] = math.atan(buf[ra, i])
            elif op == EXP:
                for i in range(m):
                    buf[rd, i] = math.exp(buf[ra, i])
            elif op == LOG:
                for i in range(m):
                    buf[rd, i] = math.log(buf[ra, i])
            elif op == FLOOR:
                for i in range(m):
                    buf[rd, i] = np.floor(buf[ra, i])
            elif op == CEIL:
                for i in range(m):
                    buf[rd, i] = np.ceil(buf[ra, i])
            elif op == SIGN:
                for i in range(m):
                    buf[rd, i] = np.sign(buf[ra, i])
            elif op == POW:
                for i in range(m):
                    buf[rd, i] = np.power(buf[ra, i], buf[rb, i])
            elif op == ATAN2:
                for i in range(m):
                    buf[rd, i] = math.atan2(buf[ra, i], buf[rb, i])
            elif op == MOD:
                for i in range(m):
                    buf[rd, i] = np.fmod(buf[ra, i], buf[rb, i])
            elif op == LT:
                for i in range(m):
                    buf[rd, i] = 1.0 if buf[ra, i] < buf[rb, i] else 0.0
            elif op == LE:
                for i in range(m):
                    buf[rd, i] = 1.0 if buf[ra, i] <= buf[rb, i] else 0.0
            elif op == GT:
                for i in range(m):
                    buf[rd, i] = 1.0 if buf[ra, i] > buf[rb, i] else 0.0
            elif op == GE:
                for i in range(m):
                    buf[rd, i] = 1.0 if buf[ra, i] >= buf[rb, i] else 0.0
            elif op == EQ:
                for i in range(m):
                    buf[rd, i] = 1.0 if buf[ra, i] == buf[rb, i] else 0.0
            elif op == NE:
                for i in range(m):
                    buf[rd, i] = 1.0 if buf[ra, i] != buf[rb, i] else 0.0
        o = buf[out_reg]
        for i in range(m):
            out[start + i] = o[i]
