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
    edges: int = 0
    nodes: int = 0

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
        if isinstance(e, RFunc):
            if e.alpha != 0.0:
                raise ValueError("only R0 formulas are written")
            (a, ax, ay), (b, bx, by) = self.emit(e.a), self.emit(e.b)
            self.nodes += 1
            k = self.nodes
            op = "&" if e.kind is RKind.INTERSECTION else "|"
            self.lines.append(f"  n{k} = {a} {op} {b};")
            if self.gradient:
                sign = "-" if e.kind is RKind.INTERSECTION else "+"
                self.lines.append(f"  s{k} = sqrt({a}^2 + {b}^2);")
                for axis, da, db in (("x", ax, bx), ("y", ay, by)):
                    self.lines.append(f"  d{axis}{k} = (1 {sign} {a} / s{k}) * {da}"
                                      f" + (1 {sign} {b} / s{k}) * {db};")
            return f"n{k}", f"dx{k}", f"dy{k}"
        self.edges += 1
        k = self.edges
        a, b, c = self._linear(e)
        self.lines.append(f"  e{k} = {_term(a, 'x[1]', True)}{_term(b, 'x[2]')}{_term(c)};")
        return f"e{k}", f"({hf_number(a)})", f"({hf_number(b)})"


def _term(value: float, factor: str = "", first: bool = False) -> str:
    """`` + v * factor`` or `` - |v| * factor`` (``v * factor`` first in a sum)."""
    text = hf_number(abs(value)) + (f" * {factor}" if factor else "")
    if first:
        return f"-{text}" if value < 0 else text
    return f" - {text}" if value < 0 else f" + {text}"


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
    head.append("-- e1, e2, ...: the edges' half-planes (inward unit normals);")
    head.append("-- n1, n2, ...: the formula's nodes"
                + (", with their gradients dx, dy" if normalize is not None else ""))
    if normalize is None:
        result = f"  {name} = {value};"
    else:
        # The gradient's terms grouped, as frep.operations.normalize sums them: the
        # same roundings, and the bounded form frep.ratios reads.
        result = (f"  {name} = {value} / sqrt(({value} / {hf_number(normalize)})^2"
                  f" + ({gx}^2 + {gy}^2));")
    return "\n".join([*head, f"{name}(x[3], a[1])", "{", *writer.lines, result, "}", ""])
