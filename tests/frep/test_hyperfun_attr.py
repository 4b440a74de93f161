"""HyperFun's attribute functions (hfA_*): values, writes through arrays, and quirks.

Each function is checked against a scalar transliteration of the reference's C
code (written here, point by point) or against hand-computed values, through
the final ``s`` array of a model, in both the lowered and the interpreted form.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frep.hyperfun import HyperFunError, load, loads
from frep.hyperfun.catalog import ATTRIBUTES, LIBRARY, QUIRK_NOTES
from frep.hyperfun.library_noise import GRAD3, PERM, glibc_rand, noise3, turbulence
from frep.hyperfun.parser import parse
from tests.helpers.paths import require_shared

RNG = np.random.default_rng(11)
PTS = RNG.uniform(-2.5, 2.5, (400, 3))


def model(body: str, arrays: str = "", sdim: int = 3, result: str = "1") -> str:
    decl = f"array {arrays};\n" if arrays else ""
    return f"m(x[3], a[1], s[{sdim}]) {{\n{decl}s = [{', '.join(['0'] * sdim)}];\n" \
           f"{body}\nm = {result};\n}}"


def attrs(text: str, pts: np.ndarray = PTS) -> np.ndarray:
    """s at ``pts`` (n, k), checking that the lowering and the interpreter agree."""
    low, interp = loads(text), loads(text, strategy="interpret")
    assert low.lowered and not interp.lowered
    a, b = low.evaluate_attributes(pts), interp.evaluate_attributes(pts)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(low.evaluate(pts), interp.evaluate(pts))
    return a


def field(text: str, pts: np.ndarray = PTS) -> np.ndarray:
    low, interp = loads(text), loads(text, strategy="interpret")
    np.testing.assert_array_equal(low.evaluate(pts), interp.evaluate(pts))
    return low.evaluate(pts)


# -- writes into s --------------------------------------------------------------------------
def test_setcolor_writes_s_where_f_is_not_negative():
    s = attrs(model("d = hfA_SetColor(x[1] - 0.5, s, 0.25, 0.5, 0.75);"))
    on = PTS[:, 0] - 0.5 >= 0
    assert np.all(s[on] == [0.25, 0.5, 0.75]) and np.all(s[~on] == 0)


@pytest.mark.parametrize("sdim, src, expect", [(2, 3, [7, 8]), (4, 3, [7, 8, 9, 0]),
                                                (3, 1, [7, 0, 0])])
def test_setattributes_copies_as_many_items_as_both_have(sdim, src, expect):
    vals = ", ".join(str(7 + i) for i in range(src))
    s = attrs(model(f"q = [{vals}]; d = hfA_SetAttributes(x[2], s, q);", f"q[{src}]", sdim))
    on = PTS[:, 1] >= 0
    assert np.all(s[on] == expect) and np.all(s[~on] == 0)


def test_writes_go_through_local_arrays_by_reference():
    text = model("t = [0, 0, 0]; d = hfA_SetColor(1, t, 0.1, 0.2, 0.3);\n"
                 "u = [0, 0, 0]; d = hfA_RGBToHSV(t, u); s[1] = u[1]; s[2] = u[2]; s[3] = u[3];",
                 "t[3], u[3]")
    assert attrs(text)[0] == pytest.approx([210.0, 2 / 3, 0.3], abs=1e-12)


def test_colour_writes_do_not_change_the_geometry():
    geometry = "hfSphere(x, c, 1) + 0.5 * x[1]"
    plain = model("c = [0, 0, 0];", "c[3]", result=geometry)
    painted = model("c = [0, 0, 0]; k = [0,0,0, 1,1,1, 0,1,0, 1,0,1];\n"
                    "d = hfA_SetColor(1 - x[1]^2 - x[2]^2, s, 1, 0, 0);\n"
                    "e = hfA_Spline(s, k, x[3], -1, 1);", "c[3], k[12]", result=geometry)
    np.testing.assert_array_equal(field(plain), field(painted))
    assert np.any(attrs(painted) != 0)


# -- procedural colours -----------------------------------------------------------------------
def wave_ref(t: float, c1: float, c2: float, freq: float) -> float:
    c = (1.0 + math.sin(freq * t)) / 2.0
    return c * (c1 - c2) + c2 if c1 > c2 else c * (c2 - c1) + c1


@pytest.mark.parametrize("c1, c2", [(0.2, 0.8), (0.8, 0.2), (-1.0, 3.0)])
def test_wave_maps_the_sine_onto_the_interval(c1, c2):
    got = field(model("", result=f"hfA_Wave(x[1], {c1}, {c2}, 3)"))
    ref = [wave_ref(p[0], c1, c2, 3.0) for p in PTS]
    np.testing.assert_array_equal(got, ref)
    assert got.min() >= min(c1, c2) and got.max() <= max(c1, c2)


def test_checkerboard_blocks_on_a_grid():
    # Blocks of 1 every 2 on each axis: cell centres with three even indices are in a block.
    idx = np.array([(i, j, k) for i in range(-3, 3) for j in range(-3, 3) for k in range(-3, 3)])
    pts = idx + 0.5
    text = model("b = [1, 1, 1]; g = [1, 1, 1]; cb = [1, 0.5, 0]; cg = [0, 0.5, 1];\n"
                 "d = hfA_CheckerBoard(x, b, g, s, cb, cg);", "b[3], g[3], cb[3], cg[3]")
    s = attrs(text, pts)
    inside = np.all(idx % 2 == 0, axis=1)
    assert np.all(s[inside] == [1, 0.5, 0]) and np.all(s[~inside] == [0, 0.5, 1])
    # Attribute sets of different sizes: the reference writes nothing.
    text = text.replace("cg[3]", "cg[2]").replace("cg = [0, 0.5, 1]", "cg = [0, 0.5]")
    assert np.all(attrs(text, pts) == 0)


def gardner_ref(p: np.ndarray, freq: float, phase: float) -> float:
    a = [freq * v for v in p]
    s = [math.sin(v) for v in a]
    ser = [s[i] + (1 / 1.17) * math.sin(a[i] / 1.35 + phase * s[(i + 2) % 3]) for i in range(3)]
    c = 2.17 / 1.17
    lo = math.pow(-c, 3)
    return (ser[0] * ser[1] * ser[2] - lo) / (-lo - lo)


def test_noiseg_is_gardners_series_normalised():
    got = field(model("", result="hfA_NoiseG(x, 1.7, 0.6)"))
    np.testing.assert_array_equal(got, [gardner_ref(p, 1.7, 0.6) for p in PTS])
    assert 0 <= got.min() and got.max() <= 1


def crackles_ref(p: np.ndarray, freq: float) -> float:
    x, y, z = p
    phase = (math.sqrt(x * x) + math.sqrt(y * y) + math.sqrt(z * z)) / 3.0
    n = [-1 + gardner_ref(np.array([a, a, b]), freq, phase) * 2.0
         for a, b in ((x, z), (y, x), (z, y))]
    v = n[0] + n[1] + n[2]
    i = int((v - math.floor(v)) * 1000.0)
    return (1.0 + math.sin(i * 2.0 * math.pi / 1000.0)) / 2.0


def banded_ref(noise: float, prob: list[float], colour: list[float], dim: int,
               first: bool) -> list[float]:
    colour = [*colour, 0.0]
    colour[len(prob)] = 1.1
    out = [0.0] * dim
    for i in range(len(prob) - 1):
        if prob[i] <= noise < prob[i + 1]:
            out = colour[dim * i:dim * i + dim]
            if first:
                break
    return out


BANDS = "pr = [0, 0.3, 0.6, 1]; cm = [1,0,0, 0,1,0, 0,0,1, 5];"


@pytest.mark.parametrize("call, ref, first", [
    ("hfA_Crackles(x, s, 2.5, cm, pr)", lambda p: crackles_ref(p, 2.5), False),
    ("hfA_Circles(x, s, cm, pr)", lambda p: math.fmod(math.sqrt(p @ p), 1.0), True),
])
def test_banded_patterns_pick_attribute_sets(call, ref, first):
    text = model(f"{BANDS}\nd = {call};", "pr[4], cm[10]")
    s = attrs(text)
    colour = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    want = [banded_ref(ref(p), [0, 0.3, 0.6, 1], colour, 3, first) for p in PTS]
    np.testing.assert_array_equal(s, want)
    assert len({tuple(r) for r in s}) == 3  # all three bands occur
    # Every call sets the item after the bands (cm[5], 1-based) to 1.1: by reference.
    tail = attrs(model(f"{BANDS}\nd = {call}; s[1] = cm[5]; s[2] = cm[10];", "pr[4], cm[10]"))
    assert np.all(tail[:, 0] == 1.1) and np.all(tail[:, 1] == 5)


# -- Perlin noise ---------------------------------------------------------------------------
def noise3_ref(v: tuple[float, float, float]) -> float:
    """The reference's noise3, scalar, over the same tables."""
    def setup(c: float) -> tuple[int, int, float, float]:
        t = c + 4096.0
        b0 = int(t) & 255
        r0 = t - int(t)
        return b0, (b0 + 1) & 255, r0, r0 - 1.0
    bx0, bx1, rx0, rx1 = setup(v[0])
    by0, by1, ry0, ry1 = setup(v[1])
    bz0, bz1, rz0, rz1 = setup(v[2])
    i, j = PERM[bx0], PERM[bx1]
    b00, b10, b01, b11 = PERM[i + by0], PERM[j + by0], PERM[i + by1], PERM[j + by1]
    sc = lambda t: t * t * (3.0 - 2.0 * t)  # noqa: E731
    lerp = lambda t, a, b: a + t * (b - a)  # noqa: E731
    at = lambda q, rx, ry, rz: rx * GRAD3[q][0] + ry * GRAD3[q][1] + rz * GRAD3[q][2]  # noqa
    t, sy, sz = sc(rx0), sc(ry0), sc(rz0)
    c = lerp(sy, lerp(t, at(b00 + bz0, rx0, ry0, rz0), at(b10 + bz0, rx1, ry0, rz0)),
             lerp(t, at(b01 + bz0, rx0, ry1, rz0), at(b11 + bz0, rx1, ry1, rz0)))
    d = lerp(sy, lerp(t, at(b00 + bz1, rx0, ry0, rz1), at(b10 + bz1, rx1, ry0, rz1)),
             lerp(t, at(b01 + bz1, rx0, ry1, rz1), at(b11 + bz1, rx1, ry1, rz1)))
    return lerp(sz, c, d)


def turbulence_ref(p: np.ndarray, freq: float) -> float:
    t = 0.0
    while freq >= 1.0:
        t += abs(2 * noise3_ref(tuple(p * freq)) - 1.0) / freq
        freq /= 2
    return t


def test_noise3_vectorised_equals_the_scalar_definition():
    pts = RNG.uniform(-40, 40, (300, 3))
    np.testing.assert_array_equal(noise3(*pts.T), [noise3_ref(tuple(p)) for p in pts])
    assert np.all(noise3(*np.round(pts).T) == 0)  # zero on the lattice
    assert np.abs(noise3(*RNG.uniform(-50, 50, (20000, 3)).T)).max() <= math.sqrt(3)


def test_noisep_and_turbulence_through_models():
    np.testing.assert_array_equal(field(model("", result="hfA_NoiseP(x)")), noise3(*PTS.T))
    got = field(model("", result="hfA_Turbulence(x, 9)"))
    np.testing.assert_array_equal(got, [turbulence_ref(p, 9.0) for p in PTS])
    assert np.array_equal(got, turbulence(*PTS.T, 9.0))
    # A frequency that varies from point to point cannot be lowered: interpreted instead.
    text = model("", result="hfA_Turbulence(x, 1 + 4 * abs(x[1]))")
    shape = loads(text)
    assert not shape.lowered
    want = [turbulence_ref(p, 1 + 4 * abs(p[0])) for p in PTS]
    np.testing.assert_array_equal(shape.evaluate(PTS), want)


def _libc_rand() -> ctypes.CDLL | None:
    name = ctypes.util.find_library("c")
    if name is None or "libc.so.6" not in name:
        return None
    return ctypes.CDLL(name)


def test_tables_are_the_reference_init_with_glibc_seeded_1():
    libc = _libc_rand()
    if libc is None:
        pytest.skip("needs glibc")
    libc.srand(1)
    assert glibc_rand(1, 500) == [libc.rand() for _ in range(500)]
    libc.srand(1)  # the reference's init(), with srand(1) instead of the clock
    perm, g3 = list(range(256)), np.zeros((514, 3))
    for i in range(256):
        libc.rand(), libc.rand(), libc.rand()
        v = [((libc.rand() % 512) - 256) / 256 for _ in range(3)]
        s = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        g3[i] = [c / s for c in v]
    for i in range(255, 0, -1):
        j = libc.rand() % 256
        perm[i], perm[j] = perm[j], perm[i]
    for i in range(258):
        perm.append(perm[i])
        g3[256 + i] = g3[i]
    assert list(PERM) == perm and np.array_equal(GRAD3, g3)


# -- interpolation and tables ---------------------------------------------------------------
LERP = "p = [0.2, 0.4, 1]; q = [1, 0, 0.5]; "


@pytest.mark.parametrize("fn", ["hfA_Lerp", "hfA_Cerp"])
@pytest.mark.parametrize("f, t", [(-3, -1.0), (-1, 0.0), (0, 0.5), (0.5, 0.75), (1, 1.0),
                                  (2, 1.5)])
def test_lerp_endpoints_and_midpoints(fn, f, t):
    text = model(LERP + f"r = {fn}(s, p, q, {f}, -1, 1); s[3] = s[3] + 10 * r;", "p[3], q[3]")
    s = attrs(text, PTS[:1])[0]
    p, q = np.array([0.2, 0.4, 1]), np.array([1, 0, 0.5])
    want = p if t < 0 else q if t > 1 else (1 - t) * p + t * q  # Cerp too: linear, as the reference
    want[2] += 10 * t  # the return value is t, unclamped
    assert s == pytest.approx(want, abs=1e-12)


def test_cerp_is_noted_as_linear():
    warnings: list[str] = []
    parse(model(LERP + "r = hfA_Cerp(s, p, q, 0, -1, 1);", "p[3], q[3]"), "m.hf", warnings)
    assert len(warnings) == 1 and "linearly" in warnings[0] and warnings[0].startswith("m.hf:")


CMAP = "cm = [1,0,0, 0,1,0, 0,0,1]; en = [0, 1, 2];"


@pytest.mark.parametrize("t, hard, smooth", [
    (0.0, [1, 0, 0], [1, 0, 0]), (0.5, [1, 0, 0], [0.5, 0.5, 0]),
    (1.25, [0, 1, 0], [0, 0.75, 0.25]), (2.0, [0, 0, 1], [0, 0, 1]),
    (7.0, [0, 0, 1], [0, 0, 1]),
    (-1.0, [0, 0, 1], [0, 0, 1]),  # below the first entry: the last set (reference quirk)
])
def test_lookup_tables(t, hard, smooth):
    for fn, want in (("hfA_LookUpTable", hard), ("hfA_SmoothLookUpTable", smooth)):
        s = attrs(model(f"{CMAP} d = {fn}({t}, s, cm, en);", "cm[9], en[3]"), PTS[:1])[0]
        assert s == pytest.approx(want, abs=1e-12), fn


def spline_ref(knots: list[float], u: float) -> float:
    """hfA_Spline for one item per knot, from the C."""
    size = len(knots)
    if u < 0:
        return knots[0]
    if u > 1:
        return knots[-1]
    nspans = size - 3
    x = u * nspans
    span = int(x)
    if span >= nspans:
        span = nspans - 3
    x -= span
    k = knots[span:span + 4]
    c3 = -0.5 * k[0] + 1.5 * k[1] + -1.5 * k[2] + 0.5 * k[3]
    c2 = 1.0 * k[0] + -2.5 * k[1] + 2.0 * k[2] + -0.5 * k[3]
    c1 = -0.5 * k[0] + 0.0 * k[1] + 0.5 * k[2] + 0.0 * k[3]
    c0 = 0.0 * k[0] + 1.0 * k[1] + 0.0 * k[2] + 0.0 * k[3]
    return ((c3 * x + c2) * x + c1) * x + c0


KNOTS = [0.0, 1.0, 4.0, 2.0, 3.0, 7.0]


def test_spline_knots_ends_and_the_reference_value_at_the_top():
    text = model("k = [0, 1, 4, 2, 3, 7]; d = hfA_Spline(s, k, x[1], -1, 1);", "k[6]", sdim=1)
    xs = np.array([-2, -1, -1 / 3, 1 / 3, 0.999, 1, 1.5])
    s = attrs(text, np.column_stack([xs, xs * 0, xs * 0]))[:, 0]
    # Catmull-Rom passes through the inner knots; beyond the range, the end knots.
    assert s[:4] == pytest.approx([0, 1, 4, 2]) and s[6] == 7
    # At u = 1 exactly the reference evaluates span nspans - 3 at t = 3, far from knot 5:
    # knots 0, 1, 4, 2 give c = (-3.5, 4.5, 2, 1), ((-3.5 * 3 + 4.5) * 3 + 2) * 3 + 1 = -47.
    assert s[5] == spline_ref(KNOTS, 1.0) == -47.0
    u = RNG.uniform(-0.2, 1.2, 300)
    got = attrs(text, np.column_stack([2 * u - 1, u, u]))[:, 0]
    want = [spline_ref(KNOTS, (2 * v - 1 - -1) / 2) for v in u]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_spline_sets_of_three():
    # One span, t = 0.5: per item the cubic of knots (0,1,0,0), (0,0,1,0), (0,0,0,1),
    # c = (1.5, -2.5, 0, 1), (-1.5, 2, 0.5, 0), (0.5, -0.5, 0, 0).
    text = model("k = [0,0,0, 1,0,0, 0,1,0, 0,0,1]; d = hfA_Spline(s, k, 0.5, 0, 1);", "k[12]")
    assert attrs(text, PTS[:1])[0] == pytest.approx([0.5625, 0.5625, -0.0625], abs=1e-15)


# -- colour spaces --------------------------------------------------------------------------
def hsv(rgb: str) -> np.ndarray:
    text = model(f"c = [{rgb}]; d = hfA_RGBToHSV(c, s);", "c[3]")
    return attrs(text, PTS[:1])[0]


def rgb(h: float, s: float, v: float) -> np.ndarray:
    text = model(f"c = [0, 0, 0]; c[1] = {h}; c[2] = {s}; c[3] = {v}; d = hfA_HSVToRGB(c, s);",
                 "c[3]")
    return attrs(text, PTS[:1])[0]


@pytest.mark.parametrize("colour, want", [
    ("1, 0, 0", [0, 1, 1]), ("0, 1, 0", [120, 1, 1]), ("0, 0, 1", [240, 1, 1]),
    ("1, 1, 0", [60, 1, 1]), ("0.8, 0.5, 0.2", [30, 0.75, 0.8]),
    ("1, 0, 0.5", [-30, 1, 1]),  # Bourke's hue is not wrapped: (-60, 300]
    ("0.5, 0.5, 0.5", [0, 0, 0.5]), ("0, 0, 0", [0, 0, 0]),
])
def test_rgb_to_hsv_known_values(colour, want):
    assert hsv(colour) == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("h", [-30, 330, 690, -390, 3930, -3630])
def test_hsv_to_rgb_wraps_the_hue(h):
    assert rgb(h, 1, 1) == pytest.approx([1, 0, 0.5], abs=1e-9)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.tuples(*[st.floats(0, 1) for _ in range(3)]))
def test_rgb_hsv_round_trip(colour):
    text = model("c = [0, 0, 0]; h = [0, 0, 0];\n"
                 f"c[1] = {colour[0]!r}; c[2] = {colour[1]!r}; c[3] = {colour[2]!r};\n"
                 "d = hfA_RGBToHSV(c, h); d = hfA_HSVToRGB(h, s);", "c[3], h[3]")
    assert loads(text).evaluate_attributes(PTS[:1])[0] == pytest.approx(colour, abs=1e-12)


# -- union of attributes ----------------------------------------------------------------------
def union_ref(f1: float, f2: float, c1: list[float], c2: list[float], op: int,
              old: list[float]) -> list[float]:
    u = f1 + f2 + math.sqrt(f1 * f1 + f2 * f2)
    if not u > -1e-6:
        return old
    if f1 >= 0 > f2:
        return c1
    if f2 >= 0 > f1:
        return c2
    table = {0: c1, 1: c2, 2: [a + b for a, b in zip(c1, c2, strict=True)],
             3: [min(a, b) for a, b in zip(c1, c2, strict=True)],
             4: [max(a, b) for a, b in zip(c1, c2, strict=True)]}
    return table.get(op, old)


@pytest.mark.parametrize("op", [0, 1, 2, 3, 4, 4.9, 7])
def test_union_writes_by_region_and_operator(op):
    text = model("c1 = [1, 0.2, 0.5]; c2 = [0.25, 0.8, 0.5]; s = [9, 9, 9];\n"
                 f"u = hfA_Union(1 - x[1]^2, 1 - x[2]^2, s, c1, c2, {op});",
                 "c1[3], c2[3]", result="u")
    s = attrs(text)
    c1, c2 = [1, 0.2, 0.5], [0.25, 0.8, 0.5]
    f1, f2 = 1 - PTS[:, 0] ** 2, 1 - PTS[:, 1] ** 2
    want = [union_ref(a, b, c1, c2, int(op), [9, 9, 9]) for a, b in zip(f1, f2, strict=True)]
    np.testing.assert_array_equal(s, want)
    np.testing.assert_array_equal(field(text), f1 + f2 + np.sqrt(f1 * f1 + f2 * f2))


def test_union_into_one_of_its_inputs():
    text = model("c1 = [1, 0, 0]; s = [0, 0, 1];\n"
                 "u = hfA_Union(1 - x[1]^2, -1, s, c1, s, 0);", "c1[3]")
    s = attrs(text, np.array([[0.0, 0.0, 0.0]]))
    assert list(s[0]) == [1, 0, 0]


# -- parsing, sizes, shapes -----------------------------------------------------------------
def _call(name: str) -> str:
    args = ["q" if k == "A" else "0.5" for k in LIBRARY[name]]
    return f"d = {name}({', '.join(args)});"


@pytest.mark.parametrize("name", sorted(ATTRIBUTES))
def test_parser_notes_only_quirks(name):
    warnings: list[str] = []
    parse(model(f"q = [1, 2, 3, 4];\n{_call(name)}", "q[4]"), "m.hf", warnings)
    assert not any("not modelled" in w for w in warnings)
    assert len(warnings) == (name in QUIRK_NOTES)


@pytest.mark.parametrize("body, arrays, sdim", [
    ("d = hfA_SetColor(1, s, 1, 0, 0);", "", 2),
    ("k = [0, 1, 2]; d = hfA_Spline(s, k, 0.5, 0, 1);", "k[3]", 1),
    ("c = [1, 0]; d = hfA_Lerp(s, c, c, 0.5, 0, 1);", "c[2]", 3),
    ("c = [1, 0, 0]; e = [0, 1]; d = hfA_LookUpTable(0.5, s, c, e);", "c[3], e[2]", 3),
])
def test_arrays_too_short_for_what_the_reference_reads_are_load_errors(body, arrays, sdim):
    with pytest.raises(HyperFunError):
        loads(model(body, arrays, sdim))


def test_attributes_move_and_scale_with_the_shape():
    text = model("d = hfA_SetColor(x[1], s, hfA_NoiseG(x, 2, 1), x[2], 1);",
                 result="1 - x[1]^2 - x[2]^2 - x[3]^2")
    shape = loads(text)
    moved = shape.scale(2.0).translate(10.0, 0.0, -5.0)
    assert moved.bbox is not None and moved.bbox.lo[0] == pytest.approx(-10.0)
    np.testing.assert_allclose(moved.evaluate_attributes(PTS * 2 + [10, 0, -5]),
                               shape.evaluate_attributes(PTS), rtol=0, atol=1e-12)
    assert moved.has_colour


def test_errors_give_nan_attributes():
    text = model("d = hfA_SetColor(1, s, 1 / x[1], 0, 0);")
    pts = np.array([[0.0, 0, 0], [0.5, 0, 0]])
    s = loads(text).evaluate_attributes(pts)
    assert np.all(np.isnan(s[0])) and list(s[1]) == [2, 0, 0]


def test_has_colour_needs_three_items_of_s_and_a_write():
    assert not loads("m(x[3], a[1], s[3]) { m = 1; }").has_colour
    assert not loads("m(x[3], a[1], s[2]) { s[1] = 1; m = 1; }").has_colour
    assert loads("m(x[3], a[1], s[3]) { s = [0, 0, 0]; m = 1; }").has_colour


def test_public_colour_sphere_attributes():
    path = require_shared("models", "hyperfun", "hf_objects_colorsphere.hf")
    shape = load(path, a=[0, 0, 0, 5])
    pts = np.array([[-2.0, 0, 0], [2.0, 0, 0], [2.0, 0, 6.0]])
    s = shape.evaluate_attributes(pts)
    # Left half red; right half the colour passed in s (zeros here); outside red.
    assert s.tolist() == [[1, 0, 0], [0, 0, 0], [1, 0, 0]]
    assert shape.evaluate_colour(pts).tolist() == s.tolist()


@pytest.mark.parametrize("noise", ["hfA_NoiseP(x)", "hfA_Turbulence(x, 6)"])
def test_noise_interval_bounds_hold_the_samples(noise):
    """Noise in the geometry: interval pruning (slicing, tight boxes) stays sound."""
    from frep.eval_interval import evaluate_interval

    shape = loads(model("", result=f"1 - x[1]^2 - x[2]^2 + 0.5 * {noise}"))
    lo = RNG.uniform(-3, 2, (100, 3))
    size = RNG.uniform(0, 1, (100, 3))
    blo, bhi = evaluate_interval(shape.tape, lo[:, 0], lo[:, 0] + size[:, 0], lo[:, 1],
                                 lo[:, 1] + size[:, 1], lo[:, 2], lo[:, 2] + size[:, 2])
    assert np.all(np.isfinite(blo)) and np.all(np.isfinite(bhi))
    for k in range(100):
        pts = lo[k] + RNG.uniform(0, 1, (50, 3)) * size[k]
        vals = shape.evaluate(pts)
        assert np.all(vals >= blo[k]) and np.all(vals <= bhi[k])
