"""A ``multipart/form-data`` body (RFC 7578) of one file and a few text fields."""

from __future__ import annotations

import secrets
from collections.abc import Mapping

__all__ = ["encode"]


def encode(field: str, filename: str, data: bytes, fields: Mapping[str, str] | None = None,
           boundary: str | None = None) -> tuple[bytes, str]:
    """Return the body and its ``Content-Type`` header value.

    Parameters
    ----------
    field : str
        Form field name of the file (OctoPrint's is ``file``).
    filename : str
        The file's name as the server will store it; quotes and line breaks are refused.
    data : bytes
        The file's content, sent as it is.
    fields : Mapping[str, str]
        Text fields sent before the file (``select``, ``print``, ``path``).
    boundary : str | None
        The part separator; a random one by default (tests pass a fixed one).
    """
    fields = fields or {}
    for text in (field, filename, *fields, *fields.values()):
        if any(c in text for c in '"\r\n\\'):
            raise ValueError(f"cannot send {text!r} in a form: quotes, backslashes and line "
                             f"breaks are not allowed")
    boundary = boundary or f"frepslice-{secrets.token_hex(16)}"
    if boundary.encode() in data:  # astronomically rare with a random boundary
        raise ValueError("the boundary occurs in the file; use another")
    dash = f"--{boundary}\r\n".encode()
    parts = []
    for name, value in fields.items():
        parts += [dash, f'Content-Disposition: form-data; name="{name}"\r\n\r\n'.encode(),
                  value.encode("utf-8"), b"\r\n"]
    parts += [dash,
              f'Content-Disposition: form-data; name="{field}"; filename="{filename}"\r\n'
              .encode(),
              b"Content-Type: application/octet-stream\r\n\r\n", data, b"\r\n",
              f"--{boundary}--\r\n".encode()]
    return b"".join(parts), f"multipart/form-data; boundary={boundary}"
