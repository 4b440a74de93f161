"""A polygon's monotone formula written as a HyperFun object, optionally normalised.

HyperFun's ``&`` and ``|`` are Rvachev's R0 functions, so the formula of
:mod:`frep.polygon` reads in HyperFun as it does in the paper: one
``n . (p - p_i)`` per edge and the tree of ``&`` and ``|`` over them. With
``normalize=L`` the object also carries the field's gradient, node by node
(``d(a & b) = (1 - a / s) da + (1 - b / s) db``, ``s = sqrt(a^2 + b^2)``),
and returns Rvachev's ``f / sqrt((f / L)^2 + |grad f|^2)``, as
:func:`frep.operations.normalize` computes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from frep.expr import Expr, RFunc, RKind, Unary, UnOp
from frep.polygon import polygon_field
from frep.shape import Shape

__all__ = ["hf_number", "polygon_object"]


def hf_number(value: float) -> str:
    """``value`` as a HyperFun literal: no exponent, no leading zero, a minus sign outside."""
    text = np.format_float_positional(abs(float(value)), unique=True, trim="-")
    return f"-{text}" if value < 0 else text


@dataclass
class _Writer:
    gradient: bool
    lines: list[str] = field(default_factory=list)
    count: int = 0

    @staticmethod
    def _linear(e: Expr) -> tuple[float, float, float]:
        """``(a, b, c)`` of a half-plane ``a x + b y + c`` (its values at three points)."""
        f0, fx, fy = Shape(e).evaluate([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        return float(fx - f0), float(fy - f0), float(f0)

    def emit(self, e: Expr) -> tuple[str, str, str]:
        """Statements computing ``e``; returns the names (or literals) of value, d/dx, d/dy."""
        if isinstance(e, Unary) and e.op is UnOp.NEG:
            v, gx, gy = self.emit(e.a)
            return f"(-{v})", f"(-{gx})", f"(-{gy})"
        self.count += 1
        k = self.count
        if isinstance(e, RFunc):
            if e.alpha != 0.0:
                raise ValueError("only R0 formulas are written")
            (a, ax, ay), (b, bx, by) = self.emit(e.a), self.emit(e.b)
            op = "&" if e.kind is RKind.INTERSECTION else "|"
            self.lines.append(f"  f{k} = {a} {op} {b};")
            if self.gradient:
                sign = "-" if e.kind is RKind.INTERSECTION else "+"
                self.lines.append(f"  s{k} = sqrt({a}^2 + {b}^2);")
                for axis, da, db in (("x", ax, bx), ("y", ay, by)):
                    self.lines.append(f"  {axis}{k} = (1 {sign} {a} / s{k}) * {da}"
                                      f" + (1 {sign} {b} / s{k}) * {db};")
            return f"f{k}", f"x{k}", f"y{k}"
        a, b, c = self._linear(e)
        self.lines.append(f"  f{k} = {hf_number(a)} * x[1] + {hf_number(b)} * x[2]"
                          f" + {hf_number(c)};")
        return f"f{k}", f"({hf_number(a)})", f"({hf_number(b)})"


def polygon_object(name: str, ring: Sequence[Sequence[float]],
                   normalize: float | None = None, comment: str = "") -> str:
    """The HyperFun object ``name(x[3], a[1])`` whose value is the polygon's field.

    Parameters
    ----------
    ring : (n, 2) float
        The polygon's vertices, mm (as :func:`frep.polygon.polygon_field` takes them).
    normalize : float, optional
        Return the normalised field with this length scale ``L``, mm.
    """
    writer = _Writer(gradient=normalize is not None)
    value, gx, gy = writer.emit(polygon_field(ring).field)
    head = [f"-- {line}" if line else "--" for line in comment.splitlines()]
    if normalize is None:
        result = f"  {name} = {value};"
    else:
        result = (f"  {name} = {value} / sqrt(({value} / {hf_number(normalize)})^2"
                  f" + {gx}^2 + {gy}^2);")
    return "\n".join([*head, f"{name}(x[3], a[1])", "{", *writer.lines, result, "}", ""])
