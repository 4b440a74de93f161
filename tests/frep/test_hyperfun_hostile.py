"""HyperFun programs written to break the reader: numbers, chains, budgets, tables."""

from __future__ import annotations

import pickle
import time

import numpy as np
import pytest

from frep.hyperfun import (
    ERROR_VALUE,
    HyperFunError,
    HyperFunLimitError,
    HyperFunSyntaxError,
    Limits,
    loads,
    runtime_error_count,
)
from frep.hyperfun.budget import ENVIRONMENT


def body(text: str, head: str = "m(x[3], a[1])") -> str:
    return f"{head} {{\n{text}\n}}\n"


PTS = np.array([[0.5, 0.0, 0.0], [2.0, 1.0, -1.0], [-3.0, 0.5, 4.0]])


# -- numbers and identifiers: the HyperFun grammar, ASCII only ---------------------------
@pytest.mark.parametrize("src, message", [
    (body("array b[1e999]; m = 1;"), r"2:9: array size 1e999 exceeds the limit"),
    ("m(x[1e999], a[1]) { m = 1; }", r"1:5: array size 1e999 exceeds the limit"),
    (body("array b[0.2]; m = 1;"), r"Array size must be greater zero"),
    (body("m = x[1]\u00b2;"), r"2:9: Unknown lexem found: '\u00b2'"),
    (body("m = \u0663 - x[1];"), r"2:5: Unknown lexem found: '\u0663'"),
    (body("m = \uff13 - x[1];"), r"2:5: Unknown lexem found: '\uff13'"),
    (body("\u00e9t\u00e9 = 1; m = x[1];"), r"2:1: Unknown lexem found: '\u00e9'"),
    (body("m = 3x;"), r"Wrong format of number"),
])
def test_numbers_and_names_follow_the_grammar(src: str, message: str) -> None:
    with pytest.raises(HyperFunError, match=message):
        loads(src)


@pytest.mark.parametrize("strategy", ["lower", "interpret"])
def test_infinite_exponents_are_powers_not_conversions(strategy: str) -> None:
    inf = loads(body("m = x[1]^1e999;"), strategy=strategy)
    assert inf.evaluate(PTS).tolist() == [0.0, ERROR_VALUE, ERROR_VALUE]  # 0.5^inf, then inf
    nan = loads(body("m = x[1]^(1e999-1e999);"), strategy=strategy)
    assert runtime_error_count(nan, PTS) == len(PTS)
    neg = loads(body("m = x[1]^(-1e999);"), strategy=strategy)
    assert neg.evaluate(PTS)[1] == 0.0


def test_overflowing_literals_warn() -> None:
    assert any("overflows to infinity" in w for w in loads(body("m = 1e999;")).warnings)


@pytest.mark.parametrize("src", [
    body("m = hfSawtooth(x[1], 1e999, 1, 1);"),
    body("array v[9], t[3], w[1]; v = [0,0,0, 1,0,0, 0,1,0]; t = [1, 2, 1e999]; w = [1];"
         " m = hfConvMesh(x, v, t, w, 0.5);"),
    body("array b[6], w[8]; b = [0,0,0,1,1,1]; w = [1,1,1,1,1,1,1,1];"
         " m = hfBezierVolume(x, 1e999, 2, 2, b, w);"),
])
def test_library_counts_that_are_not_finite_are_errors(src: str) -> None:
    with pytest.raises(HyperFunError, match=r"2:\d+: hf\w+: hf\w+ needs"):
        loads(src)


# -- operator chains: evaluated in a loop, not by recursion ------------------------------
@pytest.mark.parametrize("op", ["+", "-", "*", "^", "|", "&", "\\", "@", "and", "or", "<", "="])
@pytest.mark.parametrize("strategy", ["lower", "interpret"])
def test_long_operator_chains_work(op: str, strategy: str) -> None:
    chain = "x[1]" + f" {op} 1" * 2000
    if op in ("and", "or", "<", "="):
        src = body(f"q = 0; if {chain} then q = 1; endif; m = q - x[2];")
    else:
        src = body(f"m = 0 * ({chain}) + 1 - x[2];")
    shape = loads(src, strategy=strategy)
    assert np.all(np.isfinite(shape.evaluate(PTS)))


# -- the evaluation budget ---------------------------------------------------------------
def test_an_endless_loop_while_lowering_names_the_loop() -> None:
    start = time.monotonic()
    with pytest.raises(HyperFunLimitError, match=r"3:8: evaluation budget exhausted in this "
                                                 r"loop: loading may spend"):
        loads(body("i = 0;\nj = 0; while 1 loop i = i + 1; endloop; m = i;"))
    assert time.monotonic() - start < 10


def test_a_loop_on_the_point_names_the_loop() -> None:
    with pytest.raises(HyperFunLimitError, match=r"2:8: evaluation budget exhausted in this "
                                                 r"loop"):
        loads(body("i = 0; while (x[1] < 100) loop i = i + 1; endloop; m = i;"))


def test_nested_loops_name_the_innermost() -> None:
    src = body("i = 0; t = 0; while i < 1000 loop j = 0; while j < 1000 loop k = 0;\n"
               "while k < 1000 loop t = t + x[1]; k = k + 1; endloop; j = j + 1; endloop;"
               " i = i + 1; endloop; m = t;")
    with pytest.raises(HyperFunLimitError, match=r":3:1: evaluation budget exhausted in this loop"):
        loads(src)


def test_exponential_calls_name_a_call() -> None:
    src = "o0(x[3], a[1]) { o0 = x[1]; }\n" + "".join(
        f"o{i}(x[3], a[1]) {{ o{i} = o{i - 1}(x, a) + o{i - 1}(x, a); }}\n" for i in range(1, 18))
    with pytest.raises(HyperFunLimitError, match=r"evaluation budget exhausted in this call of o"):
        loads(src, object="o17")


def test_the_budget_is_spent_across_points_and_raised_by_limits() -> None:
    src = body("i = 0; t = 0; while i < 100 + x[1] * 0 loop t = t + 1; i = i + 1; endloop;"
               " m = t;")
    shape = loads(src)
    assert not shape.lowered
    assert shape.evaluate(PTS).tolist() == [100.0] * 3
    tight = loads(src, limits=Limits(ops_per_point=100, reserve=1))
    with pytest.raises(HyperFunLimitError, match=r"100 operations per point"):
        tight.evaluate(PTS)


def test_the_budget_error_survives_a_forked_worker() -> None:
    err = HyperFunLimitError("evaluation budget exhausted in this loop", "m.hf", 3, 4)
    again = pickle.loads(pickle.dumps(err))
    assert type(again) is HyperFunLimitError and str(again) == str(err)


def test_limits_come_from_the_environment() -> None:
    env = {ENVIRONMENT["ops_per_point"]: "5e5", ENVIRONMENT["seconds"]: "90"}
    limits = Limits.from_env(env)
    assert limits.ops_per_point == 5e5 and limits.seconds == 90 and limits.reserve == 1e8
    with pytest.raises(HyperFunError, match="FREPSLICE_HF_LOAD_OPS='lots': expected a positive"):
        Limits.from_env({ENVIRONMENT["load_ops"]: "lots"})
    with pytest.raises(ValueError, match="seconds must be a positive number"):
        Limits(seconds=float("nan"))


def test_the_load_has_a_wall_clock() -> None:
    src = body("i = 0; while 1 loop i = i + 1; endloop; m = i;")
    with pytest.raises(HyperFunLimitError, match=r"loading took more than 0.2 s, stopped in this "
                                                 r"loop"):
        loads(src, limits=Limits(load_ops=1e15, seconds=0.2))


# -- arrays indexed by the point ---------------------------------------------------------
TABLE = body("array b[100000]; i = 1; while i <= 300 loop b[i] = i; i = i + 1; endloop;"
             " m = b[x[1] * 10 + 100];")


@pytest.mark.parametrize("strategy", ["lower", "interpret"])
def test_a_long_array_read_by_the_point_is_a_table(strategy: str) -> None:
    shape = loads(TABLE, strategy=strategy)
    pts = np.array([[0.0, 0, 0], [5.0, 0, 0], [-9.95, 0, 0], [30.0, 0, 0], [-20.0, 0, 0]])
    # 100 and 150 are set; item 1 (x = -9.95 rounds to 1) too; 400 is unset, -100 out of range.
    assert shape.evaluate(pts).tolist() == [100.0, 150.0, 1.0, ERROR_VALUE, ERROR_VALUE]
    assert runtime_error_count(shape, pts) == 2
    if strategy == "lower":
        assert len(shape.tape) < 50


def test_lowered_and_interpreted_tables_agree() -> None:
    src = body("array b[30]; i = 1; while i <= 30 loop b[i] = i * x[2]; i = i + 1; endloop;"
               " b[x[1]] = 7; m = b[x[1] + 1] + b[x[1]];")
    pts = np.column_stack([np.linspace(-5, 40, 200), np.linspace(0, 1, 200), np.zeros(200)])
    low, interp = loads(src, strategy="lower"), loads(src, strategy="interpret")
    np.testing.assert_array_equal(low.evaluate(pts), interp.evaluate(pts))
    np.testing.assert_array_equal(low.runtime_errors(pts), interp.runtime_errors(pts))


# -- values that are not finite ------------------------------------------------------------
@pytest.mark.parametrize("text", ["m = 1e999 - 1e999;", "m = 1e999;", "m = -1e999;"])
def test_a_constant_that_is_not_finite_is_an_error_everywhere(text: str) -> None:
    shape = loads(body(text))
    assert shape.evaluate(PTS).tolist() == [ERROR_VALUE] * 3
    assert runtime_error_count(shape, PTS) == 3


def test_parameters_must_be_finite() -> None:
    with pytest.raises(HyperFunError, match=r"parameter a\[2\] is inf"):
        loads(body("m = a[1];", "m(x[3], a[2])"), a=[1.0, float("inf")])


def test_syntax_errors_stay_syntax_errors() -> None:
    with pytest.raises(HyperFunSyntaxError):
        loads(body("m = (1 + ;"))
