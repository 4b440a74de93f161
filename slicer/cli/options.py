"""Options shared by the commands that read a model or a profile, declared once."""

from __future__ import annotations

import argparse

__all__ = ["DEFAULT_PROFILE", "add_hyperfun_options", "add_keep_position", "add_profile_options",
           "echo_overrides"]

#: :data:`slicer.settings.fdm.DEFAULT_PROFILE`, written out so that building the parser
#: does not import the settings (a third of ``frepslice --help``); a test keeps them equal.
DEFAULT_PROFILE = "prusa-mk3s"


def add_profile_options(p: argparse.ArgumentParser, *, default: str | None = DEFAULT_PROFILE,
                        purpose: str = "") -> None:
    """``-p/--profile`` (a built-in name or a TOML file) and repeatable ``--set KEY=VALUE``.

    ``purpose`` says what the command uses the profile for, e.g. ``"models only"``.
    """
    note = f"; {purpose}" if purpose else ""
    shown = f" (default: {default})" if default else ""
    p.add_argument("-p", "--profile", default=default,
                   help=f"built-in profile name or TOML file{shown}{note}")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a profile setting, e.g. --set infill_density=0.3 "
                        "(repeatable)")


def add_keep_position(p: argparse.ArgumentParser) -> None:
    """``--keep-position``: the model's own coordinates instead of centring it on the bed."""
    p.add_argument("--keep-position", action="store_true",
                   help="keep the model's coordinates instead of centring it on the bed")


def add_hyperfun_options(p: argparse.ArgumentParser) -> None:
    """``--object``, ``--param``, ``--bbox`` and ``--units`` for HyperFun (.hf) models;
    read back with :func:`slicer.cli.models.hyperfun_options`."""
    hf = p.add_argument_group("HyperFun models")
    hf.add_argument("--object", help="object of the .hf file to use (default: my_model, "
                                     "else the first)")
    hf.add_argument("--param", help="the parameter array a, as a1,a2,...")
    hf.add_argument("--bbox", help="bounding box x0,y0,z0,x1,y1,z1 in model units "
                                   "(default -10..10 on each axis)")
    hf.add_argument("--units", type=float, default=1.0,
                    help="millimetres per model unit (default 1)")


def echo_overrides(lines: list[str]) -> None:
    """Say what each ``--set`` set, ``set [section] key = value (unit)``, with the command's
    output: a bare key resolves to one section's setting, which may not be the one meant."""
    for line in lines:
        print(f"set {line}", flush=True)
