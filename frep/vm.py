"""Read ``.vm`` models (the SSA text of Fidget and libfive Studio exports) as shapes.

A file is one expression: lines ``NAME OP ARGS...``, ``#`` comments, the last
clause the value. The format's solid is where the value is < 0, so the field is
its negation (FRep: >= 0 inside). A file without ``var-z`` is a 2D outline, a
prism along z. The text is parsed, never executed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

from frep.box import Box
from frep.errors import ModelFileError
from frep.expr import BinOp, Const, Expr, Select, UnOp, X, Y, Z, as_expr, binary, unary
from frep.shape import Shape

__all__ = ["DEFAULT_BOX", "VmError", "load", "loads"]

#: Bounding box (model units) when none is given: as for HyperFun models.
DEFAULT_BOX = Box.of((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))


class VmError(ModelFileError):
    """A malformed ``.vm`` file: ``file:line: message``."""

    def __init__(self, message: str, path: str = "<string>", line: int = 0, col: int = 0) -> None:
        super().__init__(message, path, line, col)
        self.args = (f"{path}:{line}: {message}",)

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.message}"


def _round(a: Expr) -> Expr:
    # Half away from zero, as Rust's f32::round.
    return binary(BinOp.MUL, unary(UnOp.SIGN, a),
                  unary(UnOp.FLOOR, binary(BinOp.ADD, unary(UnOp.ABS, a), 0.5)))


def _fract_hash(t: Expr) -> Expr:
    """A deterministic pseudo-random value in [0, 1) of ``t`` (a sine hash)."""
    h = binary(BinOp.MUL, unary(UnOp.SIN, binary(BinOp.MUL, t, 12.9898)), 43758.5453)
    return binary(BinOp.SUB, h, unary(UnOp.FLOOR, h))


def _mod(a: Expr, b: Expr) -> Expr:
    # The least non-negative remainder: fmod, shifted up by |b| where it is negative.
    r = binary(BinOp.MOD, a, b)
    return Select(binary(BinOp.LT, r, 0.0), binary(BinOp.ADD, r, unary(UnOp.ABS, b)), r)


_UNARY: dict[str, Callable[[Expr], Expr]] = {
    **{name: (lambda op: lambda a: unary(op, a))(op) for name, op in (
        ("abs", UnOp.ABS), ("neg", UnOp.NEG), ("sqrt", UnOp.SQRT), ("square", UnOp.SQUARE),
        ("floor", UnOp.FLOOR), ("ceil", UnOp.CEIL), ("sin", UnOp.SIN), ("cos", UnOp.COS),
        ("tan", UnOp.TAN), ("asin", UnOp.ASIN), ("acos", UnOp.ACOS), ("atan", UnOp.ATAN),
        ("ln", UnOp.LOG), ("exp", UnOp.EXP))},
    "round": _round,
    "not": lambda a: binary(BinOp.EQ, a, 0.0),
    "rand": _fract_hash,
}

_BINARY: dict[str, Callable[[Expr, Expr], Expr]] = {
    **{name: (lambda op: lambda a, b: binary(op, a, b))(op) for name, op in (
        ("add", BinOp.ADD), ("sub", BinOp.SUB), ("mul", BinOp.MUL), ("div", BinOp.DIV),
        ("min", BinOp.MIN), ("max", BinOp.MAX), ("atan2", BinOp.ATAN2))},
    "mod": _mod,
    "compare": lambda a, b: binary(BinOp.SUB, binary(BinOp.GT, a, b), binary(BinOp.LT, a, b)),
    "and": lambda a, b: Select(a, b, Const(0.0)),
    "or": lambda a, b: Select(a, a, b),
    "mix": lambda a, b: _fract_hash(binary(BinOp.ADD, a, binary(BinOp.MUL, b, 78.233))),
}

_VARS = {"var-x": X, "var-y": Y, "var-z": Z}


def _arity(op: str) -> int | None:
    if op == "const":
        return 1
    if op in _VARS:
        return 0
    if op in _UNARY:
        return 1
    if op in _BINARY:
        return 2
    return None


def _parse_const(text: str, path: str, line: int) -> float:
    try:
        value = float(text)
    except ValueError:
        raise VmError(f"const: expected a number, got {text!r}", path, line) from None
    if not math.isfinite(value):
        raise VmError(f"const: expected a finite number, got {text!r}", path, line)
    return value


def parse(text: str, path: str = "<string>") -> tuple[Expr, bool]:
    """The value of the last clause of ``text`` (the format's sign) and whether it uses z.

    Raises
    ------
    VmError
        On an unknown op or name, a wrong argument count, a name defined twice or
        a file without clauses.
    """
    names: dict[str, Expr] = {}
    last: Expr | None = None
    uses_z = False
    for number, raw in enumerate(text.splitlines(), start=1):
        words = raw.split("#", 1)[0].split()
        if not words:
            continue
        if len(words) < 2:
            raise VmError(f"expected 'NAME OP ARGS...', got {raw.strip()!r}", path, number)
        name, op, args = words[0], words[1], words[2:]
        want = _arity(op)
        if want is None:
            raise VmError(f"unknown op {op!r}", path, number)
        if len(args) != want:
            raise VmError(f"{op} takes {want} argument{'s' if want != 1 else ''}, "
                          f"got {len(args)}", path, number)
        if name in names:
            raise VmError(f"{name!r} is defined twice", path, number)
        if op == "const":
            node: Expr = Const(_parse_const(args[0], path, number))
        elif op in _VARS:
            node = _VARS[op]
            uses_z |= op == "var-z"
        else:
            try:
                vals = [names[a] for a in args]
            except KeyError as exc:
                raise VmError(f"unknown name {exc.args[0]!r}", path, number) from None
            node = (_UNARY[op] if want == 1 else _BINARY[op])(*vals)  # type: ignore[operator]
        names[name] = node
        last = node
    if last is None:
        raise VmError("no clauses (an empty model)", path, 1)
    return last, uses_z


def loads(text: str, path: str = "<string>", *, bbox: Box | None = None) -> Shape:
    """The solid of ``.vm`` text: the field is minus its last clause.

    ``bbox`` (model units) defaults to :data:`DEFAULT_BOX`; a 2D file (no
    ``var-z``) is a prism over the box's z range, cut by flat caps there.
    """
    value, uses_z = parse(text, path)
    box = DEFAULT_BOX if bbox is None else bbox
    field = unary(UnOp.NEG, as_expr(value))
    if not uses_z:  # a prism: cut to the box's z range by flat caps
        slab = binary(BinOp.MIN, binary(BinOp.SUB, Z, box.lo[2]), binary(BinOp.SUB, box.hi[2], Z))
        field = binary(BinOp.MIN, field, slab)
    return Shape(field, box)


def load(path: str | Path, *, bbox: Box | None = None) -> Shape:
    """Read a ``.vm`` file; see :func:`loads`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise VmError(f"not UTF-8 text ({exc.reason})", str(p), 1) from None
    return loads(text, str(p), bbox=bbox)
