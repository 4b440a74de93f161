"""HyperFun tokens: case-insensitive names, unsigned numbers, ``--`` comments.

As in the reference scanner (C's ``isalpha``/``isdigit`` in the "C" locale), letters
and digits are ASCII only: ``x[1]²`` or an Arabic-Indic digit is an unknown lexem,
not a number.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from frep.hyperfun.errors import HyperFunSyntaxError

__all__ = ["RESERVED", "Tok", "Token", "tokenize"]

MAX_NAME = 256
RESERVED = frozenset(
    "array if then else endif while loop endloop and or not xor x a s".split()
)


class Tok(enum.Enum):
    """Token kinds."""

    NAME = "identifier"
    NUMBER = "number"
    STRING = "string"
    OP = "operator"
    WORD = "reserved word"
    EOF = "end of file"


@dataclass(frozen=True, slots=True)
class Token:
    """One token; ``text`` is lower-cased for names and reserved words."""

    kind: Tok
    text: str
    line: int
    col: int
    value: float = 0.0


_OPS2 = ("<=", ">=", "/=")
_LETTERS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ")
_DIGITS = frozenset("0123456789")
_NAME_CHARS = _LETTERS | _DIGITS | {"_"}
_OPS1 = set("^+-~/*&|\\@,;=()[]{}<>")


def tokenize(src: str, path: str, warnings: list[str]) -> list[Token]:
    """Split ``src`` into tokens, ending with an EOF token.

    CRLF is accepted (the reference rejects ``\\r``); numbers with a leading zero
    (``05``) or a zero-led exponent (``1e-05``) are accepted with a warning.
    """
    toks: list[Token] = []
    i, line, col0 = 0, 1, 0
    n = len(src)
    while i < n:
        c = src[i]
        col = i - col0 + 1
        if c == "\n":
            i, line, col0 = i + 1, line + 1, i + 1
        elif c in " \t\r":
            i += 1
        elif src.startswith("--", i):
            j = src.find("\n", i)
            i = n if j < 0 else j
        elif c in _LETTERS:
            j = i + 1
            while j < n and src[j] in _NAME_CHARS:
                j += 1
            text = src[i:j].lower()
            if len(text) > MAX_NAME:
                raise HyperFunSyntaxError("Very long identifier", path, line, col)
            kind = Tok.WORD if text in RESERVED else Tok.NAME
            toks.append(Token(kind, text, line, col))
            i = j
        elif c in _DIGITS or (c == "." and i + 1 < n and src[i + 1] in _DIGITS):
            j, value = _number(src, i, path, line, col, warnings)
            toks.append(Token(Tok.NUMBER, src[i:j], line, col, value))
            i = j
        elif c == '"':
            j = src.find('"', i + 1)
            k = src.find("\n", i + 1)
            if j < 0 or (0 <= k < j):
                raise HyperFunSyntaxError("Second quotation mark expected", path, line, col)
            toks.append(Token(Tok.STRING, src[i + 1:j], line, col))
            i = j + 1
        elif src[i:i + 2] in _OPS2:
            toks.append(Token(Tok.OP, src[i:i + 2], line, col))
            i += 2
        elif c in _OPS1:
            toks.append(Token(Tok.OP, c, line, col))
            i += 1
        else:
            raise HyperFunSyntaxError(f"Unknown lexem found: {c!r}", path, line, col)
    toks.append(Token(Tok.EOF, "", line, i - col0 + 1))
    return toks


def _digits(src: str, j: int) -> int:
    while j < len(src) and src[j] in _DIGITS:
        j += 1
    return j


def _number(src: str, i: int, path: str, line: int, col: int,
            warnings: list[str]) -> tuple[int, float]:
    j = _digits(src, i)
    if j - i > 1 and src[i] == "0":
        warnings.append(f"{path}:{line}:{col}: number with a leading zero "
                        f"(the reference interpreter rejects it)")
    if j < len(src) and src[j] == ".":
        j = _digits(src, j + 1)
    if j < len(src) and src[j] in "eE":
        k = j + 1
        if k < len(src) and src[k] in "+-":
            k += 1
        m = _digits(src, k)
        if m == k:
            raise HyperFunSyntaxError("Wrong format of number", path, line, col)
        if src[k] == "0":
            warnings.append(f"{path}:{line}:{col}: exponent with a leading zero "
                            f"(the reference interpreter rejects it)")
        j = m
    if j < len(src) and src[j] in _NAME_CHARS:
        raise HyperFunSyntaxError("Wrong format of number", path, line, col)
    value = float(src[i:j])
    if math.isinf(value):
        warnings.append(f"{path}:{line}:{col}: {src[i:j][:40]} overflows to infinity")
    return j, value
