"""Errors of the slicer caused by the model or settings (shown to users without traceback)."""

from __future__ import annotations

__all__ = ["SlicingError"]


class SlicingError(Exception):
    """The model cannot be sliced as asked (unbounded, too large, empty, ...)."""
