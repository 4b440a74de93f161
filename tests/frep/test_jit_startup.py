"""When the compiled kernels are loaded and compiled: never for short programs, and a first
compile is known before it starts."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import frep
from frep import gallery, jit

pytestmark = pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed")


def _run(code: str, **env: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, **env),
                         capture_output=True, text=True, check=True, timeout=120)
    return out.stdout.strip()


def test_short_programs_stay_on_numpy_without_importing_numba():
    code = ("import sys\nimport numpy as np\nimport frep\nfrom frep import jit\n"
            "s = frep.sphere(10.0)\nx = np.linspace(-12, 12, 1000)\n"
            "s.evaluate(np.stack([x, x, x], axis=1))\n"
            "print(len(s.tape) < jit.MIN_LENGTH, jit.applies(s.tape), 'numba' in sys.modules)")
    env = {k: v for k, v in os.environ.items() if k != "FREPSLICE_JIT"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.split() == ["True", "False", "False"]


def test_forcing_the_kernels_runs_short_programs_on_them():
    tape = frep.sphere(10.0).tape
    with jit.use(True):
        assert jit.applies(tape)
        x = np.array([0.0, 11.0])
        assert jit.evaluate_points(tape, x, x * 0, x * 0) == pytest.approx([100.0, -21.0])
    assert _run("import frep\nfrom frep import jit\nprint(jit.applies(frep.sphere(1.0).tape))",
                FREPSLICE_JIT="1") == "True"


def test_a_cold_cache_is_known_before_compiling(tmp_path):
    code = ("from frep import gallery, jit\n"
            "print(jit.needs_compiling(gallery.get('rind').build().tape))")
    assert _run(code, NUMBA_CACHE_DIR=str(tmp_path)) == "True"
    assert _run(code, NUMBA_CACHE_DIR=str(tmp_path), FREPSLICE_JIT="0") == "False"


def test_a_warm_cache_needs_no_compiling():
    tape = gallery.get("rind").build().tape
    assert len(tape) >= jit.MIN_LENGTH
    jit.prepare()
    assert not jit.needs_compiling(tape)
    assert not jit.needs_compiling(frep.sphere(1.0).tape)  # numpy's: nothing to compile


def test_the_cache_directory_follows_the_kernels_sources(tmp_path):
    # Named by a digest of every kernel source: editing one (say the opcodes that the
    # tile tree inlines) starts a fresh cache instead of loading stale machine code.
    code = ("from frep.jit import cachedir, dense\n"
            "print(cachedir.CACHE_DIR)\n"
            "print(dense.run_dense._cache._cache_path)")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()
    from frep.jit.cachedir import source_digest

    assert out[0] == str(tmp_path / "frepslice" / "numba" / source_digest())
    assert out[1].startswith(out[0])
    # A directory the user gives numba is kept.
    mine = str(tmp_path / "mine")
    assert _run("from frep.jit import cachedir\nprint(cachedir.CACHE_DIR)",
                NUMBA_CACHE_DIR=mine) == mine
