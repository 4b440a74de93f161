"""Layers on a Dask cluster: a bounded window of tasks, results in order, lost workers retried."""

from __future__ import annotations

import contextlib
import logging
import urllib.request
import uuid
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import CancelledError
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TypeVar

import distributed
from distributed.client import ClosedClientError
from distributed.comm.core import CommClosedError

from slicer.parallel.executor import Job, Notify
from slicer.parallel.settings import ExecutorSettings, ParallelError
from slicer.parallel.source import ModelSource, Shipment, ship

__all__ = ["DaskExecutor", "dask_executor"]

T = TypeVar("T")
R = TypeVar("R")

#: Tasks kept in flight per worker thread when the settings leave the window at 0.
PER_THREAD = 4

#: Seconds between looks at the client's connection while a layer is awaited.
POLL = 1.0

#: What the client raises when the scheduler is gone (or never answers).
_LOST = (CommClosedError, ClosedClientError, CancelledError, OSError, TimeoutError)


class _StepFailed(Exception):
    """A layer's own error, carried past the handler of lost connections."""

    def __init__(self, error: BaseException) -> None:
        super().__init__(str(error))
        self.error = error


def _hold(shipment: Shipment) -> Shipment:
    """The task that keeps a job's context on the workers (recomputed if a worker dies)."""
    return shipment


def _run(step: Callable[[Any, Any], Any], shipment: Shipment, item: Any,
         encode: Callable[[Any], Any] | None) -> Any:
    """One item on a worker: the context unpickled once per worker, then reused."""
    out = step(shipment.value, item)
    return encode(out) if encode is not None else out


@dataclass(frozen=True)
class DaskExecutor:
    """Jobs as Dask tasks, submitted a window at a time and collected in item order."""

    client: distributed.Client
    address: str
    window: int
    sources: tuple[tuple[Any, ModelSource], ...]

    @property
    def workers(self) -> int:
        """Worker threads of the cluster now."""
        info = self.client.scheduler_info()
        return max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def map(self, job: Job[Any, T, R], items: Sequence[T]) -> Iterator[R]:
        """See :meth:`~slicer.parallel.executor.Executor.map`."""
        try:
            blob = ship(job.context, self.sources)
        except TypeError as exc:
            raise ParallelError(f"{exc}; give the model's source to send it to a cluster "
                                "(slicer.parallel.ModelSource)") from None
        return self._results(job, items, blob)

    def _results(self, job: Job[Any, T, R], items: Sequence[T], blob: bytes) -> Iterator[R]:
        if not items:
            return
        tag = uuid.uuid4().hex[:12]
        name = getattr(job.step, "__name__", "step").strip("_")
        window = self.window or PER_THREAD * self.workers
        pending: deque[distributed.Future] = deque()
        context = None
        try:
            context = self.client.submit(_hold, Shipment(blob), key=f"context-{name}-{tag}",
                                         pure=False)
            queued = iter(enumerate(items))
            while True:
                for i, item in queued:
                    pending.append(self.client.submit(
                        _run, job.step, context, item, job.encode, pure=False,
                        key=f"{name}-{tag}-{i}", priority=-i))
                    if len(pending) >= window:
                        break
                if not pending:
                    return
                out = self._result(pending.popleft())
                yield job.decode(out) if job.decode is not None else out
        except _StepFailed as failed:
            raise failed.error from None
        except _LOST:
            raise ParallelError(f"lost the Dask scheduler at {self.address} during the run "
                                "(no output was written)") from None
        finally:
            with contextlib.suppress(*_LOST):  # nothing to tidy on a scheduler that is gone
                for fut in pending:
                    fut.cancel()
                if context is not None:
                    context.release()

    def _result(self, future: distributed.Future) -> Any:
        """``future``'s result; a lost connection raises even where Dask would wait on
        (a future submitted while the client was reconnecting is never cancelled)."""
        while True:
            try:
                return future.result(timeout=POLL)
            except TimeoutError:
                if not future.done():
                    # Dask gives up reconnecting after the connect timeout and closes.
                    if self.client.status not in ("running", "connecting", "newly-created"):
                        raise CancelledError("the client closed") from None
                    continue
            except _LOST as exc:
                if future.status == "error":
                    raise _StepFailed(exc) from None  # the step's own OSError or the like
                raise
            try:  # finished as the wait ran out
                return future.result()
            except Exception as exc:
                raise _StepFailed(exc) from None


def _connect(where: str, timeout: float) -> distributed.Client:
    try:
        return distributed.Client(where, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError):
        raise ParallelError(f"cannot reach the Dask scheduler at {where} within {timeout:g} s "
                            f"(is 'dask scheduler' running there?)") from None


@contextmanager
def dask_executor(kind: str, where: int | str, settings: ExecutorSettings,
                  sources: tuple[tuple[Any, ModelSource], ...],
                  notify: Notify | None) -> Iterator[DaskExecutor]:
    """A client of the scheduler at ``where`` (``kind`` "remote"), or of a local cluster of
    ``where`` worker processes started now and stopped after (``kind`` "local")."""
    local = None
    try:
        if kind == "local":
            local = _local_cluster(int(where))
            client = distributed.Client(local, set_as_default=False)
            address = local.scheduler_address
        else:
            client = _connect(str(where), settings.connect_timeout)
            address = str(where)
        try:
            try:
                client.wait_for_workers(1, timeout=settings.connect_timeout)
            except (TimeoutError, OSError):
                raise ParallelError(f"the Dask scheduler at {address} has no workers "
                                    f"(start some: dask worker {address})") from None
            ex = DaskExecutor(client, address, settings.window, sources)
            if notify is not None:
                notify(_describe(client, address, ex.workers))
            yield ex
        finally:
            with contextlib.suppress(*_LOST):
                client.close(timeout=settings.connect_timeout)
    finally:
        if local is not None:
            local.close()


def _local_cluster(n: int) -> distributed.LocalCluster:
    """``n`` single-threaded worker processes (numpy work holds the GIL in places)."""
    return distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                    host="127.0.0.1", silence_logs=logging.ERROR,
                                    dashboard_address="127.0.0.1:0" if _has_bokeh() else None)


def _has_bokeh() -> bool:
    """Whether Dask's dashboard can draw here (its pages need bokeh)."""
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


def _describe(client: distributed.Client, address: str, threads: int) -> str:
    """``Dask scheduler ADDRESS: N worker threads, dashboard URL`` for the user."""
    text = f"Dask scheduler {address}: {threads} worker thread{'s' if threads > 1 else ''}"
    if "dashboard" in client.scheduler_info().get("services", {}) \
            and _serves(client.dashboard_link):
        text += f", dashboard {client.dashboard_link}"
    return text


def _serves(url: str) -> bool:
    """Whether the scheduler's web server has the dashboard page: it always has an HTTP
    port, but draws the dashboard only where bokeh is installed."""
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    try:
        with opener.open(url, timeout=2.0) as reply:
            return bool(reply.status == 200)
    except (OSError, ValueError):
        return False
