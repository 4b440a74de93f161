"""One executor for every layer-parallel stage: local forked processes or a Dask cluster."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Generic, Protocol, TypeVar

from slicer.parallel.forked import default_workers, forked_map
from slicer.parallel.settings import ExecutorSettings, ParallelError, parse_cluster
from slicer.parallel.source import ModelSource

__all__ = ["Executor", "Job", "LocalExecutor", "Workers", "as_executor", "open_executor"]

C = TypeVar("C")
T = TypeVar("T")
R = TypeVar("R")

#: Message callback: what the run says to the user (a dashboard address).
Notify = Callable[[str], None]


@dataclass(frozen=True)
class Job(Generic[C, T, R]):
    """``step(context, item)`` for every item of a stage, each independent of the others.

    ``step`` is a module-level function (sent by name) and ``context`` what it
    shares across items: a model, a grid, settings; it is sent once per worker.
    ``encode`` and ``decode`` turn a result into something cheaper to send and
    back (shapely geometry as WKB); both are module-level functions too.
    ``min_per_worker``: with fewer items per local process, they are computed
    in this process (forking costs more than it saves).
    """

    step: Callable[[C, T], R]
    context: C
    encode: Callable[[R], Any] | None = None
    decode: Callable[[Any], R] | None = None
    min_per_worker: int = 2


class Executor(Protocol):
    """Runs a :class:`Job` over items: results in item order, a bounded number ahead."""

    #: Processes (or worker threads) computing at once.
    workers: int

    def map(self, job: Job[Any, T, R], items: Sequence[T]) -> Iterator[R]:
        """``job.step(job.context, item)`` for every item, in order, as they are made.

        Closing the iterator early stops the work. The results never depend on
        the executor or its number of workers.
        """
        ...


@dataclass(frozen=True)
class LocalExecutor:
    """Forked processes on this machine (the context is inherited, not pickled)."""

    workers: int

    def map(self, job: Job[Any, T, R], items: Sequence[T]) -> Iterator[R]:
        """See :meth:`Executor.map`."""
        step, context = job.step, job.context
        return forked_map(lambda item: step(context, item), items, workers=self.workers,
                          min_per_worker=job.min_per_worker, encode=job.encode,
                          decode=job.decode)


#: What stages take as ``workers``: an executor, a number of local processes, or None
#: for one local process per core.
Workers = Executor | int | None


def as_executor(workers: Workers) -> Executor:
    """The executor ``workers`` stands for (a number: that many local processes)."""
    if workers is None:
        return LocalExecutor(default_workers())
    if isinstance(workers, int):
        return LocalExecutor(max(1, workers))
    return workers


@contextmanager
def open_executor(settings: ExecutorSettings = ExecutorSettings(), *,
                  sources: Iterable[tuple[Any, ModelSource]] = (),
                  notify: Notify | None = None) -> Iterator[Executor]:
    """The executor ``settings`` ask for, open for the block.

    Parameters
    ----------
    settings : ExecutorSettings
        Local processes (``jobs``), or a Dask cluster (``cluster``).
    sources : iterable of (model, ModelSource)
        How workers of a cluster rebuild models that cannot be pickled: each
        model found in a job's context is sent as its source instead.
    notify : callable, optional
        Gets one-line messages for the user: the cluster's workers and its
        dashboard address.

    Raises
    ------
    ParallelError
        ``cluster`` is asked for without Dask distributed installed, or the
        scheduler cannot be reached or has no workers.
    """
    if settings.cluster is None:
        yield LocalExecutor(settings.jobs or default_workers())
        return
    kind, where = parse_cluster(settings.cluster)
    try:
        from slicer.parallel import cluster
    except ImportError as exc:
        raise ParallelError(f"--cluster needs Dask distributed, which is not installed "
                            f"({exc.name or exc}): pip install 'frepslice[cluster]'") from None
    with cluster.dask_executor(kind, where, settings, tuple(sources), notify) as ex:
        yield ex
