"""Where layer-parallel work runs: local processes or a Dask cluster, and how it is fed."""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any

__all__ = ["ExecutorSettings", "ParallelError", "parse_cluster"]

#: Address schemes a Dask scheduler listens on.
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")

_LOCAL = re.compile(r"local:(\d+)")
_ADDRESS = re.compile(rf"(?:{'|'.join(SCHEMES)})://(?:\[[0-9A-Fa-f:]+\]|[^\s/:\[\]]+):\d+")


class ParallelError(Exception):
    """An executor setting is invalid, or a cluster cannot be used (one line for the user)."""


def _number(default: float, flag: str, lo: float, hi: float, doc: str, *,
            zero: bool = False) -> Any:
    return field(default=default, metadata={"flag": flag, "min": lo, "max": hi, "zero": zero,
                                            "doc": doc})


@dataclass(frozen=True)
class ExecutorSettings:
    """How a run spreads its layers: local processes (the default) or a Dask cluster.

    ``cluster`` is a scheduler's address (``tcp://HOST:8786``), ``local:N`` for
    a cluster of ``N`` worker processes started for the run, or None for local
    processes. Every numeric field has a closed range; out-of-range values raise
    :class:`ParallelError` naming the command-line flag.
    """

    jobs: int = _number(0, "--jobs", 1, 1024,
                        "local processes sampling layers at once; 0: one per core", zero=True)
    cluster: str | None = field(default=None, metadata={"flag": "--cluster"})
    window: int = _number(0, "--window", 1, 100_000,
                          "layers in flight on a cluster at once; 0: four per worker thread",
                          zero=True)
    connect_timeout: float = _number(30.0, "--cluster-timeout", 0.5, 600.0,
                                     "seconds to wait for a scheduler and its first worker, s")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if "min" not in f.metadata:
                continue
            value = getattr(self, f.name)
            m = f.metadata
            if isinstance(value, bool) or not isinstance(value, int | float) \
                    or not math.isfinite(value):
                raise ParallelError(f"{m['flag']}: expected a number (got {value!r})")
            if f.type == "int" and not isinstance(value, int):
                raise ParallelError(f"{m['flag']}: expected a whole number (got {value!r})")
            if not (m["min"] <= value <= m["max"] or (m["zero"] and value == 0)):
                lead = "0, or " if m["zero"] else ""
                raise ParallelError(f"{m['flag']}: must be {lead}{m['min']:g} to {m['max']:g} "
                                    f"(got {value:g})")
        if self.cluster is not None:
            parse_cluster(self.cluster)
            if self.jobs:
                raise ParallelError("--jobs counts local processes; with --cluster the "
                                    "cluster's workers do the work (give one of the two)")


def parse_cluster(spec: str) -> tuple[str, int | str]:
    """``("local", N)`` for ``local:N``, ``("remote", address)`` for a scheduler's address.

    Raises
    ------
    ParallelError
        Neither form, or ``N`` out of 1 to 256.
    """
    text = spec.strip()
    local = _LOCAL.fullmatch(text)
    if local:
        n = int(local.group(1))
        if not 1 <= n <= 256:
            raise ParallelError(f"--cluster {spec}: a local cluster has 1 to 256 workers "
                                f"(got {n})")
        return "local", n
    if _ADDRESS.fullmatch(text):
        return "remote", text
    shown = spec if len(spec) <= 60 else spec[:40] + "..."
    raise ParallelError(f"--cluster {shown!r}: expected a scheduler address such as "
                        "tcp://HOST:8786, or local:N to start N local workers")
