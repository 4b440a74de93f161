"""Executor settings: closed ranges, one-line errors naming the flag, cluster addresses."""

from __future__ import annotations

import dataclasses
import math

import pytest

from slicer.parallel import ExecutorSettings, ParallelError, parse_cluster


def test_every_number_has_a_closed_range_holding_its_default() -> None:
    for f in dataclasses.fields(ExecutorSettings):
        if "min" not in f.metadata:
            continue
        lo, hi = f.metadata["min"], f.metadata["max"]
        assert math.isfinite(lo) and math.isfinite(hi) and lo < hi, f.name
        assert lo <= f.default <= hi or (f.metadata["zero"] and f.default == 0), f.name


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"jobs": -1}, "--jobs: must be 0, or 1 to 1024 (got -1)"),
    ({"jobs": 5000}, "--jobs: must be 0, or 1 to 1024 (got 5000)"),
    ({"jobs": 2.5}, "--jobs: expected a whole number (got 2.5)"),
    ({"connect_timeout": math.inf}, "--cluster-timeout: expected a number (got inf)"),
    ({"connect_timeout": 0.1}, "--cluster-timeout: must be 0.5 to 600 (got 0.1)"),
    ({"window": -3}, "window: must be 0, or 1 to 100000 (got -3)"),
    ({"cluster": "local:0"}, "--cluster local:0: a local cluster has 1 to 256 workers (got 0)"),
    ({"cluster": "localhost"}, "--cluster 'localhost': expected a scheduler address such as "
                               "tcp://HOST:8786, or local:N"),
    ({"cluster": "tcp://host"}, "expected a scheduler address"),
    ({"cluster": "local:2", "jobs": 2}, "with --cluster the cluster's workers do the work"),
])
def test_bad_settings_are_one_line_errors(kwargs: dict, message: str) -> None:
    with pytest.raises(ParallelError) as err:
        ExecutorSettings(**kwargs)
    assert message in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize(("spec", "parsed"), [
    ("local:3", ("local", 3)),
    ("tcp://10.0.0.5:8786", ("remote", "tcp://10.0.0.5:8786")),
    (" tls://sched.example:8786 ", ("remote", "tls://sched.example:8786")),
    ("tcp://[::1]:8786", ("remote", "tcp://[::1]:8786")),
    ("tcp://a:b:8786", None),
])
def test_cluster_addresses(spec: str, parsed: tuple | None) -> None:
    if parsed is None:
        with pytest.raises(ParallelError):
            parse_cluster(spec)
    else:
        assert parse_cluster(spec) == parsed
