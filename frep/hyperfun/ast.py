"""Syntax tree of HyperFun programs; every node keeps its line and column."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

__all__ = [
    "ArrayArg", "Assign", "AssignIndex", "AssignList", "BinOp", "BodyCall", "Call",
    "Expr", "If", "Index", "Node", "Num", "Object", "Program", "Stmt", "Str", "Unary",
    "VarRef", "While",
]


@dataclass(frozen=True, slots=True)
class Node:
    """Base of all nodes: 1-based ``line`` and ``col`` of the first token."""

    line: int
    col: int


@dataclass(frozen=True, slots=True)
class Num(Node):
    """A numeric literal."""

    value: float


@dataclass(frozen=True, slots=True)
class VarRef(Node):
    """A scalar local variable."""

    name: str


@dataclass(frozen=True, slots=True)
class Index(Node):
    """``array[index]``, 1-based; ``array`` is ``x``, ``a``, ``s`` or a local array."""

    array: str
    index: Expr


@dataclass(frozen=True, slots=True)
class Unary(Node):
    """``op operand`` for ``-``, ``+``, ``~`` and ``not``."""

    op: str
    operand: Expr


@dataclass(frozen=True, slots=True)
class BinOp(Node):
    """``left op right``: arithmetic, set, comparison and logical operators."""

    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True, slots=True)
class ArrayArg(Node):
    """An array passed by name to a library function or an object."""

    name: str


@dataclass(frozen=True, slots=True)
class Str(Node):
    """A string argument."""

    text: str


@dataclass(frozen=True, slots=True)
class Call(Node):
    """A built-in or library function call (``name`` lower-case)."""

    name: str
    args: tuple[Expr | ArrayArg | Str, ...]


@dataclass(frozen=True, slots=True)
class BodyCall(Node):
    """A call of an earlier object: ``name(xarr, aarr[, sarr])``."""

    name: str
    arrays: tuple[ArrayArg, ...]


Expr = Union[Num, VarRef, Index, Unary, BinOp, Call, BodyCall]


@dataclass(frozen=True, slots=True)
class Assign(Node):
    """``name = expr;``"""

    name: str
    value: Expr


@dataclass(frozen=True, slots=True)
class AssignIndex(Node):
    """``array[index] = expr;`` (``array`` may be ``s``)."""

    array: str
    index: Expr
    value: Expr


@dataclass(frozen=True, slots=True)
class AssignList(Node):
    """``array = [n1, n2, ...];`` with exactly the array's size of literals."""

    array: str
    values: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class If(Node):
    """``if cond then ... [else ...] endif;``"""

    cond: Expr
    then: tuple[Stmt, ...]
    orelse: tuple[Stmt, ...]


@dataclass(frozen=True, slots=True)
class While(Node):
    """``while cond loop ... endloop;``"""

    cond: Expr
    body: tuple[Stmt, ...]


Stmt = Union[Assign, AssignIndex, AssignList, If, While]


@dataclass(frozen=True, slots=True)
class Object(Node):
    """One object (body): its array sizes, local arrays, statements and result."""

    name: str
    xdim: int
    adim: int
    sdim: int
    arrays: tuple[tuple[str, int], ...]
    body: tuple[Stmt, ...]
    result: Expr


@dataclass(frozen=True, slots=True)
class Program:
    """All objects of a file in text order."""

    objects: tuple[Object, ...]

    def find(self, name: str) -> Object | None:
        """The object called ``name`` (case-insensitive), or None."""
        key = name.lower()
        return next((o for o in self.objects if o.name == key), None)
