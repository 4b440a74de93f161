"""The fuzz figures: runs per kind and how they ended, kept while the tests run and printed."""

from __future__ import annotations

from collections import Counter

from tests.fuzz.runner import Outcome, Result

__all__ = ["FIGURES", "record", "table"]

#: kind -> outcome -> count, over every fuzz case run in this process.
FIGURES: dict[str, Counter[Outcome]] = {}
#: kind -> seconds of all its cases.
SECONDS: Counter[str] = Counter()

_COLUMNS = [("runs", None), ("clean errors", Outcome.CLEAN_ERROR),
            ("successes", Outcome.SUCCESS), ("tracebacks", Outcome.TRACEBACK),
            ("hangs", Outcome.HANG), ("memory overruns", Outcome.MEMORY),
            ("other failures", Outcome.BAD_EXIT)]


def record(results: list[Result]) -> None:
    """Count ``results`` into :data:`FIGURES`."""
    for r in results:
        FIGURES.setdefault(r.case.kind, Counter())[r.outcome] += 1
        SECONDS[r.case.kind] += r.seconds


def table() -> list[str]:
    """:data:`FIGURES` as lines of a table, one row per kind and a total."""
    head = f"{'kind':14}" + "".join(f"{name:>16}" for name, _ in _COLUMNS) + f"{'case s':>9}"
    rows = [head]
    total: Counter[Outcome] = Counter()
    for kind, counts in FIGURES.items():
        total.update(counts)
        rows.append(_row(kind, counts, SECONDS[kind] / max(sum(counts.values()), 1)))
    rows.append(_row("total", total, sum(SECONDS.values()) / max(sum(total.values()), 1)))
    return rows


def _row(name: str, counts: Counter[Outcome], mean: float) -> str:
    cells = [sum(counts.values()) if o is None else counts[o] for _, o in _COLUMNS]
    return f"{name:14}" + "".join(f"{c:>16}" for c in cells) + f"{mean:>9.2f}"
