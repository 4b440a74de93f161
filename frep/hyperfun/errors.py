"""Errors of the HyperFun reader: all located ``file:line:col: message``."""

from __future__ import annotations

from frep.errors import ModelFileError

__all__ = ["HyperFunError", "HyperFunLimitError", "HyperFunSyntaxError"]


class HyperFunError(ModelFileError):
    """Base class of HyperFun model errors."""


class HyperFunSyntaxError(HyperFunError):
    """The text is not a valid HyperFun program (the message says what was expected)."""


class HyperFunLimitError(HyperFunError):
    """A size or iteration cap was exceeded while reading or lowering a model."""
