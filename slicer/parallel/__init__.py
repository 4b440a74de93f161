"""Layer-parallel work: one executor over local processes or a Dask cluster."""

from slicer.parallel.executor import (
    Executor,
    Job,
    LocalExecutor,
    Workers,
    as_executor,
    open_executor,
)
from slicer.parallel.forked import default_workers, forked_map
from slicer.parallel.settings import ExecutorSettings, ParallelError, parse_cluster
from slicer.parallel.source import ModelSource

__all__ = ["Executor", "ExecutorSettings", "Job", "LocalExecutor", "ModelSource",
           "ParallelError", "Workers", "as_executor", "default_workers", "forked_map",
           "open_executor", "parse_cluster"]
