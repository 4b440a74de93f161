"""Public HyperFun models against values of the reference interpreter (``.tsv``)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from frep.hyperfun import load, runtime_errors
from tests.helpers.paths import require_shared, shared_path

SHARED = shared_path("models", "hyperfun")
MODELS = sorted(p.stem for p in SHARED.glob("*.hf")) if SHARED.is_dir() else []


def read_tsv(path: Path) -> tuple[list[float] | None, np.ndarray, np.ndarray, np.ndarray]:
    """Header parameters, points, reference values and the ERR mask of a ``.tsv``."""
    a = None
    pts, vals, err = [], [], []
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            m = re.search(r"\ba=([-0-9.,eE+]+)", line)
            if m and a is None:
                a = [float(v) for v in m.group(1).split(",")]
            continue
        cols = line.split("\t")
        if len(cols) < 4:
            continue
        pts.append([float(c) for c in cols[:3]])
        bad = cols[3].startswith("ERR")
        err.append(bad)
        vals.append(np.nan if bad else float(cols[3]))
    return a, np.array(pts), np.array(vals), np.array(err, dtype=bool)


@pytest.mark.skipif(not MODELS, reason=f"shared models not found at {SHARED}")
@pytest.mark.parametrize("strategy", ["auto", "interpret"])
@pytest.mark.parametrize("name", MODELS)
def test_model_matches_reference(name: str, strategy: str) -> None:
    a, pts, ref, err = read_tsv(SHARED / f"{name}.tsv")
    shape = load(SHARED / f"{name}.hf", a=a, strategy=strategy)
    got = shape.evaluate(pts)
    ok = ~err
    tol = 1e-9 * np.maximum(1.0, np.abs(ref[ok]))
    assert np.all(np.abs(got[ok] - ref[ok]) <= tol)
    assert np.array_equal(got[ok] >= 0, ref[ok] >= 0)
    mask = runtime_errors(shape, pts)
    assert np.array_equal(mask, err)
    assert np.all(got[err] < 0)


def test_models_present_or_skipped() -> None:
    require_shared("models", "hyperfun")
    assert len(MODELS) >= 4
