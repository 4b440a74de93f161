"""Seeded fuzzing through the command line: every kind of input, hundreds of cases.

Each kind's cases run as processes of their own (see :mod:`tests.fuzz.runner`)
and must end as a user may see: a success, or exit status 1 with one short
``error:`` line and nothing left behind; never a traceback, a hang past 15 s or
an overrun of 2 GiB. ``FREPSLICE_FUZZ_RUNS=N`` runs N cases of each kind
instead of the defaults (a few hundred in all), ``FREPSLICE_FUZZ_SEED=S``
another seed; a failing case is written to ``FREPSLICE_FUZZ_SAVE`` (default: the
test's temporary folder) with its command, to become a file under
``tests/regressions/``. ``python -m tests.fuzz`` runs the same outside pytest.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.fuzz.figures import record
from tests.fuzz.generators import GENERATORS, KINDS, cases, save
from tests.fuzz.runner import run_cases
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
