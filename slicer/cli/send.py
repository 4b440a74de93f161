"""The ``send`` subcommand: G-code, or a model sliced in memory, to OctoPrint or Moonraker.

It uploads, optionally starts the print and follows it.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from slicer.cli.options import add_hyperfun_options, add_keep_position, add_profile_options
from slicer.cli.terminal import clock
from slicer.cli.workers import add_worker_options

if TYPE_CHECKING:  # the HTTP client is imported when the command runs
    from printers.octoprint import OctoPrint, Sent, ServerSettings
    from printers.octoprint.watch import Status

__all__ = ["API_KEY_VARIABLE", "add_commands", "default_config", "run_send"]

#: The environment variable of the API key (over the settings file, under ``--api-key``).
API_KEY_VARIABLE = "FREPSLICE_API_KEY"
GCODE_SUFFIXES = (".gcode", ".gco", ".g")
EXIT_ERROR, EXIT_INTERRUPTED = 1, 130


def default_config() -> Path:
    """The per-user settings file: ``$XDG_CONFIG_HOME/frepslice/octoprint.toml``."""
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "frepslice" / "octoprint.toml"


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add ``send`` to the ``frepslice`` argument parser."""
    p = sub.add_parser(
        "send", help="upload G-code (or a sliced model) to OctoPrint or Moonraker",
        description="Upload INPUT to an OctoPrint server (or Moonraker with "
        "[octoprint_compat]); a model is sliced in memory first. Settings come from "
        f"{default_config()} (host, api_key, folder, cafile, timeout, retries, backoff, "
        f"poll_interval), then the environment ({API_KEY_VARIABLE}), then the options.")
    p.add_argument("input", help="a .gcode/.gco/.g file, or a model to slice")
    p.add_argument("--host", metavar="URL", help="the server, e.g. http://octopi.local")
    p.add_argument("--api-key", metavar="KEY",
                   help=f"the server's API key (safer: {API_KEY_VARIABLE} or the settings "
                        "file, which other users' process lists do not show)")
    p.add_argument("--config", metavar="FILE", type=Path,
                   help="settings file (default: the per-user one above, if it exists)")
    p.add_argument("--folder", help="folder on the server to upload into")
    p.add_argument("--cafile", metavar="PEM", type=Path,
                   help="a certificate to trust for https (e.g. the server's self-signed one)")
    p.add_argument("--name", help="file name on the server (default: INPUT's, .gcode)")
    p.add_argument("--print", action="store_true", help="select the upload and start it")
    p.add_argument("--watch", action="store_true",
                   help="start it (implies --print) and follow the job until it ends; "
                        "Ctrl-C asks whether to cancel it on the server")
    add_profile_options(p, purpose="models only")
    add_keep_position(p)
    add_hyperfun_options(p)
    add_worker_options(p)
    p.set_defaults(func=run_send)


def run_send(args: argparse.Namespace) -> int:
    """Run ``frepslice send``; returns the exit status."""
    from printers.octoprint import ConfigError, OctoPrint, ServerError, send

    try:
        settings = _settings(args)
        name, data = _program(args)
        client = OctoPrint(settings)
        sent = send(client, name, data, folder=settings.folder,
                    start=args.print or args.watch)
        state = ", printing" if sent.started else ""
        print(f"{client.url}: uploaded {sent.path} ({sent.size / 1024:.1f} KiB){state}",
              flush=True)
        if args.watch:
            return _watch(client, sent, data, settings)
    except (ServerError, ConfigError) as exc:
        print(f"frepslice: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    return 0


def _settings(args: argparse.Namespace) -> ServerSettings:
    from printers.octoprint import ConfigError, load_server_settings

    config = args.config
    if config is None and default_config().is_file():
        config = default_config()
    elif config is not None and not config.is_file():
        raise ConfigError(f"--config {config}: no such file")
    if config is not None and config.stat().st_mode & 0o077 and \
            b"api_key" in config.read_bytes():
        print(f"warning: {config} holds an API key that other users can read; "
              f"chmod 600 {config}", file=sys.stderr)
    key = args.api_key if args.api_key is not None else os.environ.get(API_KEY_VARIABLE)
    return load_server_settings(config, {"host": args.host, "api_key": key,
                                         "folder": args.folder, "cafile": args.cafile})


def _program(args: argparse.Namespace) -> tuple[str, bytes]:
    """The name to store on the server and the G-code's bytes; a model is sliced here,
    in memory, as ``slice`` would write it."""
    path = Path(args.input)
    if path.suffix.lower() in GCODE_SUFFIXES:
        data = path.read_bytes()  # an OSError is a one-line error of the command line
        return args.name or path.name, data
    text = _slice(args)
    stem = args.input.split(":", 1)[1] if args.input.startswith("gallery:") else path.stem
    name = args.name or f"{stem}.gcode"
    return name, text.encode("utf-8")


def _slice(args: argparse.Namespace) -> str:
    from slicer.cli.fdm import load_fdm, print_notes, run_fdm
    from slicer.gcode import format_duration
    from slicer.settings.base import ProfileError, profile_process, read_profile_data

    data, source = read_profile_data(args.profile)
    if profile_process(data, source) != "fdm":
        raise ProfileError(f"{source}: print servers take G-code; this profile is not an "
                           "FDM one")
    profile, shape, name, hf = load_fdm(args, args.input, data, source)
    result = run_fdm(args, args.input, profile, shape, name, hf)
    print_notes(result)
    st = result.gcode.stats
    print(f"{args.input}: {st.layers} layers, estimated print time "
          f"{format_duration(st.time_s)}", flush=True)
    return result.gcode.text()


def _watch(client: OctoPrint, sent: Sent, data: bytes, settings: ServerSettings) -> int:
    """Follow the job; Ctrl-C asks whether to cancel it on the server."""
    from printers.octoprint import Outcome, follow

    line = _StatusLine()
    try:
        end = follow(client, sent.path, data=data, interval=settings.poll_interval,
                     on_status=line)
    except KeyboardInterrupt:
        line.close()
        return _interrupted(client, sent.path)
    line.close()
    printed = f" after {clock(end.print_time)}" if end.print_time is not None else ""
    if end.outcome is Outcome.COMPLETED:
        print(f"{sent.path}: completed{printed}")
        return 0
    print(f"frepslice: error: {sent.path}: {end.outcome.value}{printed} ({end.state})",
          file=sys.stderr)
    return EXIT_ERROR


def _interrupted(client: OctoPrint, path: str) -> int:
    """Ask (on a terminal) whether to cancel the job or just stop watching."""
    from printers.octoprint import ServerError

    if sys.stdin is None or not sys.stdin.isatty():
        print(f"frepslice: stopped watching (no terminal to ask whether to cancel); {path} "
              "goes on printing on the server", file=sys.stderr)
        return EXIT_INTERRUPTED
    try:
        answer = input(f"cancel {path} on the server? [y/N] ").strip().lower()
    except (KeyboardInterrupt, EOFError):
        answer = ""
    if answer not in ("y", "yes"):
        print(f"frepslice: stopped watching; {path} goes on printing on the server",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    try:
        client.cancel()
    except ServerError as exc:
        print(f"frepslice: error: cancelling {path}: {exc}", file=sys.stderr)
        return EXIT_ERROR
    print(f"frepslice: cancelled {path} on the server", file=sys.stderr)
    return EXIT_INTERRUPTED


def describe(status: Status) -> str:
    """The progress line of one poll: state, percent, layer, time left, temperatures."""
    job = status.job
    parts = [job.state.lower() or "unknown",
             f"{job.completion:5.1f}%" if job.completion is not None else "",
             (f"layer {status.layer + 1}" + (f"/{status.layers}" if status.layers else ""))
             if status.layer is not None else "",
             f"{clock(job.print_time_left)} left" if job.print_time_left is not None else "",
             " ".join(f"{t.name} {t.actual:.0f}/{t.target:.0f}" for t in
                      status.printer.temperatures
                      if t.actual is not None and t.target is not None)]
    return "  ".join(p for p in parts if p)


class _StatusLine:
    """Redraws the status on a terminal; elsewhere prints a line when it changes (the
    time left aside, which changes every poll)."""

    def __init__(self) -> None:
        self._tty = sys.stderr.isatty()
        self._last: tuple[str, int | None] | None = None
        self._drawn = False

    def __call__(self, status: Status) -> None:
        text = describe(status)
        if self._tty:
            width = shutil.get_terminal_size((100, 20)).columns - 1
            sys.stderr.write("\r\x1b[K" + text[:width])
            self._drawn = True
        else:
            key = (status.job.state, status.layer)
            if key == self._last:
                return
            self._last = key
            sys.stderr.write(text + "\n")
        sys.stderr.flush()

    def close(self) -> None:
        if self._drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self._drawn = False
