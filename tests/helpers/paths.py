"""Where things are: the repository's root, and the models shared beside it.

The shared folder, ``shared/`` next to the repository, is not part of it: tests
that read it skip, saying where they looked, when it is absent.
"""

from __future__ import annotations

from pathlib import Path

import pytest

#: The repository's root (this file is ``tests/helpers/paths.py``).
REPOSITORY = Path(__file__).resolve().parents[2]

#: The shared folder: ``shared/`` next to the repository.
SHARED = (REPOSITORY / ".." / "shared").resolve()


def shared_path(*parts: str) -> Path:
    """The path ``parts`` under the shared folder, whether or not it exists."""
    return SHARED.joinpath(*parts)


def require_shared(*parts: str) -> Path:
    """The path ``parts`` under the shared folder; skips the calling test when it is absent."""
    path = shared_path(*parts)
    if not path.exists():
        pytest.skip(f"shared models not found at {path} (expected beside the repository)")
    return path
