"""``--jobs`` and ``--cluster``: where a command's layers are made, and the model sent there."""

from __future__ import annotations

import argparse
import contextlib
import logging
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the modeller and the executors are imported when a command runs
    from frep.shape import Shape
    from slicer.cli.models import HyperFunOptions
    from slicer.parallel import Executor, ExecutorSettings, ModelSource

__all__ = ["add_worker_options", "model_source", "open_workers", "rebuild_model",
           "worker_settings"]


def add_worker_options(p: argparse.ArgumentParser) -> None:
    """``--jobs``, ``--cluster`` and ``--cluster-timeout``; read back with
    :func:`worker_settings`."""
    g = p.add_argument_group("parallel layers")
    g.add_argument("--jobs", type=int, default=0, metavar="N",
                   help="local processes making layers at once (default: one per core)")
    g.add_argument("--cluster", metavar="ADDRESS",
                   help="make the layers on a Dask cluster: a scheduler's address "
                        "(tcp://HOST:8786), or local:N to start N local workers for the run "
                        "(needs the 'cluster' extra)")
    g.add_argument("--cluster-timeout", type=float, default=30.0, metavar="S",
                   help="seconds to wait for the scheduler and a first worker (default 30)")


def worker_settings(args: argparse.Namespace) -> ExecutorSettings:
    """The executor settings of a command's options (ParallelError if out of range)."""
    from slicer.parallel import ExecutorSettings

    return ExecutorSettings(jobs=args.jobs, cluster=args.cluster,
                            connect_timeout=args.cluster_timeout)


def model_source(spec: str, hf: HyperFunOptions) -> ModelSource:
    """How a cluster's worker rebuilds the model ``spec``: its gallery name, or the file's
    name and bytes (HyperFun text with ``hf``, a Python model's text, a mesh)."""
    from slicer.parallel import ModelSource

    if spec.startswith("gallery:"):
        return ModelSource(rebuild_model, (spec, None, hf))
    path = Path(spec)
    return ModelSource(rebuild_model, (path.name, path.read_bytes(), hf))


def rebuild_model(name: str, data: bytes | None, hf: HyperFunOptions) -> Shape:
    """The model of :func:`model_source`, loaded on a worker as the command loaded it.

    A file is written under its own name into a temporary folder and loaded from there
    (a Python model that reads files beside it finds none).
    """
    from slicer.cli.models import load_model

    if data is None:
        return load_model(name, hf)[0]
    with tempfile.TemporaryDirectory(prefix="frepslice-model-") as tmp:
        path = Path(tmp) / name
        path.write_bytes(data)
        return load_model(str(path), hf)[0]


def _quiet_dask() -> None:
    """Dask logs a lost connection or a restarted worker with a traceback (and sets levels
    of its own per module); the command says what matters in one line instead."""
    names = [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
    for name in ["distributed", *names]:
        logging.getLogger(name).setLevel(logging.CRITICAL)


@contextmanager
def open_workers(args: argparse.Namespace, spec: str, shape: Shape, hf: HyperFunOptions
                 ) -> Iterator[Executor]:
    """The executor the options ask for, for the block; on a cluster the model (``spec``,
    as given on the command line) travels as its source and the scheduler (with its
    dashboard, if any) is named on stderr."""
    from slicer.parallel import open_executor

    settings = worker_settings(args)
    sources = [(shape, model_source(spec, hf))] if settings.cluster else []
    if settings.cluster:
        with contextlib.suppress(ImportError):  # open_executor says what to install
            import distributed  # noqa: F401 - sets up its loggers, quietened now
        _quiet_dask()

    def say(text: str) -> None:
        print(f"frepslice: {text}", file=sys.stderr, flush=True)

    with open_executor(settings, sources=sources, notify=say) as ex:
        yield ex
