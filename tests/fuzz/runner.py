"""Run fuzz cases through the command line, each in a process of its own, and judge the outcome.

Each case runs ``frepslice ARGS`` in a fresh folder holding only its input files,
with a wall-clock timeout and an address-space cap (``RLIMIT_AS``), and is
judged by what a user sees: exit status 0, or 1 with one short ``error:`` line
on stderr and nothing left in the folder; 2 only as argparse's usage error;
never a traceback, a hang or an overrun of the memory cap.

Two ways to start the process. ``fork`` (the default) forks a process that has
imported frepslice once and calls the same ``main`` that ``python -m slicer``
calls, so a case costs its own work only: a few hundred run in well under a
minute on two cores, where starting an interpreter and importing numpy, shapely
and PIL takes about 0.6 s per case. ``exec`` (``FREPSLICE_FUZZ_EXEC=1``) starts
``python -m slicer`` for every case, as the regression tests do.
"""

from __future__ import annotations

import enum
import io
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["MEMORY_CAP", "TIMEOUT", "Case", "Outcome", "Result", "judge", "run_cases"]

#: Seconds a case may take.
TIMEOUT = 15.0
#: Address space a case may map, bytes (2 GiB).
MEMORY_CAP = 2 << 30
#: Longest stderr of a failing case, characters (an error line, perhaps a note or two).
MAX_STDERR = 2000

#: The environment every case runs in: numpy evaluators (no numba compile per process).
ENV = {"FREPSLICE_JIT": "0", "COLUMNS": "100"}


@dataclass(frozen=True)
class Case:
    """One run: ``frepslice ARGS`` in a folder holding ``files`` (name to bytes), with
    ``env`` added to :data:`ENV`; ``kind`` names its generator, ``name`` what it tries."""

    kind: str
    name: str
    args: tuple[str, ...]
    files: dict[str, bytes] = field(default_factory=dict)
    env: dict[str, str] = field(default_factory=dict)


class Outcome(enum.Enum):
    """How a case ended, as the figures count it."""

    SUCCESS = "success"
    CLEAN_ERROR = "clean error"
    TRACEBACK = "traceback"
    HANG = "hang"
    MEMORY = "memory overrun"
    BAD_EXIT = "bad exit"  # any other status, a long or missing error, files left behind


@dataclass(frozen=True)
class Result:
    """A case, how it ended, why (for a failure) and what it printed."""

    case: Case
    outcome: Outcome
    reason: str
    status: int | None
    stdout: str
    stderr: str
    seconds: float

    @property
    def ok(self) -> bool:
        """Whether the outcome is one a user may see: a success or a clean error."""
        return self.outcome in (Outcome.SUCCESS, Outcome.CLEAN_ERROR)


def judge(case: Case, status: int | None, stdout: str, stderr: str, left: list[str],
          seconds: float) -> Result:
    """The :class:`Result` of a case that exited with ``status`` (None: killed at the
    timeout), leaving ``left`` (names other than its inputs) in its folder."""
    def result(outcome: Outcome, reason: str = "") -> Result:
        return Result(case, outcome, reason, status, stdout, stderr, seconds)

    if status is None:
        return result(Outcome.HANG, f"still running after {TIMEOUT:g} s")
    if "MemoryError" in stderr or status == -signal.SIGKILL:
        return result(Outcome.MEMORY, f"over {MEMORY_CAP >> 30} GiB")
    if "Traceback" in stderr:
        return result(Outcome.TRACEBACK, stderr.strip().splitlines()[-1])
    temps = [n for n in left if n.endswith(".tmp") or n.startswith(".")]
    if status == 0:
        if temps:
            return result(Outcome.BAD_EXIT, f"temporary files left: {temps}")
        return result(Outcome.SUCCESS)
    errors = [ln for ln in stderr.splitlines() if "error:" in ln]
    if status == 2 and ("usage:" in stderr or (
            # print's own usage errors (a --resume-layer the file lacks), as argparse's
            case.args[:1] == ("print",) and stderr.startswith("frepslice print: error:"))):
        return result(Outcome.CLEAN_ERROR if len(errors) == 1 else Outcome.BAD_EXIT,
                      "" if len(errors) == 1 else f"{len(errors)} error lines")
    if status != 1:
        return result(Outcome.BAD_EXIT, f"exit status {status}")
    if len(errors) != 1 or len(stderr) > MAX_STDERR:
        return result(Outcome.BAD_EXIT, f"{len(errors)} error lines, {len(stderr)} characters")
    if left:
        return result(Outcome.BAD_EXIT, f"an error left files behind: {sorted(left)[:5]}")
    return result(Outcome.CLEAN_ERROR)


def _prepare(case: Case, root: Path) -> Path:
    folder = Path(tempfile.mkdtemp(prefix=f"{case.kind}-", dir=root))
    for name, data in case.files.items():
        (folder / name).write_bytes(data)
    return folder


def _left(case: Case, folder: Path) -> list[str]:
    skip = set(case.files) | {".stdout", ".stderr"}
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if str(p.relative_to(folder)) not in skip and p.name not in skip)


def _cap_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


def _child(case: Case, folder: Path) -> None:
    """In the forked process: run the command line as ``python -m slicer`` would; never
    returns."""
    status = 1
    try:
        os.setpgid(0, 0)  # so the timeout kills the forked pools too
        _cap_memory()
        os.chdir(folder)
        for fd, name in ((1, ".stdout"), (2, ".stderr")):
            target = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            os.dup2(target, fd)
            os.close(target)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        sys.stdin = io.TextIOWrapper(io.FileIO(0, "r", closefd=False))
        sys.stdout = io.TextIOWrapper(io.FileIO(1, "w", closefd=False), line_buffering=True)
        sys.stderr = io.TextIOWrapper(io.FileIO(2, "w", closefd=False), line_buffering=True)
        os.environ.update({**ENV, **case.env})
        signal.signal(signal.SIGINT, signal.default_int_handler)
        from slicer.cli.main import main

        try:
            status = main(list(case.args))
        except SystemExit as exc:  # argparse, as the interpreter would report it
            code = exc.code
            status = code if isinstance(code, int) else (0 if code is None else 1)
            if isinstance(code, str):
                print(code, file=sys.stderr)
        except BaseException:  # what the interpreter prints for an uncaught exception
            traceback.print_exc()
            status = 1
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(status if isinstance(status, int) and 0 <= status < 256 else 1)


def _read(folder: Path, name: str) -> str:
    path = folder / name
    return path.read_text(encoding="utf-8", errors="replace") if path.exists() else ""


def _finish(case: Case, folder: Path, status: int | None, started: float) -> Result:
    return judge(case, status, _read(folder, ".stdout"), _read(folder, ".stderr"),
                 _left(case, folder), time.monotonic() - started)


def _run_exec(case: Case, folder: Path) -> Result:
    started = time.monotonic()
    env = {**os.environ, **ENV, **case.env}
    with open(folder / ".stdout", "wb") as out, open(folder / ".stderr", "wb") as err:
        proc = subprocess.Popen([sys.executable, "-m", "slicer", *case.args], cwd=folder,
                                stdin=subprocess.DEVNULL, stdout=out, stderr=err, env=env,
                                preexec_fn=_cap_memory, start_new_session=True)
        try:
            status: int | None = proc.wait(TIMEOUT)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            status = None
    return _finish(case, folder, status, started)


def _status(wait_status: int) -> int:
    if os.WIFSIGNALED(wait_status):
        return -os.WTERMSIG(wait_status)
    return os.WEXITSTATUS(wait_status)


def _run_forked(cases: Iterable[Case], root: Path, jobs: int) -> Iterator[Result]:
    """Up to ``jobs`` forked cases at a time, from this one thread (no locks to inherit)."""
    pending = iter(cases)
    running: dict[int, tuple[Case, Path, float]] = {}
    while True:
        while len(running) < jobs:
            case = next(pending, None)
            if case is None:
                break
            folder = _prepare(case, root)
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:
                _child(case, folder)
            running[pid] = (case, folder, time.monotonic())
        if not running:
            return
        time.sleep(0.005)
        for pid, (case, folder, started) in list(running.items()):
            done, wait_status = os.waitpid(pid, os.WNOHANG)
            if done:
                del running[pid]
                yield _finish(case, folder, _status(wait_status), started)
            elif time.monotonic() - started > TIMEOUT:
                try:
                    os.killpg(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                os.waitpid(pid, 0)
                del running[pid]
                yield _finish(case, folder, None, started)


#: Modules the commands import when they need them, imported once before forking so that
#: no case pays for them (trimesh alone takes seconds on a loaded machine).
PRELOAD = ("slicer.cli.main", "slicer.pipeline", "slicer.preview.render", "slicer.raster.run",
           "frep.hyperfun", "frep.hyperfun.api", "frep.mesh", "frep.mesh.grid",
           "frep.mesh.repair", "frep.mesh.section", "frep.mesh.stl", "trimesh",
           "trimesh.triangles", "xml.etree.ElementTree", "PIL.PngImagePlugin")


def _preload() -> None:
    import importlib

    import slicer.cli.commands

    for name in PRELOAD:
        importlib.import_module(name)
    slicer.cli.commands.registered()  # every subcommand's module, likewise


def run_cases(cases: Iterable[Case], root: Path, jobs: int = 2,
              exec_each: bool | None = None,
              progress: Callable[[Result], None] | None = None) -> list[Result]:
    """Run ``cases``, ``jobs`` at a time, each in a new folder under ``root``.

    ``exec_each`` starts ``python -m slicer`` per case (default: when
    ``FREPSLICE_FUZZ_EXEC=1``) instead of forking.
    """
    if exec_each is None:
        exec_each = os.environ.get("FREPSLICE_FUZZ_EXEC", "") == "1"
    results: list[Result] = []
    if exec_each:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(jobs) as pool:
            stream: Iterable[Result] = pool.map(lambda c: _run_exec(c, _prepare(c, root)), cases)
            for result in stream:
                results.append(result)
                if progress:
                    progress(result)
        return results
    _preload()
    for result in _run_forked(cases, root, jobs):
        results.append(result)
        if progress:
            progress(result)
    return results
