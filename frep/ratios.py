"""Mark divisions that are bounded by their form: ``a / sqrt((a / L)^2 + nonnegative terms)``.

Rvachev's normalisation ``f / sqrt((f / L)^2 + |grad f|^2)`` and the derivative of
an R-function, ``a / sqrt(a^2 + b^2)``, have ``|value| <= L`` and the sign of ``a``
at every point, however loose the intervals of the other terms (gradients are
loose). Plain interval division cannot see it: near a surface the denominator's
interval reaches 0 and the quotient's is the whole line, so no box there is
decided. The pass rewrites such ``div`` instructions as ``ndiv``: evaluated
exactly like ``div`` (same bits) but NaN if beyond the bound (which only
underflow can cause), and bounded by the form. Its arguments are ``a``,
the denominator ``d`` and ``t``, the sum of the other terms when it is one slot
(``value = L``); when it is not (``value = -L``) the third argument repeats ``d``
and only ``|a / d| <= L`` is known. With ``t``, the value is monotone in ``a`` and
its size decreasing in ``t``, so its interval is exact up to rounding.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

__all__ = ["FORM_SLACK", "RATIO_SLACK", "TINY_QUOTIENT", "TINY_REST", "TINY_ROOT",
           "mark_bounded_ratios"]

#: An ``ndiv`` is at most ``L`` times this in size: the formula's roundings stay within
#: L(1 + 4 eps) when no term underflows; evaluators make larger quotients NaN.
RATIO_SLACK = 1.0 + 1e-12
# The interval rules of both back ends (frep.interval_ops, frep.jit.interval). The
# bounds from the rest ``t`` are the formula at the ends, widened by FORM_SLACK of
# their size, and hold when (a / L)^2 rounds to a normal number (|a| >= TINY_QUOTIENT L)
# or t is not tiny (>= TINY_REST); a denominator under TINY_ROOT next to such a tiny a
# may exceed the bound (NaN).
FORM_SLACK = 1e-9
TINY_QUOTIENT = 1e-150
TINY_ROOT = 1e-152
TINY_REST = 1e-290

# The walk through a denominator's sum stops after this many terms: the patterns
# built by normalize() and gradient() have a handful.
_MAX_TERMS = 64


def _square_of(instrs: tuple[Any, ...], s: int) -> int | None:
    """The slot ``x`` if slot ``s`` is ``x^2`` (square, pow 2, or x * x)."""
    ins = instrs[s]
    if ins.op == "square":
        return ins.args[0]
    if ins.op == "mul" and ins.args[0] == ins.args[1]:
        return ins.args[0]
    if ins.op == "pow" and instrs[ins.args[1]].op == "const" and instrs[ins.args[1]].value == 2.0:
        return ins.args[0]
    return None


def _nonnegative(instrs: tuple[Any, ...], s: int) -> bool:
    """Whether slot ``s`` is >= 0 (or NaN) at every point, by its form."""
    ins = instrs[s]
    if ins.op == "const":
        return ins.value >= 0.0
    if ins.op in ("abs", "sqrt", "exp"):
        return True
    if ins.op == "pow" and instrs[ins.args[1]].op == "const":
        e = instrs[ins.args[1]].value
        return e == int(e) and int(e) % 2 == 0
    return _square_of(instrs, s) is not None


def _scale(instrs: tuple[Any, ...], x: int, a: int) -> float | None:
    """``L`` if slot ``x`` is ``a`` (1), ``a / c`` (``|c|``) or ``a * c`` (``1 / |c|``)."""
    if x == a:
        return 1.0
    ins = instrs[x]
    if ins.op not in ("div", "mul") or a not in ins.args:
        return None
    other = ins.args[1] if ins.args[0] == a else ins.args[0]
    if instrs[other].op != "const" or (ins.op == "div" and ins.args[0] != a):
        return None
    c = abs(instrs[other].value)
    if not 0.0 < c < float("inf"):
        return None
    return c if ins.op == "div" else 1.0 / c


def _bound(instrs: tuple[Any, ...], a: int, d: int) -> tuple[float, int] | None:
    """``(value, t)`` of the ``ndiv`` that ``a / d`` is (see the module), or None."""
    if instrs[d].op != "sqrt":
        return None
    top = instrs[d].args[0]
    terms, stack = [], [top]
    while stack:
        s = stack.pop()
        if instrs[s].op == "add":
            stack.extend(instrs[s].args)
        else:
            terms.append(s)
        if len(terms) + len(stack) > _MAX_TERMS:
            return None
    found = []  # (rest slot or None, L) of each square of a / c with the others >= 0
    for k, s in enumerate(terms):
        x = _square_of(instrs, s)
        scale = None if x is None else _scale(instrs, x, a)
        if scale is not None and all(_nonnegative(instrs, t) for j, t in enumerate(terms)
                                     if j != k):
            # The rest is one slot when the square is a direct operand of the top sum.
            ins = instrs[top]
            rest = None
            if ins.op == "add" and s in ins.args and len(terms) > 1:
                rest = ins.args[1] if ins.args[0] == s else ins.args[0]
            found.append((rest, scale))
    if not found:
        return None
    # A known rest gives the tight rule; then the smallest bound.
    rest, scale = min(found, key=lambda f: (f[0] is None, f[1]))
    return (scale, rest) if rest is not None else (-scale, d)


def mark_bounded_ratios(instrs: tuple[Any, ...]) -> tuple[Any, ...]:
    """``instrs`` (:class:`frep.tape.Instr`) with each bounded division rewritten as ``ndiv``.

    Slots keep their numbers; an ``ndiv`` gains a third argument.
    """
    out = list(instrs)
    for i, ins in enumerate(instrs):
        if ins.op == "div":
            found = _bound(instrs, ins.args[0], ins.args[1])
            if found is not None:
                out[i] = replace(ins, op="ndiv", args=(*ins.args, found[1]), value=found[0])
    return tuple(out)
