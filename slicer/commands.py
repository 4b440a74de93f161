"""Subcommands contributed by other packages to the ``frepslice`` parser."""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["registered"]

AddCommand = Callable[[argparse._SubParsersAction], None]


def registered() -> list[AddCommand]:
    """Functions that each add subcommands to the main parser."""
    from slicer import mesh_export, preview_cli

    return [preview_cli.add_commands, mesh_export.add_commands]
