"""Exceptions of the print-server client; each message is one line a user can act on."""

from __future__ import annotations

__all__ = ["ConfigError", "Forbidden", "NotFound", "PrinterBusy", "Rejected", "ServerError",
           "Unreachable", "UploadInterrupted"]


class ServerError(Exception):
    """Base class: the print server could not do what was asked. Messages never hold the
    API key."""


class Unreachable(ServerError):
    """No answer from the server (refused, timed out, name unknown, TLS failed), after
    the retries. ``reached`` is false when no attempt can have got to the server (refused
    connections, unknown names)."""

    def __init__(self, message: str, reached: bool = True) -> None:
        super().__init__(message)
        self.reached = reached


class Rejected(ServerError):
    """The server answered a 4xx (or a final 5xx) status; ``status`` is the code."""

    def __init__(self, message: str, status: int) -> None:
        super().__init__(message)
        self.status = status


class Forbidden(Rejected):
    """401 or 403: the API key is wrong, missing or lacks a permission."""


class NotFound(Rejected):
    """404: no such file, folder or endpoint."""


class PrinterBusy(ServerError):
    """A print was asked for while the printer is not operational or is busy."""


class UploadInterrupted(ServerError):
    """The upload broke off; the message says whether a partial file is on the server."""


class ConfigError(ValueError):
    """A connection setting is invalid; the message names the file (or option) and key."""
