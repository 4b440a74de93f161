"""Output files written whole or not at all: a temporary file beside the target, renamed over it."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_file", "write_atomic"]


@contextmanager
def atomic_file(path: str | os.PathLike[str], mode: str = "wb",
                **kwargs: Any) -> Iterator[IO[Any]]:
    """A file to write that replaces ``path`` only if the block ends without an error.

    The temporary file sits in the target's folder (so the rename is atomic)
    and is removed on any failure, Ctrl-C included: no half-written output is
    ever left. The result gets the permissions ``open`` would give a new file
    (0666 less the umask), so print servers and other users can read it.
    ``mode`` and ``kwargs`` are as for :func:`open` (``"w"`` with an
    ``encoding`` for text).
    """
    target = Path(path).resolve()
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, mode, **kwargs) as f:
            yield f
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic(path: str | os.PathLike[str], data: str | bytes) -> None:
    """Write ``data`` (text as UTF-8 with ``\\n`` line ends, or bytes) to ``path`` atomically."""
    if isinstance(data, str):
        with atomic_file(path, "w", encoding="utf-8", newline="\n") as f:
            f.write(data)
    else:
        with atomic_file(path, "wb") as f:
            f.write(data)


def _umask() -> int:
    # The umask can only be read by setting it; put it straight back.
    mask = os.umask(0o22)
    os.umask(mask)
    return mask
