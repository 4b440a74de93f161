"""The ``print`` and ``simulate`` subcommands, a thin layer over :mod:`printers`."""

from __future__ import annotations

import argparse
import functools
import logging
import os
import shlex
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from slicer.cli.options import add_profile_options
from slicer.cli.terminal import ProgressBar, clock

if TYPE_CHECKING:  # the host and the simulator are imported by the commands that run them
    from printers.host.job import PrintJob
    from printers.host.sender import Sender
    from printers.host.settings import StreamResult, StreamSettings

__all__ = ["OpenModel", "add_commands"]

log = logging.getLogger(__name__)

#: ``open_model(input, profile, sets) -> PrintJob``, supplied by the slicer.
OpenModel = Callable[[str, str | None, list[str]], "PrintJob"]
GCODE_SUFFIXES = (".gcode", ".gco", ".g")
EXIT_ERROR, EXIT_USAGE, EXIT_CANCELLED = 1, 2, 130


class UserError(Exception):
    """A mistake in the command line; reported in one line, exit status 2."""


class InputError(UserError):
    """An input that cannot be used (a missing or unreadable file): exit status 1, as for
    every other command."""


def add_commands(subparsers: Any, open_model: OpenModel | None = None) -> None:
    """Add ``print`` and ``simulate`` to the ``frepslice`` argument parser.

    Parameters
    ----------
    subparsers
        What ``ArgumentParser.add_subparsers()`` returned.
    open_model : OpenModel | None
        Turns a model file, a profile name and ``--set`` items into a :class:`PrintJob`;
        without it only G-code files can be printed.
    """
    p = subparsers.add_parser(
        "print", help="stream G-code (or a sliced model) to a printer over USB",
        description="Stream G-code to a Marlin printer. Ctrl-C pauses (type 'resume' to go "
        "on); a second Ctrl-C, or typing 'cancel', ends safely with heaters and motors off.",
    )  # fmt: skip
    p.add_argument("input", help="a .gcode/.gco/.g file, or a model to slice on the fly")
    p.add_argument("--port", required=True, help="serial device, e.g. /dev/ttyUSB0")
    p.add_argument("--baud", type=int, help="serial speed (default: profile, else 115200)")
    flow = p.add_mutually_exclusive_group()
    flow.add_argument("--window", type=int, metavar="N",
                      help="unacknowledged bytes in flight (default: receive buffer - 1 = 127)")
    flow.add_argument("--ping-pong", action="store_true",
                      help="one line at a time, each waiting for its ok")  # fmt: skip
    p.add_argument("--ok-probe", type=float, metavar="SECONDS",
                   help="silence beyond the expected move times before a lost ok is suspected "
                   "and M105 sent (default 1; 0: wait for the 10 s ok timeout)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--resume-from", type=int, metavar="LINE",
                       help="resume at this input line after a disconnect")
    where.add_argument("--resume-layer", type=int, metavar="N", help="resume at layer N")
    add_profile_options(p, default=None, purpose="models only (default: prusa-mk3s)")
    p.set_defaults(func=functools.partial(run_print, open_model=open_model))

    s = subparsers.add_parser(
        "simulate", help="serve a simulated Marlin printer on a pseudo-terminal",
        description="Print the device path on the first line, then serve until Ctrl-C.",
        epilog=_FaultGrammar.EPILOG,
        formatter_class=_FaultGrammar,
    )  # fmt: skip
    s.add_argument("--baud", type=int, default=115200, help="paced link speed (0: unpaced)")
    s.add_argument("--faults", default="", metavar="SPEC", help="faults to inject (see below)")
    s.add_argument("--log", metavar="FILE", help="write every executed command to FILE")
    s.add_argument("--link", metavar="PATH", help="keep a symlink to the pty at PATH")
    s.add_argument("--time-scale", type=float, default=1.0,
                   help="run moves and heating this many times faster")
    s.add_argument("--instant-moves", action="store_true", help="moves take no time")
    s.add_argument("--no-autoreport", action="store_true", help="do not support M155")
    s.add_argument("--advanced-ok", action="store_true",
                   help="answer 'ok N<line> P<planner free> B<slots free>' (Marlin ADVANCED_OK)")
    s.set_defaults(func=run_simulate)  # fmt: skip


class _FaultGrammar(argparse.RawDescriptionHelpFormatter):
    """Help that ends with the fault grammar, imported only when the help is shown (the
    simulator's package is too large to import for every command line)."""

    EPILOG = "fault SPEC grammar:"

    def add_text(self, text: str | None) -> None:
        if text == self.EPILOG:
            from printers.sim.faults import FAULT_GRAMMAR

            text = f"{text}\n{FAULT_GRAMMAR}"
        super().add_text(text)


# -- print -----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Source:
    """Where the job comes from and how to read it again."""

    open_lines: Callable[[], Iterable[str]]
    baud: int | None
    rx_buffer: int | None
    estimated_time: float | None
    total_lines: int | None
    notes: Callable[[], list[str]] = list


def _gcode_source(path: Path) -> _Source:
    from printers.gcode import MAX_COMMAND, CommandTooLong, parse_estimate, source_lines

    try:
        with path.open("rb") as handle:
            handle.seek(0, os.SEEK_END)
            handle.seek(max(handle.tell() - 4096, 0))
            tail = handle.read().decode("ascii", "replace")
        with path.open(encoding="ascii", errors="replace") as handle:
            total = sum(1 for _ in source_lines(handle))
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except CommandTooLong as exc:  # found before the port is opened
        raise InputError(f"{path}:{exc.number}: a command of {exc.length} characters; "
                         f"printers read at most {MAX_COMMAND}") from None
    estimate = next((t for t in map(parse_estimate, reversed(tail.splitlines())) if t), None)

    def read() -> Iterator[str]:
        with path.open(encoding="ascii", errors="replace") as handle:
            yield from (line.rstrip("\n") for line in handle)

    return _Source(read, None, None, estimate, total)


def _model_source(args: argparse.Namespace, open_model: OpenModel | None) -> _Source:
    if open_model is None:
        raise UserError(
            f"{args.input}: not a G-code file ({', '.join(GCODE_SUFFIXES)}); "
            "slicing models needs the frepslice slicer"
        )
    first = open_model(args.input, args.profile, list(args.set))
    jobs = iter([first])
    current = [first]

    def read() -> Iterable[str]:
        # A second read (resuming at a layer) slices again; slicing is deterministic.
        current[0] = next(jobs, None) or open_model(args.input, args.profile, list(args.set))
        return current[0].lines

    def notes() -> list[str]:
        return current[0].notes() if current[0].notes is not None else []

    return _Source(read, first.baud, first.rx_buffer, first.estimated_time, None, notes)


def _resume_hint(args: argparse.Namespace, line: int | None) -> str:
    if line is None:
        return ""
    words = ["frepslice", "print", args.input, "--port", args.port]
    if args.baud:
        words += ["--baud", str(args.baud)]
    if args.ping_pong:
        words.append("--ping-pong")
    elif args.window:
        words += ["--window", str(args.window)]
    if args.profile:
        words += ["-p", args.profile]
    for item in args.set:
        words += ["--set", item]
    words += ["--resume-from", str(line)]
    return "; resume with: " + shlex.join(words)


def run_print(args: argparse.Namespace, open_model: OpenModel | None = None) -> int:
    """Run ``frepslice print``; return the exit code."""
    from printers.host.errors import FirmwareError, JobAborted, PrinterError
    from printers.host.scripts import find_layer_line
    from printers.host.settings import JobStatus

    try:
        is_gcode = args.input.lower().endswith(GCODE_SUFFIXES)
        source = _gcode_source(Path(args.input)) if is_gcode else _model_source(args, open_model)
        settings = _stream_settings(args, source)
        resume_from = args.resume_from
        if args.resume_layer is not None:
            try:
                resume_from = find_layer_line(source.open_lines(), args.resume_layer)
            except ValueError as exc:
                raise UserError(f"{args.input}: {exc}") from None
        result = _print_with_controls(args, source, settings, resume_from)
    except InputError as exc:
        return _fail(str(exc))
    except UserError as exc:
        return _fail(str(exc), EXIT_USAGE)
    except FirmwareError as exc:
        return _fail(str(exc))
    except JobAborted as exc:
        return _fail(str(exc) + _resume_hint(args, exc.resume_line))
    except PrinterError as exc:
        return _fail(str(exc))
    for line in source.notes():
        print(line, file=sys.stderr)
    if result.status is not JobStatus.COMPLETED:
        print(f"print {result.status.value} after {result.lines} lines", file=sys.stderr)
        return EXIT_CANCELLED
    print(f"printed {result.lines} lines in {clock(result.elapsed)} "
          f"({result.resends} resends)", file=sys.stderr)  # fmt: skip
    return 0


def _fail(message: str, code: int = EXIT_ERROR) -> int:
    print(f"frepslice print: error: {message}", file=sys.stderr)
    return code


def _stream_settings(args: argparse.Namespace, source: _Source) -> StreamSettings:
    from printers.host.settings import FlowMode, StreamSettings

    rx_buffer = source.rx_buffer or 128
    try:
        return StreamSettings(
            flow=FlowMode.PING_PONG if args.ping_pong else FlowMode.WINDOW,
            rx_buffer=rx_buffer,
            window=args.window,
            **({} if args.ok_probe is None else {"ok_probe": args.ok_probe or None}),
        )
    except ValueError as exc:
        raise UserError(f"--{exc}") from None


def _print_with_controls(
    args: argparse.Namespace, source: _Source, settings: StreamSettings, resume_from: int | None
) -> StreamResult:
    """Stream on a worker thread; the main thread turns Ctrl-C and typed words into requests."""
    from printers.host.api import stream

    bar = ProgressBar() if sys.stderr.isatty() else None
    holder: dict[str, Any] = {}
    ready = threading.Event()

    def keep(sender: Sender) -> None:
        holder["sender"] = sender
        ready.set()

    def work() -> None:
        try:
            holder["result"] = stream(
                source.open_lines(), args.port, baud=args.baud or source.baud or 115200,
                settings=settings, on_progress=bar, resume_from=resume_from,
                total_lines=source.total_lines, estimated_time=source.estimated_time,
                on_sender=keep,
            )  # fmt: skip
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread as is
            holder["error"] = exc
        finally:
            ready.set()

    worker = threading.Thread(target=work, name="printer-owner", daemon=True)
    interrupts = [0]

    def on_sigint(signum: int, frame: object) -> None:
        sender = holder.get("sender")
        interrupts[0] += 1
        if sender is None:
            raise KeyboardInterrupt
        if interrupts[0] == 1:
            print("\npausing; type 'resume' to go on, 'cancel' or Ctrl-C to cancel",
                  file=sys.stderr)  # fmt: skip
            sender.pause()
        else:
            sender.cancel()

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        worker.start()
        ready.wait()
        if sys.stdin is not None and sys.stdin.isatty():
            threading.Thread(target=_read_commands, args=(holder, interrupts), daemon=True).start()
        worker.join()
    except KeyboardInterrupt:
        raise UserError("interrupted while connecting") from None
    finally:
        signal.signal(signal.SIGINT, previous)
        if bar is not None:
            bar.close()
    if "error" in holder:
        raise holder["error"]
    result: StreamResult = holder["result"]
    return result


def _read_commands(holder: dict[str, Any], interrupts: list[int]) -> None:
    for line in sys.stdin:
        sender: Sender | None = holder.get("sender")
        word = line.strip().lower()
        if sender is None:
            return
        if word == "cancel":
            sender.cancel()
        elif word in ("resume", "r"):
            interrupts[0] = 0
            sender.resume()
        elif word == "pause":
            interrupts[0] = 1
            sender.pause()


# -- simulate --------------------------------------------------------------------------
def run_simulate(args: argparse.Namespace) -> int:
    """Run ``frepslice simulate``: serve until SIGINT or SIGTERM; return the exit code."""
    from printers.sim.faults import FaultSpec
    from printers.sim.firmware import FirmwareSettings
    from printers.sim.machine import MachineSettings
    from printers.sim.printer import SimulatedPrinter, SimulatorSettings

    try:
        faults = FaultSpec.parse(args.faults)
    except ValueError as exc:
        print(f"frepslice simulate: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    machine = MachineSettings(time_scale=args.time_scale, instant_moves=args.instant_moves)
    firmware = FirmwareSettings(machine=machine, autoreport_temp=not args.no_autoreport,
                                advanced_ok=args.advanced_ok)  # fmt: skip
    settings = SimulatorSettings(args.baud or None, faults, firmware)
    # Block the signals before any thread starts, so that only sigwait() receives them.
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        printer = SimulatedPrinter(settings, log_path=args.log, link=args.link).start()
    except OSError as exc:
        print(f"frepslice simulate: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    try:
        print(printer.port, flush=True)
        signal.sigwait({signal.SIGINT, signal.SIGTERM})
    finally:
        printer.stop()
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    print(f"simulator stopped after {len(printer.executed)} commands", file=sys.stderr)
    return 0
