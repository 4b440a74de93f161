"""Seeded fuzzing through the command line: every kind of input, hundreds of cases.

Each kind's cases run as processes of their own (see :mod:`tests.fuzz.runner`)
and must end as a user may see: a success, or exit status 1 with one short
``error:`` line and nothing left behind; never a traceback, a hang past 15 s or
an overrun of 2 GiB. ``FREPSLICE_FUZZ_RUNS=N`` runs N cases of each kind
instead of the defaults (a few hundred in all), ``FREPSLICE_FUZZ_SEED=S``
another seed; a failing case is written to ``FREPSLICE_FUZZ_SAVE`` (default: the
test's temporary folder) with its command, to become a file under
``tests/regressions/``. ``python -m tests.fuzz [RUNS] [SEED] [KIND ...]`` runs the
same kinds outside pytest (all but the prints to the simulator).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.fuzz.figures import record
from tests.fuzz.generators import GENERATORS, KINDS, SIM_PORT, cases, gcode_sim, save
from tests.fuzz.runner import Case, Result, run_cases
from tests.helpers.paths import require_shared


def _runs(kind: str) -> int:
    text = os.environ.get("FREPSLICE_FUZZ_RUNS", "").strip()
    return int(text) if text.isdigit() else GENERATORS[kind][1]


SEED = int(os.environ.get("FREPSLICE_FUZZ_SEED", "1") or 1)


@pytest.mark.parametrize("kind", KINDS)
def test_fuzz(kind: str, tmp_path: Path) -> None:
    if kind == "hyperfun":
        require_shared("models", "hyperfun")  # the sources it mutates
    results = run_cases(cases(kind, _runs(kind), SEED), tmp_path)
    record(results)
    bad = [r for r in results if not r.ok]
    where = Path(os.environ.get("FREPSLICE_FUZZ_SAVE") or tmp_path / "failed")
    for k, r in enumerate(bad):
        save(r.case, where / f"{kind}-{k}")
    report = "\n".join(f"{r.case.name}: {r.outcome.value}: {r.reason} [{' '.join(r.case.args)}]"
                       for r in bad[:10])
    assert not bad, f"{len(bad)} of {len(results)} cases failed (saved in {where}):\n{report}"


#: Prints to the simulated printer by default: each gets a fresh simulator (a few seconds).
SIM_RUNS = 6


def test_fuzz_print_to_the_simulator(tmp_path: Path) -> None:
    """Hostile G-code streamed to ``frepslice simulate``, one case and one simulator at a
    time, so a case that upsets the simulator cannot spoil the next."""
    import random

    runs = _runs("gcode-sim") if os.environ.get("FREPSLICE_FUZZ_RUNS") else SIM_RUNS
    results: list[Result] = []
    for i in range(runs):
        case = gcode_sim(random.Random(f"{SEED}:gcode-sim:{i}"))
        case = Case(case.kind, f"{case.name} #{i} (seed {SEED})", case.args, case.files)
        results += _with_simulator(case, tmp_path / f"sim-{i}")
    record(results)
    bad = [r for r in results if not r.ok]
    for k, r in enumerate(bad):
        save(r.case, Path(os.environ.get("FREPSLICE_FUZZ_SAVE") or tmp_path) / f"sim-{k}")
    assert not bad, "\n".join(f"{r.case.name}: {r.outcome.value}: {r.reason}" for r in bad)


def _with_simulator(case: Case, root: Path) -> list[Result]:
    root.mkdir()
    link = root / "sim.link"
    sim = subprocess.Popen([sys.executable, "-m", "slicer", "simulate", "--baud", "0",
                            "--instant-moves", "--time-scale", "1000", "--link", str(link)],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert sim.stdout is not None and sim.stdout.readline().strip()
        args = tuple(str(link) if a == SIM_PORT else a for a in case.args)
        return run_cases([Case(case.kind, case.name, args, case.files)], root, jobs=1)
    finally:
        sim.terminate()
        sim.wait(timeout=10)
