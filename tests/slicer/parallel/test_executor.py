"""Local executors: the same layer files from any number of processes; defaults per core."""

from __future__ import annotations

import datetime as dt
import os

import pytest

from frep import gallery
from slicer.parallel import (
    ExecutorSettings,
    LocalExecutor,
    as_executor,
    default_workers,
    open_executor,
)
from slicer.raster.common_layer import write_cli
from slicer.raster.placement import plan_layers
from slicer.raster.stack import write_png_stack
from slicer.settings.raster import load_raster_profile


def test_defaults_are_one_process_per_core() -> None:
    assert default_workers() == len(os.sched_getaffinity(0))
    assert as_executor(None) == LocalExecutor(default_workers())
    assert as_executor(3) == LocalExecutor(3) and as_executor(0) == LocalExecutor(1)
    with open_executor() as ex:
        assert ex == LocalExecutor(default_workers())
    with open_executor(ExecutorSettings(jobs=3)) as ex:
        assert ex == LocalExecutor(3)


@pytest.mark.parametrize("kind", ["stack", "cli"])
def test_layer_files_do_not_depend_on_the_number_of_processes(tmp_path, kind) -> None:
    shape = gallery.get("torus").build()
    sls = load_raster_profile("sls-generic")
    plan = plan_layers(shape, layer_height=1.0, pitch=0.1, build=sls.build_area)
    outs = []
    for n in (1, 2, 3):
        out = tmp_path / f"{n}.{'zip' if kind == 'stack' else 'cli'}"
        if kind == "stack":
            write_png_stack(shape, plan, out, pitch=0.1, workers=n)
        else:
            write_cli(shape, plan, out, scan=sls.scan, cli=sls.cli, pitch=0.1,
                      date=dt.date(2024, 1, 1), workers=LocalExecutor(n))
        outs.append(out.read_bytes())
    assert outs[0] == outs[1] == outs[2] and len(outs[0]) > 1000
