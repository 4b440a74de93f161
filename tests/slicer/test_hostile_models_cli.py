"""Models that once broke frepslice, through the command line as a user runs it.

Each file under tests/regressions/ once gave a traceback, hung ``slice`` or
``render``, or made them disagree. Each runs here as a subprocess with a timeout
(a hang fails the test), and must give the expected one-line error or succeed.
"""

from __future__ import annotations

import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

REGRESSIONS = Path(__file__).resolve().parent.parent / "regressions"
TIMEOUT = 90  # seconds; the slowest case takes about 10 on a loaded machine

LOOP = r"evaluation budget exhausted in this loop"
EMPTY = r"the model is empty: no point of its bounding box is inside"

#: file -> expected outcome of both ``slice`` and ``render``: a regex of the error, or
#: None for success (so slice and render agree).
CASES: dict[str, str | None] = {
    "hyperfun/array_size_inf.hf": r"array_size_inf.hf:2:25: array size 1e999 exceeds the limit",
    "hyperfun/header_size_inf.hf": r"header_size_inf.hf:2:5: array size 1e999 exceeds the limit",
    "hyperfun/power_inf.hf": None,
    "hyperfun/power_nan.hf": EMPTY,
    "hyperfun/superscript_digit.hf": r"superscript_digit.hf:2:30: Unknown lexem found: '\u00b2'",
    "hyperfun/arabic_digit.hf": r"arabic_digit.hf:2:21: Unknown lexem found: '\u0663'",
    "hyperfun/fullwidth_digit.hf": r"fullwidth_digit.hf:2:21: Unknown lexem found: '\uff13'",
    "hyperfun/chain_330.hf": None,
    "hyperfun/chain_330_logic.hf": None,
    "hyperfun/loop_on_point.hf": r"loop_on_point.hf:2:24: " + LOOP,
    "hyperfun/nested_loops.hf": r"nested_loops.hf:8:7: " + LOOP,
    "hyperfun/array_by_coordinate.hf": None,
    "hyperfun/exponential_calls.hf": r"exponential_calls.hf:\d+:\d+: evaluation budget exhausted "
                                     r"in this call of o\d+",
    "hyperfun/noise_huge.hf": EMPTY,
    "hyperfun/nan_field.hf": EMPTY,
    "hyperfun/inf_field.hf": EMPTY,
    "mesh/attr_x.3mf": r'attr_x.3mf: a vertex needs x, y, z as numbers \(got x="abc"',
    "mesh/attr_v1.3mf": r'attr_v1.3mf: a triangle needs v1, v2, v3 as integers \(got v1="x"',
    "mesh/bad_transform.3mf": r"bad_transform.3mf: a transform needs 12 finite numbers",
    "mesh/components_30_levels.3mf": r"components_30_levels.3mf: the build expands to more than "
                                     r"10000 meshes",
    "mesh/cycle.3mf": r"cycle.3mf: components nest more than 32 levels deep",
    "mesh/far.stl": r"far.stl: a vertex lies 9.81e\+29 mm from the origin, beyond 1e\+06 mm",
    "mesh/soup_1000.stl": r"soup_1000.stl: 1000 holes are left open after repair",
    "python/sphere_inf.py": r"sphere_inf.py: the model file raised ValueError: radius must be a "
                            r"finite positive number, got inf",
    "python/sqrt_half.py": None,
    "python/inf_half.py": None,
}

COMMANDS = {
    "slice": ["slice", "{model}", "-o", "out.gcode"],
    "render": ["render", "{model}", "-o", "out.png", "--size", "48", "--supersample", "1"],
}
#: Cases that hung slice or render, or that the two read differently: run both.
BOTH = {"hyperfun/loop_on_point.hf", "hyperfun/nested_loops.hf", "hyperfun/array_by_coordinate.hf",
        "hyperfun/exponential_calls.hf", "hyperfun/noise_huge.hf", "hyperfun/nan_field.hf",
        "hyperfun/inf_field.hf", "python/sqrt_half.py", "python/inf_half.py"}
RUNS = [(name, command) for name in CASES
        for command in (COMMANDS if name in BOTH else ["slice"])]


def run(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str] | None:
    """``frepslice ARGS`` in ``cwd``; None if it outlived the timeout."""
    try:
        return subprocess.run([sys.executable, "-m", "slicer", *args], cwd=cwd, text=True,
                              capture_output=True, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return None


def check_outcome(proc: subprocess.CompletedProcess[str] | None, expected: str | None) -> None:
    """Success, or one ``frepslice: error:`` line matching ``expected``; never a traceback."""
    assert proc is not None, f"hung (more than {TIMEOUT} s)"
    assert "Traceback" not in proc.stderr, proc.stderr[-2000:]
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("frepslice: error:")]
    if expected is None:
        assert proc.returncode == 0 and not errors, proc.stderr
        return
    assert proc.returncode == 1 and len(errors) == 1, proc.stderr
    assert re.search(expected, errors[0]), errors[0]


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Every run, two at a time (each is a process of its own), with what it left behind."""
    def one(case: tuple[str, str], cwd: Path) -> tuple:
        name, command = case
        args = [a.format(model=str(REGRESSIONS / name)) for a in COMMANDS[command]]
        proc = run(args, cwd)
        return proc, sorted(p.name for p in cwd.iterdir())

    # The folders are made here: tmp_path_factory is not safe to call from two threads.
    cwds = [tmp_path_factory.mktemp("run") for _ in RUNS]
    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(zip(RUNS, pool.map(one, RUNS, cwds), strict=True))


@pytest.mark.parametrize("name, command", RUNS)
def test_regression_files(name: str, command: str, outcomes: dict) -> None:
    proc, left = outcomes[name, command]
    check_outcome(proc, CASES[name])
    if CASES[name] is not None:
        assert left == []  # an error writes no output file


def test_half_nan_field_sliced_for_a_powder_bed_is_a_clean_error(tmp_path: Path) -> None:
    """It was ``ValueError: open contour`` (the solid runs off its box in y)."""
    model = str(REGRESSIONS / "hyperfun/sqrt_half.hf")
    for out in ("out.cli", "out.zip"):
        proc = run(["slice", model, "-p", "sls-generic", "-o", out], tmp_path)
        check_outcome(proc, r"the solid reaches (its bounding box|the edge of its layer image)")
    proc = run(["slice", model, "-o", "out.gcode"], tmp_path)
    check_outcome(proc, r"the solid reaches its bounding box in y: .*--bbox")
    # Render finds the solid's extent as the slicer does, so it says the same.
    proc = run(["render", model, "-o", "out.png", "--size", "48"], tmp_path)
    check_outcome(proc, r"the solid reaches its bounding box in y: .*--bbox")


def test_regression_files_are_all_listed() -> None:
    files = {str(p.relative_to(REGRESSIONS)) for p in REGRESSIONS.rglob("*")
             if p.is_file() and p.suffix != ".md"}
    checked_apart = {"hyperfun/sqrt_half.hf"}
    assert files - set(CASES) - checked_apart <= {p for p in files if p.startswith("fuzz/")}
