"""Opcode numbers of the register programs, shared by the encoder and the kernels."""

# The kernels read these as compile-time constants; numba's disk cache would not notice
# an imported constant change, but its directory is named by this file's digest too
# (frep.jit.cachedir).
VAR, COPY = 1, 2
NEG, ABS, SQRT, SQUARE, SIN, COS, TAN, ASIN, ACOS, ATAN, EXP, LOG, FLOOR, CEIL, SIGN = range(3, 18)
ADD, SUB, MUL, DIV, POW, MIN, MAX, ATAN2, MOD, NDIV = range(20, 30)
LT, LE, GT, GE, EQ, NE = range(30, 36)
SELECT, R_UNION, R_INTER = 40, 41, 42
# NDIV: a division bounded by its form (frep.ratios), the bound in ``value``.
# One operand is a constant (in ``value``): no register, no per-point load.
ADDC, SUBC, RSUBC, MULC, DIVC, RDIVC, POWC = range(50, 57)
# Choice codes recorded by the interval kernels (see frep.simplify): the value equals
# its first (second) argument over the box; or only its sign does (R-functions).
KEEP_A, KEEP_B, SIGN_A, SIGN_B = 1, 2, 3, 4
# A side of an R-function is dropped for its sign only if its bound keeps this far from
# 0, relative to the kept side's magnitude: where it is smaller, rounding can make the
# whole R-function 0 (inside) although the kept side is negative (-1 and -1e-20 give 0).
SIGN_REL = 1e-6
