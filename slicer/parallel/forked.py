"""Independent items computed by forked processes, streamed back in order with bounded memory."""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterator, Sequence
from multiprocessing.connection import Connection
from typing import Any, TypeVar

__all__ = ["default_workers", "forked_map"]

T = TypeVar("T")
R = TypeVar("R")


def default_workers() -> int:
    """Processes to use when the caller does not say: one per core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # no affinity on this platform (macOS, Windows)
        return os.cpu_count() or 1


def forked_map(fn: Callable[[T], R], items: Sequence[T], *, workers: int | None = None,
               min_per_worker: int = 2,
               encode: Callable[[R], Any] | None = None,
               decode: Callable[[Any], R] | None = None) -> Iterator[R]:
    """``fn(item)`` for every item, in order, made by ``workers`` forked processes ahead of
    the reader.

    ``fn`` and what it refers to (a model holding Python callables, support
    columns) are inherited by the fork, not pickled. Worker ``k`` takes items
    ``k, k + n, ...`` and sends each result back through a pipe, which blocks
    when full: each worker runs only a few results ahead, so memory stays
    bounded. ``encode`` and ``decode`` turn a result into something cheaper to
    pickle and back (shapely geometry as WKB). An exception in a worker is
    raised here. Closing the iterator stops the processes.

    With one worker, fewer than ``min_per_worker`` items per worker, or no
    ``fork`` on this platform, the items are computed here, one by one. The
    results never depend on the number of workers.
    """
    n = workers if workers is not None else default_workers()
    if n <= 1 or len(items) < min_per_worker * n or "fork" not in mp.get_all_start_methods():
        yield from (fn(item) for item in items)
        return
    ctx = mp.get_context("fork")
    conns: list[Connection] = []
    procs = []
    for k in range(n):
        recv, send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_worker, args=(fn, items[k::n], encode, send), daemon=True)
        proc.start()
        send.close()
        conns.append(recv)
        procs.append(proc)
    try:
        for i in range(len(items)):
            kind, payload = conns[i % n].recv()
            if kind == "error":
                raise payload
            yield decode(payload) if decode is not None else payload
    finally:
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
            proc.join()
        for c in conns:
            c.close()


def _worker(fn: Callable[[Any], Any], items: Sequence[Any],
            encode: Callable[[Any], Any] | None, conn: Connection) -> None:
    """Body of a forked process: one message per item, or the error that stopped it."""
    try:
        for item in items:
            result = fn(item)
            conn.send(("ok", encode(result) if encode is not None else result))
    except Exception as exc:  # noqa: BLE001 - any failure goes back to the parent
        conn.send(("error", exc))
    finally:
        conn.close()
