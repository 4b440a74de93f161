"""Recursive-descent parser for HyperFun, following the reference interpreter's grammar.

Precedence, loosest first: ``and or`` (one level), comparisons (chained on 0/1
values), ``+ - | & \\ @`` (one level), ``* /``, ``^`` (left-associative), unary
``- + ~`` (tighter than ``^``). All binary levels are left-associative.
"""

from __future__ import annotations

import math

from frep.hyperfun import ast
from frep.hyperfun.catalog import QUIRK_NOTES, signature
from frep.hyperfun.errors import HyperFunLimitError, HyperFunSyntaxError
from frep.hyperfun.lexer import Tok, Token, tokenize

__all__ = ["MAX_AST_NODES", "MAX_ARRAY_SIZE", "MAX_DEPTH", "MAX_SOURCE_CHARS", "parse"]

MAX_SOURCE_CHARS = 2_000_000
MAX_AST_NODES = 200_000
MAX_DEPTH = 120
MAX_ARRAY_SIZE = 100_000

_ADD = ("+", "-", "|", "&", "\\", "@")
_CMP = ("<", "<=", ">", ">=", "=", "/=")


def parse(src: str, path: str = "<string>", warnings: list[str] | None = None) -> ast.Program:
    """Parse HyperFun source text into a :class:`~frep.hyperfun.ast.Program`.

    Raises
    ------
    HyperFunSyntaxError
        ``file:line:col: message`` saying what was expected.
    HyperFunLimitError
        The source, its syntax tree or its nesting is too large.
    """
    if len(src) > MAX_SOURCE_CHARS:
        raise HyperFunLimitError(
            f"source has {len(src)} characters, more than the limit {MAX_SOURCE_CHARS}", path, 1, 1)
    warn = warnings if warnings is not None else []
    return _Parser(tokenize(src, path, warn), path, warn).program()


class _Parser:
    def __init__(self, toks: list[Token], path: str, warnings: list[str]) -> None:
        self.toks, self.pos, self.path = toks, 0, path
        self.warnings = warnings
        self.nodes = 0
        self.depth = 0
        self.bodies: dict[str, ast.Object] = {}
        # per object
        self.scalars: set[str] = set()
        self.arrays: dict[str, int] = {}
        self.dims: dict[str, int] = {}
        self.name = ""

    # -- token helpers --------------------------------------------------------------
    @property
    def tok(self) -> Token:
        return self.toks[self.pos]

    def at(self, *texts: str) -> bool:
        t = self.tok
        return t.kind in (Tok.OP, Tok.WORD) and t.text in texts

    def take(self) -> Token:
        t = self.toks[self.pos]
        if t.kind is not Tok.EOF:
            self.pos += 1
        return t

    def error(self, message: str, tok: Token | None = None) -> HyperFunSyntaxError:
        t = tok or self.tok
        found = "end of file" if t.kind is Tok.EOF else repr(t.text) if len(t.text) <= 40 \
            else f"{t.text[:30]!r}... ({len(t.text)} characters)"
        return HyperFunSyntaxError(f"{message} (found {found})", self.path, t.line, t.col)

    def expect(self, text: str, message: str) -> Token:
        if not self.at(text):
            raise self.error(message)
        return self.take()

    def node(self, cls, tok: Token, *args):  # type: ignore[no-untyped-def]
        self.nodes += 1
        if self.nodes > MAX_AST_NODES:
            raise HyperFunLimitError(
                f"program has more than {MAX_AST_NODES} syntax nodes", self.path, tok.line, tok.col)
        return cls(tok.line, tok.col, *args)

    def nest(self, tok: Token) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise HyperFunLimitError(
                f"nesting deeper than {MAX_DEPTH} levels", self.path, tok.line, tok.col)

    # -- program and objects ----------------------------------------------------------
    def program(self) -> ast.Program:
        objects = [self.object()]
        while self.tok.kind is not Tok.EOF:
            objects.append(self.object())
        return ast.Program(tuple(objects))

    def size(self) -> int:
        t = self.tok
        if t.kind is not Tok.NUMBER:
            raise self.error("Real number expected")
        self.take()
        rounded = _hf_round(t.value)  # a float: 1e999 rounds to inf, never to an int
        if rounded > MAX_ARRAY_SIZE:
            raise HyperFunLimitError(
                f"array size {t.text[:40]} exceeds the limit {MAX_ARRAY_SIZE}",
                self.path, t.line, t.col)
        if not rounded >= 1:
            raise self.error("Array size must be greater zero", t)
        return int(rounded)

    def dim(self, letter: str) -> int:
        self.expect(letter, f'"{letter.upper()}" expected')
        self.expect("[", "Left bracket expected")
        n = self.size()
        self.expect("]", "Right bracket expected")
        return n

    def object(self) -> ast.Object:
        head = self.tok
        if head.kind is not Tok.NAME:
            raise self.error("Body name expected")
        self.take()
        if head.text in self.bodies:
            raise self.error("Body name is not unique", head)
        self.expect("(", "Left parenthes expected")
        xdim = self.dim("x")
        self.expect(",", "Comma expected")
        adim = self.dim("a")
        sdim = 1
        if self.at(","):
            self.take()
            sdim = self.dim("s")
        self.expect(")", "Right parenthes expected")
        self.expect("{", "Left brace expected")
        self.name, self.scalars, self.arrays = head.text, set(), {}
        self.dims = {"x": xdim, "a": adim, "s": sdim}
        decls: list[tuple[str, int]] = []
        while self.at("array"):
            self.take()
            while True:
                t = self.tok
                if t.kind is not Tok.NAME:
                    raise self.error("Identifier expected")
                self.take()
                if t.text in self.arrays or t.text == self.name or t.text in self.bodies:
                    raise self.error("Identifier is already declared", t)
                self.expect("[", "Left bracket expected")
                n = self.size()
                self.expect("]", "Right bracket expected")
                self.arrays[t.text] = n
                decls.append((t.text, n))
                if not self.at(","):
                    break
                self.take()
            self.expect(";", "Semicolon expected")
        body = self.stmts(final=True)
        # stmts(final=True) stops at "NAME =" with NAME the object's name
        self.take()
        self.take()
        result = self.expr()
        self.expect(";", "Semicolon expected")
        self.expect("}", "Right brace expected")
        obj = ast.Object(head.line, head.col, head.text, xdim, adim, sdim,
                         tuple(decls), tuple(body), result)
        self.bodies[head.text] = obj
        return obj

    # -- statements -------------------------------------------------------------------
    def stmts(self, final: bool = False) -> list[ast.Stmt]:
        out: list[ast.Stmt] = []
        while True:
            t = self.tok
            if t.kind is Tok.NAME:
                nxt = self.toks[self.pos + 1]
                if t.text == self.name and nxt.kind is Tok.OP and nxt.text == "=":
                    if final:
                        return out
                    raise self.error("Reserved word expected before the object's result", t)
                out.append(self.assignment())
            elif self.at("s"):
                out.append(self.assignment())
            elif self.at("if"):
                out.append(self.if_stmt())
            elif self.at("while"):
                out.append(self.while_stmt())
            elif final:
                raise self.error("Body name expected")
            else:
                return out

    def assignment(self) -> ast.Stmt:
        t = self.take()
        name = t.text
        if self.at("["):
            if name != "s" and name not in self.arrays:
                raise self.error("Unassigned identificator used in expression", t)
            self.take()
            index = self.expr()
            self.expect("]", "Right bracket expected")
            self.expect("=", "Assign mark expected")
            value = self.expr()
            self.expect(";", "Semicolon expected")
            return self.node(ast.AssignIndex, t, name, index, value)
        if not self.at("="):
            raise self.error("Left bracket or assign mark expected")
        self.take()
        if self.at("["):
            if name != "s" and name not in self.arrays:
                raise self.error("Only array name expected", t)
            values = self.number_list(self.dims.get(name) or self.arrays[name])
            self.expect(";", "Semicolon expected")
            return self.node(ast.AssignList, t, name, values)
        if name == "s" or name in self.arrays:
            raise self.error("Left bracket expected", t)
        if name in self.bodies or signature(name) is not None:
            raise self.error("Identifier expected (name of a function or object)", t)
        value = self.expr()
        self.expect(";", "Semicolon expected")
        self.scalars.add(name)  # declared once its first assignment is complete
        return self.node(ast.Assign, t, name, value)

    def number_list(self, size: int) -> tuple[float, ...]:
        start = self.take()
        values: list[float] = []
        while True:
            sign = 1.0
            if self.at("+", "-"):
                sign = -1.0 if self.take().text == "-" else 1.0
            t = self.tok
            if t.kind is not Tok.NUMBER:
                raise self.error("Real number expected")
            self.take()
            values.append(sign * t.value)
            if not self.at(","):
                break
            self.take()
        self.expect("]", "Right bracket expected")
        if len(values) != size:
            raise HyperFunSyntaxError(
                f"Wrong number of items in array: {len(values)} given, size is {size}",
                self.path, start.line, start.col)
        return tuple(values)

    def if_stmt(self) -> ast.If:
        t = self.take()
        self.nest(t)
        cond = self.bexpr()
        self.expect("then", 'Reserved word "then" expected')
        then = self.stmts()
        orelse: list[ast.Stmt] = []
        if self.at("else"):
            self.take()
            orelse = self.stmts()
        elif not self.at("endif"):
            raise self.error('Reserved words "else" or "endif" expected')
        self.expect("endif", 'Reserved word "endif" expected')
        self.expect(";", "Semicolon expected")
        self.depth -= 1
        return self.node(ast.If, t, cond, tuple(then), tuple(orelse))

    def while_stmt(self) -> ast.While:
        t = self.take()
        self.nest(t)
        cond = self.bexpr()
        self.expect("loop", 'Reserved word "loop" expected')
        body = self.stmts()
        self.expect("endloop", 'Reserved word "endloop" expected')
        self.expect(";", "Semicolon expected")
        self.depth -= 1
        return self.node(ast.While, t, cond, tuple(body))

    # -- conditions -------------------------------------------------------------------
    def bexpr(self) -> ast.Expr:
        left = self.cmp()
        while self.at("and", "or"):
            t = self.take()
            left = self.node(ast.BinOp, t, t.text, left, self.cmp())
        return left

    def cmp(self) -> ast.Expr:
        left = self.bprim()
        while self.at(*_CMP):
            t = self.take()
            left = self.node(ast.BinOp, t, t.text, left, self.bprim())
        return left

    def bprim(self) -> ast.Expr:
        t = self.tok
        if self.at("not"):
            self.take()
            self.nest(t)
            operand = self.bprim()
            self.depth -= 1
            return self.node(ast.Unary, t, "not", operand)
        if self.at("("):
            # "(" bexpr ")"; when an arithmetic operator follows, the group was
            # the first operand of an expression: ``(a + b) * 2 > c``.
            self.take()
            self.nest(t)
            inner = self.bexpr()
            self.expect(")", "Right parenthes expected")
            self.depth -= 1
            if self.at("^", "*", "/", *_ADD):
                return self.expr(first=inner)
            return inner
        return self.expr()

    # -- expressions ------------------------------------------------------------------
    def expr(self, first: ast.Expr | None = None) -> ast.Expr:
        left = self.term(first)
        while self.at(*_ADD):
            t = self.take()
            left = self.node(ast.BinOp, t, t.text, left, self.term())
        return left

    def term(self, first: ast.Expr | None = None) -> ast.Expr:
        left = self.power(first)
        while self.at("*", "/"):
            t = self.take()
            left = self.node(ast.BinOp, t, t.text, left, self.power())
        return left

    def power(self, first: ast.Expr | None = None) -> ast.Expr:
        left = first if first is not None else self.unary()
        while self.at("^"):
            t = self.take()
            left = self.node(ast.BinOp, t, "^", left, self.unary())
        return left

    def unary(self) -> ast.Expr:
        t = self.tok
        if self.at("-", "+", "~"):
            self.take()
            self.nest(t)
            operand = self.unary()
            self.depth -= 1
            return self.node(ast.Unary, t, t.text, operand)
        return self.primary()

    def primary(self) -> ast.Expr:
        t = self.tok
        if t.kind is Tok.NUMBER:
            self.take()
            return self.node(ast.Num, t, t.value)
        if self.at("("):
            self.take()
            self.nest(t)
            inner = self.expr()
            self.expect(")", "Right parenthes expected")
            self.depth -= 1
            return inner
        if self.at("x", "a", "s"):
            self.take()
            return self.index(t)
        if t.kind is Tok.NAME:
            self.take()
            if self.at("("):
                return self.call(t)
            if t.text in self.arrays:
                return self.index(t)
            if t.text not in self.scalars:
                raise self.error("Unassigned identificator used in expression", t)
            return self.node(ast.VarRef, t, t.text)
        raise self.error("Expression expected")

    def index(self, t: Token) -> ast.Index:
        self.expect("[", "Left bracket expected")
        self.nest(t)
        index = self.expr()
        self.depth -= 1
        self.expect("]", "Right bracket expected")
        return self.node(ast.Index, t, t.text, index)

    def array_arg(self) -> ast.ArrayArg:
        t = self.tok
        if not (self.at("x", "a", "s") or (t.kind is Tok.NAME and t.text in self.arrays)):
            raise self.error("Only array name expected")
        self.take()
        return self.node(ast.ArrayArg, t, t.text)

    def call(self, t: Token) -> ast.Expr:
        self.take()  # "("
        self.nest(t)
        if t.text in self.bodies:
            callee = self.bodies[t.text]
            arrays = [self.array_arg()]
            while self.at(","):
                self.take()
                arrays.append(self.array_arg())
            self.expect(")", "Right parenthes expected")
            self.depth -= 1
            self.check_body_args(t, callee, arrays)
            return self.node(ast.BodyCall, t, t.text, tuple(arrays))
        kinds = signature(t.text)
        if kinds is None:
            raise self.error(f"Unknown function {t.text!r}", t)
        if t.text in QUIRK_NOTES:
            self.warnings.append(f"{self.path}:{t.line}:{t.col}: {QUIRK_NOTES[t.text]}")
        args: list[ast.Expr | ast.ArrayArg | ast.Str] = []
        for i, kind in enumerate(kinds):
            if i:
                self.expect(",", f"Comma expected ({t.text} takes {len(kinds)} arguments)")
            if kind == "A":
                args.append(self.array_arg())
            else:
                args.append(self.expr())
        if self.at(","):
            raise self.error(f"Right parenthes expected ({t.text} takes {len(kinds)} arguments)")
        self.expect(")", "Right parenthes expected")
        self.depth -= 1
        return self.node(ast.Call, t, t.text, tuple(args))

    def check_body_args(self, t: Token, callee: ast.Object, arrays: list[ast.ArrayArg]) -> None:
        want = [callee.xdim, callee.adim] + ([callee.sdim] if len(arrays) == 3 else [])
        if len(arrays) not in (2, 3) or (len(arrays) == 2 and callee.sdim != 1):
            raise self.error(f"Error in argument in function call: {callee.name} takes "
                             f"{'3' if callee.sdim != 1 else '2 or 3'} arrays", t)
        for arr, size in zip(arrays, want, strict=True):
            have = self.dims.get(arr.name) or self.arrays[arr.name]
            if have != size:
                raise HyperFunSyntaxError(
                    f"Error in argument in function call: array {arr.name!r} has size "
                    f"{have}, {callee.name} expects {size}", self.path, arr.line, arr.col)


def _hf_round(v: float) -> float:
    """``HF_round`` on a float, kept a float so infinities pass through."""
    if not math.isfinite(v):
        return v
    c = float(math.ceil(v))
    return c - 1 if c - v > 0.5 else c
