"""HyperFun language: the reference's conformance probes, errors and caps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frep.errors import ModelFileError
from frep.hyperfun import (
    ERROR_VALUE,
    HyperFunError,
    HyperFunLimitError,
    HyperFunSyntaxError,
    load,
    loads,
    runtime_error_count,
)

STRATEGIES = ["lower", "interpret"]


def body(text: str, head: str = "m(x[3], a[1])") -> str:
    return f"{head} {{\n{text}\n}}\n"


def value_at(src: str, point: tuple[float, float, float], strategy: str = "lower",
             **kw: object) -> tuple[float, int]:
    shape = loads(src, strategy=strategy, **kw)  # type: ignore[arg-type]
    pts = np.array([point], dtype=float)
    return float(shape.evaluate(pts)[0]), runtime_error_count(shape, pts)


PROBES = [
    ("m = -x[1]^2;", (2, 0, 0), 4.0),
    ("m = 2^3^2;", (0, 0, 0), 64.0),
    ("m = 1 | 2 * 3 & 4;", (0, 0, 0), 3.4021676812364632),
    ("m = sign(-3) + 10*mod(7.6, 3);", (0, 0, 0), 21.0),
    ("m = 1/x[1];", (2e-6, 0, 0), 500000.0),
    ("m = x[1]^2.5;", (4, 0, 0), 32.0),
    ("q = 0; if (2 <= x[1] < 5.5) then q = 1; endif; m = q;", (7, 0, 0), 1.0),
]


@pytest.mark.parametrize("strategy", STRATEGIES)
@pytest.mark.parametrize(("text", "point", "expected"), PROBES)
def test_probe_values(text: str, point: tuple, expected: float, strategy: str) -> None:
    v, errors = value_at(body(text), point, strategy)
    assert v == pytest.approx(expected, rel=1e-12)
    assert errors == 0


@pytest.mark.parametrize("strategy", STRATEGIES)
@pytest.mark.parametrize(("text", "point"), [
    ("m = 1/x[1];", (5e-7, 0, 0)),
    ("m = (-8)^(1/3) + x[1];", (1, 0, 0)),
    ("m = x[1]^2.5;", (-1, 0, 0)),
    ("if x[1] > 100 then w = 1; endif; m = w;", (0, 0, 0)),
    ("m = sqrt(x[1]);", (-1, 0, 0)),
    ("m = log(x[1]);", (0, 0, 0)),
    ("m = x[1]^(-1);", (0, 0, 0)),
    ("array p[2]; p[1] = 1; m = p[x[1]];", (2, 0, 0)),
    ("array p[2]; p[1] = 1; p[2] = 2; m = p[x[1]];", (3, 0, 0)),
])
def test_probe_runtime_errors(text: str, point: tuple, strategy: str) -> None:
    v, errors = value_at(body(text), point, strategy)
    assert v == ERROR_VALUE
    assert errors == 1


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_shift_maps_array_in_place(strategy: str) -> None:
    src = body("array xt[3], c[3]; xt[1]=x[1]; xt[2]=x[2]; xt[3]=x[3];"
               " c[1]=0; c[2]=0; c[3]=0; dummy = hfShift3D(xt, 1, 0, 0);"
               " m = hfSphere(xt, c, 1);")
    assert value_at(src, (1, 0, 0), strategy)[0] == 1.0
    assert value_at(src, (0, 0, 0), strategy)[0] == 0.0


def test_case_insensitive_and_crlf() -> None:
    src = "M(X[3], A[1]) {\r\n ArRaY P[3]; P[1]=0; p[2]=0; P[3]=0;\r\n M = HFSPHERE(x,p,1);\r\n}\r\n"
    shape = loads(src)
    assert shape.object_name == "m"
    assert shape.evaluate([[0, 0, 0]])[0] == 1.0


@pytest.mark.parametrize(("text", "message", "line", "col"), [
    ("m = w + 1; w = 2;", "Unassigned identificator used in expression", 2, 5),
    ("x[1] = 2; m = 1;", "Body name expected", 2, 1),
    ("a[1] = 2; m = 1;", "Body name expected", 2, 1),
    ("b = 1 xor 0; m = b;", "Semicolon expected", 2, 7),
    ("m = 1 +;", "Expression expected", 2, 8),
    ("m = hfSphere(x, 1);", "Only array name expected", 2, 17),
    ("m = nosuch(1);", "Unknown function", 2, 5),
    ("if x[1] > 0 q = 1; endif; m = 1;", 'Reserved word "then" expected', 2, 13),
])
def test_parse_errors(text: str, message: str, line: int, col: int) -> None:
    with pytest.raises(HyperFunSyntaxError) as info:
        loads(body(text), path="t.hf")
    err = info.value
    assert isinstance(err, ModelFileError)
    assert message in err.message
    assert (err.line, err.col) == (line, col)
    assert str(err).startswith(f"t.hf:{line}:{col}: ")


def test_missing_brace() -> None:
    with pytest.raises(HyperFunSyntaxError, match=r"<string>:1:14: Left brace expected"):
        loads("m(x[3],a[1]) m = 1; }")


@pytest.mark.parametrize("number", ["1e-05", "05"])
def test_zero_led_numbers_accepted_with_warning(number: str) -> None:
    shape = loads(body(f"q = {number}; m = q;"))
    assert shape.warnings and "leading zero" in shape.warnings[0]
    assert shape.evaluate([[0, 0, 0]])[0] == float(number)


def test_objects_default_and_calls() -> None:
    src = ("ball(x[3], a[1]) { array c[3]; c = [0, 0, 0]; ball = hfSphere(x, c, a[1]); }\n"
           "other(x[3], a[1]) { other = ball(x, a) + 1; }\n")
    assert loads(src, a=[2]).object_name == "ball"  # no my_model: the first object
    assert loads(src, object="OTHER", a=[2]).evaluate([[0, 0, 0]])[0] == 5.0
    src2 = src + "my_model(x[3], a[1]) { my_model = other(x, a); }\n"
    assert loads(src2, a=[1]).object_name == "my_model"


def test_s_array_value_result() -> None:
    src = ("col(x[3], a[1], s[2]) { s[1] = x[1]; s[2] = 7; col = 1; }\n"
           "my_model(x[3], a[1], s[2]) { v = col(x, a, s); my_model = s[1] + s[2] + v; }\n")
    assert loads(src).evaluate([[2, 0, 0]])[0] == 10.0


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_while_loops(strategy: str) -> None:
    counted = body("i = 1; t = 0; while i <= 4 loop t = t + i*x[1]; i = i + 1; endloop; m = t;")
    assert value_at(counted, (2, 0, 0), strategy)[0] == 20.0
    per_point = body("t = x[1]; n = 0; while t > 1 loop t = t / 2; n = n + 1; endloop; m = n;")
    shape = loads(per_point, strategy="auto")
    assert not shape.lowered
    pts = np.array([[0.5, 0, 0], [8, 0, 0], [100, 0, 0]])
    assert shape.evaluate(pts).tolist() == [0.0, 3.0, 7.0]


def test_lowered_models_have_no_extern() -> None:
    shape = loads(body("m = 1 | x[1] & x[2] \\ x[3];"))
    assert shape.lowered and shape.error is None
    assert {i.op for i in shape.tape.instrs} >= {"r_union", "r_intersection"}


def test_caps() -> None:
    with pytest.raises(HyperFunLimitError, match=r"2:8: evaluation budget exhausted in this loop"):
        loads(body("i = 0; while 1 loop i = i + 1; endloop; m = i;"))
    with pytest.raises(HyperFunLimitError, match="nesting"):
        loads(body("m = " + "(" * 500 + "1" + ")" * 500 + ";"))
    with pytest.raises(HyperFunLimitError, match="characters"):
        loads(body("m = 1;" + " " * 2_000_001))
    with pytest.raises(HyperFunLimitError, match="cannot lower"):
        loads(body("t = x[1]; while t > 1 loop t = t / 2; endloop; m = t;"), strategy="lower")


def test_a_loop_endless_at_some_points_exhausts_the_budget() -> None:
    src = body("t = 1; while x[1] > 0 loop t = t + 1; endloop; m = t;")
    shape = loads(src, strategy="interpret")
    assert shape.evaluate(np.array([[-1.0, 0, 0]]))[0] == 1.0
    with pytest.raises(HyperFunLimitError, match=r"2:8: evaluation budget exhausted in this "
                                                 r"loop: 20,000 operations per point"):
        shape.evaluate(np.array([[1.0, 0, 0], [-1.0, 0, 0]]))


PROGRAM = body("""
array p[3];
p[1] = x[1]; p[2] = x[2] * 2; p[3] = x[3] - 1;
q = 0;
if p[1] > 0 and p[2] < 1 then q = p[1] / (p[2] - 0.5); else q = sqrt(p[3]); endif;
w = hfBlendUni(q, p[2], 1, 2, 3) | x[3] ^ 3 \\ (x[1] ^ 1.5);
m = w + mod(x[1]*10, 3) + int(x[2] * 3) + frac(x[3]*2);
""")

coords = st.floats(min_value=-3, max_value=3, allow_nan=False)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.tuples(coords, coords, coords), min_size=1, max_size=20))
def test_lowered_and_interpreted_agree(points: list[tuple[float, float, float]]) -> None:
    pts = np.array(points)
    low, interp = loads(PROGRAM, strategy="lower"), loads(PROGRAM, strategy="interpret")
    np.testing.assert_array_equal(low.runtime_errors(pts), interp.runtime_errors(pts))
    np.testing.assert_allclose(low.evaluate(pts), interp.evaluate(pts), rtol=1e-12, atol=0)


DATA = Path(__file__).parent / "data" / "hyperfun"


@pytest.mark.parametrize("name", ["library_mix.hf", "twisted_block.hf"])
def test_library_models_lower_and_interpret_alike(name: str) -> None:
    low = load(DATA / name, strategy="lower")
    interp = load(DATA / name, strategy="interpret")
    pts = np.random.default_rng(7).uniform(-6, 6, (300, 3))
    np.testing.assert_array_equal(low.runtime_errors(pts), interp.runtime_errors(pts))
    np.testing.assert_allclose(low.evaluate(pts), interp.evaluate(pts), rtol=1e-12, atol=1e-12)


def test_library_reference_formulas() -> None:
    src = body("array c[3]; c = [1, 0, 0]; m = hfTorusZ(x, c, 2, 1) + 10*hfBlock(x, c, 1, 1, 1);")
    shape = loads(src)
    p = np.array([[3.5, 0.0, 0.0]])
    torus = 1 - 2.5**2 - 4 + 2 * 2 * 2.5
    sx, sy, sz = (3.5 - 1) * (2 - 3.5), 0 * 1.0, 0 * 1.0
    i1 = sx + sy - np.hypot(sx, sy)
    block = i1 + sz - np.hypot(i1, sz)
    assert shape.evaluate(p)[0] == pytest.approx(torus + 10 * block, rel=1e-12)


def test_short_library_array_is_load_error() -> None:
    with pytest.raises(HyperFunError, match="too short"):
        loads(body("array v[2], s1[1]; v = [0, 0]; s1 = [1]; m = hfConvPoint(x, v, s1, 1);"))
