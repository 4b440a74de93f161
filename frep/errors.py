"""Errors of the modeling kernel: user mistakes carry where they happened."""

from __future__ import annotations

__all__ = ["FrepError", "ModelFileError"]


class FrepError(Exception):
    """Base class of errors caused by a model or its input (shown to users without traceback)."""


class ModelFileError(FrepError):
    """An error located in a model file: ``file:line:col: message``."""

    def __init__(self, message: str, path: str = "<string>", line: int = 0, col: int = 0) -> None:
        self.path, self.line, self.col, self.message = path, line, col, message
        super().__init__(f"{path}:{line}:{col}: {message}")

    def __reduce__(self) -> tuple[type, tuple[str, str, int, int]]:
        # Pickled whole, so an error raised in a forked worker reads the same in the parent.
        return type(self), (self.message, self.path, self.line, self.col)
