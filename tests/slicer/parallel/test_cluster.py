"""A real Dask cluster: the same bytes as the serial run, lost workers replaced, clear errors."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from frep import gallery  # noqa: E402
from slicer.cli.main import main  # noqa: E402
from slicer.parallel import ExecutorSettings, Job, ParallelError, open_executor  # noqa: E402
from slicer.parallel.source import ModelSource, rebuilt  # noqa: E402
from slicer.pipeline import slice_model  # noqa: E402
from slicer.raster.placement import plan_layers  # noqa: E402
from slicer.raster.stack import write_png_stack  # noqa: E402
from slicer.settings.fdm import load_profile  # noqa: E402

#: A HyperFun ball whose radius is the parameter a[1] (--param): options travel too.
HF = """\
my_model(x[3], a[1])
{
  my_model = a[1]^2 - (x[1]^2 + x[2]^2 + x[3]^2);
}
"""

#: A Python model whose field is Python code holding a lock: no pickler can send it, so
#: a cluster's workers must rebuild it from the file's text.
LOCKED = """\
import threading
import numpy as np
from frep.box import Box
from frep.shape import Shape
from frep.tape import Extern

guard = threading.Lock()

def ball(x, y, z):
    with guard:
        return 36.0 - (x * x + y * y + z * z)

model = Shape(Extern(ball, "ball"), Box.of((-7, -7, -7), (7, 7, 7)))
"""


@pytest.fixture(scope="module")
def cluster() -> Iterator[distributed.LocalCluster]:
    """Two single-threaded worker processes, as ``--cluster local:2`` starts them."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as c:
        yield c


def _settings(cluster: distributed.LocalCluster) -> ExecutorSettings:
    return ExecutorSettings(cluster=cluster.scheduler_address, connect_timeout=60)


def _slice(tmp: Path, out: str, *args: str) -> bytes:
    assert main(["slice", *args, "-o", str(tmp / out)]) == 0
    return (tmp / out).read_bytes()


@pytest.mark.parametrize(("model", "args"), [
    ("gallery:sphere", ("--set", "layer_height=0.3", "--set", "support_material=everywhere")),
    ("model.hf", ("--set", "layer_height=0.3", "--param", "6")),
], ids=["gallery-with-support", "hyperfun"])
def test_gcode_is_the_serial_runs(cluster, tmp_path, monkeypatch, model, args) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "model.hf").write_text(HF)
    serial = _slice(tmp_path, "serial.gcode", model, *args, "--jobs", "1")
    remote = _slice(tmp_path, "dask.gcode", model, *args, "--cluster",
                    cluster.scheduler_address, "--cluster-timeout", "60")
    assert remote == serial and b";TYPE:External perimeter" in serial


@pytest.mark.parametrize(("model", "out", "args"), [
    ("gallery:sphere", "s.zip", ("-p", "sls-generic", "--set", "layer_height=1")),
    ("model.hf", "h.zip", ("-p", "sls-generic", "--set", "layer_height=1", "--antialias",
                           "--param", "6")),
    ("locked.py", "p.zip", ("-p", "sls-generic", "--set", "layer_height=1")),
    ("gallery:sphere", "s.cli", ("-p", "sls-generic", "--set", "layer_height=1")),
    ("model.hf", "h.sl1", ("-p", "prusa-sl1s", "--set", "layer_height=1", "--param", "6")),
], ids=["stack", "hyperfun-stack-antialiased", "python-callable-stack", "cli", "sl1"])
def test_layer_files_are_the_serial_runs(cluster, tmp_path, monkeypatch, model, out,
                                         args) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    (tmp_path / "model.hf").write_text(HF)
    (tmp_path / "locked.py").write_text(LOCKED)
    serial = _slice(tmp_path, "serial" + out, model, *args, "--jobs", "1")
    remote = _slice(tmp_path, out, model, *args, "--cluster", cluster.scheduler_address,
                    "--cluster-timeout", "60")
    assert remote == serial and len(serial) > 1000


def _misses(context: object, item: int) -> tuple[int, int]:
    return os.getpid(), rebuilt.cache_info().misses


def test_each_worker_builds_the_model_once(cluster) -> None:
    source = ModelSource(_sphere, ())
    model = _sphere()
    with open_executor(_settings(cluster), sources=[(model, source)]) as ex:
        seen = list(ex.map(Job(_misses, model), list(range(24))))
        again = list(ex.map(Job(_misses, model), list(range(24))))
    by_worker: dict[int, set[int]] = {}
    for pid, misses in seen + again:
        by_worker.setdefault(pid, set()).add(misses)
    assert len(by_worker) == 2  # both workers took part ...
    assert all(len(m) == 1 for m in by_worker.values())  # ... and built it once each


def _sphere():
    return gallery.get("sphere").build()


def test_a_model_that_cannot_be_sent_is_a_clear_error(cluster, tmp_path) -> None:
    path = tmp_path / "locked.py"
    path.write_text(LOCKED)
    from slicer.cli.models import load_model

    shape, _ = load_model(str(path))
    profile = load_profile("prusa-mk3s")
    with open_executor(_settings(cluster)) as ex, \
            pytest.raises(ParallelError, match="give the model's source"):
        slice_model(shape, profile, workers=ex)


def test_a_worker_killed_mid_job_is_replaced_and_the_bytes_are_the_same(cluster,
                                                                        tmp_path) -> None:
    shape = gallery.get("sphere").build()
    plan = plan_layers(shape, layer_height=0.5, pitch=0.05, build=(340.0, 340.0, 420.0),
                       keep_position=False)
    serial = tmp_path / "serial.zip"
    write_png_stack(shape, plan, serial, pitch=0.05, workers=1)
    client = distributed.Client(cluster.scheduler_address, set_as_default=False)
    killed: list[int] = []

    def kill_one(done: int, total: int) -> None:
        if done == 5 and not killed:
            pid = next(iter(client.run(os.getpid).values()))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    remote = tmp_path / "dask.zip"
    try:
        with open_executor(_settings(cluster)) as ex:
            write_png_stack(shape, plan, remote, pitch=0.05, progress=kill_one, workers=ex)
        client.wait_for_workers(2, timeout=60)
        pids = set(client.run(os.getpid).values())
    finally:
        client.close()
    assert killed and killed[0] not in pids and len(pids) == 2  # the nanny restarted it
    assert remote.read_bytes() == serial.read_bytes()


def test_an_unreachable_scheduler_is_one_line_and_writes_nothing(tmp_path, capsys) -> None:
    out = tmp_path / "s.gcode"
    rc = main(["slice", "gallery:sphere", "-o", str(out), "--cluster", "tcp://127.0.0.1:9",
               "--cluster-timeout", "1"])
    err = capsys.readouterr().err.strip()
    assert rc == 1 and not out.exists() and list(tmp_path.iterdir()) == []
    assert err == ("frepslice: error: cannot reach the Dask scheduler at tcp://127.0.0.1:9 "
                   "within 1 s (is 'dask scheduler' running there?)")


def test_a_scheduler_that_goes_away_is_one_line_and_writes_nothing(tmp_path) -> None:
    """A scheduler and a worker started with Dask's own commands, as the README says."""
    bin_dir = Path(sys.executable).parent
    port = 20000 + os.getpid() % 20000
    address = f"tcp://127.0.0.1:{port}"
    sched = subprocess.Popen([bin_dir / "dask", "scheduler", "--host", "127.0.0.1", "--port",
                              str(port), "--no-dashboard"], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    work = subprocess.Popen([bin_dir / "dask", "worker", address, "--nworkers", "1",
                             "--nthreads", "1", "--no-dashboard"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    out = tmp_path / "rind.zip"
    try:
        run = subprocess.Popen([sys.executable, "-m", "slicer", "slice", "gallery:rind", "-p",
                                "sls-generic", "-o", str(out), "--cluster", address,
                                "--cluster-timeout", "10"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, cwd=tmp_path)
        # Once the run has its worker, take the scheduler away.
        for line in run.stderr:
            if line.startswith("frepslice: Dask scheduler"):
                break
        sched.kill()
        err = run.stderr.read().strip().splitlines()
        rc = run.wait(timeout=120)
    finally:
        for p in (sched, work):
            p.kill()
            p.wait()
    assert rc == 1 and not out.exists() and list(tmp_path.iterdir()) == []
    assert err[-1] == (f"frepslice: error: lost the Dask scheduler at {address} during the "
                       "run (no output was written)"), err
    assert not any("Traceback" in line for line in err)


def test_without_the_extra_cluster_says_what_to_install(tmp_path) -> None:
    code = ("import sys; sys.modules['distributed'] = None\n"
            "from slicer.cli.main import main\n"
            f"sys.exit(main(['slice', 'gallery:sphere', '-o', {str(tmp_path / 's.gcode')!r}, "
            "'--cluster', 'local:2']))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 1 and not (tmp_path / "s.gcode").exists()
    assert r.stderr.strip().startswith("frepslice: error: --cluster needs Dask distributed")
    assert "pip install 'frepslice[cluster]'" in r.stderr and len(r.stderr.splitlines()) == 1
