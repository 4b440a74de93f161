"""``python -m tests.fuzz [RUNS] [SEED] [KIND ...]``: run the fuzz cases and print the figures."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from tests.fuzz.figures import record, table
from tests.fuzz.generators import GENERATORS, KINDS, cases, save
from tests.fuzz.runner import run_cases


def main(argv: list[str]) -> int:
    """Run, print the figures and the failures; exit status 1 if any case failed."""
    runs = int(argv[0]) if argv else 0
    seed = int(argv[1]) if len(argv) > 1 else 1
    kinds = argv[2:] or list(KINDS)
    failed = 0
    with tempfile.TemporaryDirectory(prefix="frepslice-fuzz-") as tmp:
        for kind in kinds:
            results = run_cases(cases(kind, runs or GENERATORS[kind][1], seed), Path(tmp))
            record(results)
            for r in results:
                if not r.ok:
                    failed += 1
                    folder = save(r.case, Path("fuzz-failures") / f"{kind}-{failed}")
                    print(f"{r.case.name}: {r.outcome.value}: {r.reason} -> {folder}")
    print("\n".join(table()))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
