"""Where numba keeps the compiled kernels: a directory named by a digest of their sources.

numba's disk cache checks only the file that defines a cached function, so a
kernel that inlines code from another module (the tile tree calls the dense and
interval interpreters; all read the opcode numbers) would load stale machine
code after that module changed. Naming the cache directory by a digest of every
kernel source makes any change start a fresh cache. Imported by each kernel
module before its first ``@njit``, since numba fixes a function's cache
location when it is decorated. A ``NUMBA_CACHE_DIR`` set by the user is kept.
Old digests' directories are left in place (a few MB each), so environments of
different versions can share a home directory without recompiling each other out.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ["CACHE_DIR", "source_digest"]

_SOURCES = ("cachedir.py", "dense.py", "interval.py", "opcodes.py", "render.py")


def source_digest() -> str:
    """Hex digest of the kernels' sources (and the bound they share with frep.ratios)."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in [here / name for name in _SOURCES] + [here.parent / "ratios.py"]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _choose() -> str:
    if numba.config.CACHE_DIR:  # the user's NUMBA_CACHE_DIR
        return str(numba.config.CACHE_DIR)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    path = os.path.join(base, "frepslice", "numba", source_digest())
    try:
        os.makedirs(path, exist_ok=True)
    except OSError:
        return ""  # numba's own choice (beside the sources, or its user-wide fallback)
    numba.config.CACHE_DIR = path
    return path


#: The directory numba caches the kernels in ("" if numba chooses).
CACHE_DIR = _choose()
