"""Subcommands contributed by other packages to the ``frepslice`` parser."""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["registered"]

AddCommand = Callable[[argparse._SubParsersAction], None]


def registered() -> list[AddCommand]:
    """Functions that each add subcommands to the main parser."""
    from slicer.cli import mesh as mesh_export
    from slicer.cli import preview as preview_cli
    from slicer.cli import printer as printers_cli
    from slicer.cli import render as render_cli
    from slicer.cli import send as send_cli
    from slicer.cli.print_job import open_model

    def add_printing(sub: argparse._SubParsersAction) -> None:
        printers_cli.add_commands(sub, open_model=open_model)

    return [preview_cli.add_commands, render_cli.add_commands, mesh_export.add_commands,
            add_printing, send_cli.add_commands]
