"""Cauchy convolution primitives of the HyperFun library against numerical integration."""

from __future__ import annotations

import numpy as np
import pytest

from frep import hyperfun

RNG = np.random.default_rng(42)
PTS = RNG.uniform(-2, 4, size=(60, 3))

TRIANGLE = """
my_model(x[3], a[1]) {
  array v[9], w[1];
  v = [0, 0, 0,  4, 0, 0,  1, 3, 0];
  w = [1.5];
  my_model = hfConvTriangle(x, v, w, 0);
}
"""

ARC = """
my_model(x[3], a[1]) {
  array c[3], r[1], th[1], ax[3], an[1], w[1];
  c = [0, 0, 0]; r = [3]; th = [THETA]; ax = [0, 0, 1]; an = [0]; w = [1.2];
  my_model = hfConvArc(x, c, r, th, ax, an, w, 0);
}
"""

LINER = """
my_model(x[3], a[1]) {
  array b[6], e[6];
  b = [0, 0, 0,  4, 0, 0]; e = [4, 0, 0,  4, 3, 0];
  my_model = hfConvLineR(x, b, e, 0.5);
}
"""


def _kernel(points: np.ndarray, p: np.ndarray, s: float) -> float:
    r2 = ((points - p) ** 2).sum(axis=1)
    return float((1.0 / (1.0 + s * s * r2) ** 2).mean())


def test_triangle_is_proportional_to_the_kernel_integral():
    a, b, c = np.array([0, 0, 0.0]), np.array([4, 0, 0.0]), np.array([1, 3, 0.0])
    n = 1200
    u, v = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)
    keep = u + v < 1
    samples = a + u[keep][:, None] * (b - a) + v[keep][:, None] * (c - a)
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a))
    pts = PTS[np.abs(PTS[:, 2]) > 1.0][:8]  # off the plane, where quadrature is accurate
    got = hyperfun.loads(TRIANGLE).evaluate(pts)
    ratios = [g / (_kernel(samples, p, 1.5) * area) for g, p in zip(got, pts)]
    # The closed form carries a constant normalisation: the same at every point.
    assert np.ptp(ratios) / np.mean(ratios) < 3e-3  # staircase quadrature error


@pytest.mark.parametrize("theta", [90.0, 250.0])
def test_arc_is_proportional_to_the_kernel_integral(theta):
    t = (np.arange(20000) + 0.5) / 20000 * np.radians(theta)
    samples = np.column_stack([3 * np.cos(t), 3 * np.sin(t), 0 * t])
    got = hyperfun.loads(ARC.replace("THETA", str(theta))).evaluate(PTS[:8])
    ratios = [g / (_kernel(samples, p, 1.2) * 3 * np.radians(theta))
              for g, p in zip(got, PTS[:8])]
    assert np.ptp(ratios) / np.mean(ratios) < 1e-5


def test_line_r_saturates_at_one():
    shape = hyperfun.loads(LINER)
    on_axis = shape.evaluate(np.array([[2.0, 0, 0], [2.0, 0.5, 0], [2.0, 1.0, 0]]))
    far = shape.evaluate(np.array([[20.0, 20, 20]]))
    threshold = -far[0]  # far away the sum vanishes and only -T remains
    assert threshold > 0
    assert np.all(on_axis <= 1 - threshold + 1e-12)
    assert on_axis[0] > on_axis[1] > on_axis[2] > far[0]  # nearer the skeleton, larger


@pytest.mark.parametrize("src", [TRIANGLE, ARC.replace("THETA", "250"), LINER])
def test_lowered_and_interpreted_agree(src):
    lowered = hyperfun.loads(src, strategy="lower").evaluate(PTS)
    interpreted = hyperfun.loads(src, strategy="interpret").evaluate(PTS)
    assert np.allclose(lowered, interpreted, rtol=1e-12, atol=1e-12)


MESH = """
my_model(x[3], a[1]) {
  array v[12], t[6], w[2];
  v = [0, 0, 0,  4, 0, 0,  1, 3, 0,  2, 2, 3];
  t = [1, 2, 3,  2, 3, 4];
  w = [1.5, 1.5];
  my_model = hfConvMesh(x, v, t, w, 0);
}
"""

TWO_TRIANGLES = """
my_model(x[3], a[1]) {
  array v[18], w[2];
  v = [0, 0, 0,  4, 0, 0,  1, 3, 0,  4, 0, 0,  1, 3, 0,  2, 2, 3];
  w = [1.5, 1.5];
  my_model = hfConvTriangle(x, v, w, 0);
}
"""


def test_mesh_equals_its_triangles():
    a = hyperfun.loads(MESH).evaluate(PTS)
    b = hyperfun.loads(TWO_TRIANGLES).evaluate(PTS)
    assert np.allclose(a, b, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("union", [True, False])
def test_fillets_follow_the_reference_cases(union):
    name = "hfDBlendUni" if union else "hfDBlendInt"
    src = f"my_model(x[3], a[1]) {{ my_model = {name}(x[1], x[2], 0.5); }}"
    shape = hyperfun.loads(src)
    rng = np.random.default_rng(3)
    p = np.column_stack([rng.uniform(-2, 2, 400), rng.uniform(-2, 2, 400), np.zeros(400)])
    got = shape.evaluate(p)
    f1, f2, r = p[:, 0], p[:, 1], 0.5
    far = np.abs(f1 - f2) > r
    expect_far = np.maximum(f1, f2) if union else np.minimum(f1, f2)
    assert np.allclose(got[far], expect_far[far])
    # In the band the fillet is the circle of radius r tangent to both lines.
    near = ~far
    sign = 1 if union else -1
    b = -2 * f1 - 2 * f2 - sign * 4 * r
    c = f1 ** 2 + f2 ** 2 + r ** 2 + sign * 2 * (f1 + f2) * r
    ds = b * b - 8 * c
    ok = near & (ds >= 0)
    root = (-b - sign * np.sqrt(np.where(ds >= 0, ds, 0))) / 4
    assert np.allclose(got[ok], root[ok])
    # Continuity across the band's edges: the blend meets max/min there.
    edge = np.array([[0.0, r, 0], [r, 0.0, 0]])
    assert np.allclose(shape.evaluate(edge), (r if union else 0.0), atol=1e-9)


@pytest.mark.parametrize("name", ["hfSpaceMapCubic", "hfSpaceMapExp"])
def test_space_maps_move_the_source_onto_the_target(name):
    src = f"""
    my_model(x[3], a[1]) {{
      array xt[3], src[3], tgt[3], b[3];
      xt[1] = x[1]; xt[2] = x[2]; xt[3] = x[3]; src = [0, 0, 0]; tgt = [1, 0.5, 0]; b = [2, 2, 2];
      m = {name}(xt, src, tgt, b);
      my_model = 1 - (xt[1]^2 + xt[2]^2 + xt[3]^2);
    }}"""
    shape = hyperfun.loads(src)
    # At the target the weight is 1, so the point is pulled back onto the source:
    # the unit ball's centre appears at the target.
    assert shape.evaluate(np.array([[1.0, 0.5, 0.0]]))[0] == pytest.approx(1.0)
    far = np.array([[9.0, 9.0, 9.0]])
    moved = 1 - 3 * 81.0
    weight_far = shape.evaluate(far)[0]
    if name == "hfSpaceMapCubic":
        assert weight_far == pytest.approx(moved)  # no influence beyond r = 1
    else:
        assert weight_far == pytest.approx(moved, rel=1e-9)
    lowered = shape.evaluate(PTS)
    interpreted = hyperfun.loads(src, strategy="interpret").evaluate(PTS)
    assert np.allclose(lowered, interpreted, rtol=1e-12, atol=1e-12)


def test_bezier_volume_of_constant_weights_is_the_clipped_constant():
    src = """
    my_model(x[3], a[1]) {
      array bb[6], w[8];
      bb = [-2, -2, -2, 2, 2, 2]; w = [1, 1, 1, 1, 1, 1, 1, 1];
      my_model = hfBezierVolume(x, 2, 2, 2, bb, w);
    }"""
    shape = hyperfun.loads(src)
    p = np.array([[0.0, 0, 0], [1, -1, 0.5], [3, 0, 0]])
    got = shape.evaluate(p)
    # The Bernstein basis sums to 1, so the volume is 1 clipped by the box by R0.
    slab = (2 - p) * (p + 2)
    cube = slab[:, 0] + slab[:, 1] - np.hypot(slab[:, 0], slab[:, 1])
    cube = cube + slab[:, 2] - np.hypot(cube, slab[:, 2])
    assert np.allclose(got, cube + 1 - np.hypot(cube, 1))
    assert got[0] > 0 and got[2] < 0


def test_bezier_volume_is_trilinear_for_degree_one():
    src = """
    my_model(x[3], a[1]) {
      array bb[6], w[8];
      bb = [0, 0, 0, 1, 1, 1]; w = [0, 1, 2, 3, 4, 5, 6, 7];
      my_model = hfBezierVolume(x, 2, 2, 2, bb, w);
    }"""
    shape = hyperfun.loads(src)
    rng = np.random.default_rng(5)
    p = rng.uniform(0.1, 0.9, size=(20, 3))
    got = shape.evaluate(p)
    u, v, t = p[:, 0], p[:, 2], p[:, 1]  # the reference pairs the 2nd degree with z
    w = np.arange(8.0).reshape(2, 2, 2)
    value = sum(w[i, j, k] * (u if i else 1 - u) * (v if j else 1 - v) * (t if k else 1 - t)
                for i in (0, 1) for j in (0, 1) for k in (0, 1))
    slab = (1 - p) * p
    cube = slab[:, 0] + slab[:, 1] - np.hypot(slab[:, 0], slab[:, 1])
    cube = cube + slab[:, 2] - np.hypot(cube, slab[:, 2])
    assert np.allclose(got, cube + value - np.hypot(cube, value))


from frep.hyperfun.sardf import int_sardf, uni_sardf  # noqa: E402
from tests.frep import sardf_scalar  # noqa: E402


@pytest.mark.parametrize(("vector", "scalar"), [(uni_sardf, sardf_scalar.uni),
                                                (int_sardf, sardf_scalar.inter)])
@pytest.mark.parametrize(("r", "alpha"), [(1.0, 0.3), (0.5, 0.0), (2.0, 0.6)])
def test_sardf_masks_follow_the_reference_control_flow(vector, scalar, r, alpha):
    rng = np.random.default_rng(11)
    x = np.concatenate([rng.uniform(-5, 5, 3000), [0.0, 1e-8, -2.0, 3.0]])
    y = np.concatenate([rng.uniform(-5, 5, 3000), [0.0, 2.0, -1e-9, 3.0]])
    got = vector(x, y, r, alpha)
    want = np.array([scalar(a, b, r, alpha) for a, b in zip(x, y)])
    both = np.isfinite(want)
    assert np.array_equal(np.isfinite(got), both)
    assert np.allclose(got[both], want[both], rtol=1e-12, atol=1e-12)


def test_sardf_is_max_and_min_where_the_fields_disagree_in_sign():
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-5, 5, 2000), rng.uniform(-5, 5, 2000)
    far = x * y < 0
    assert np.allclose(uni_sardf(x, y, 0.5, 0.2)[far], np.maximum(x, y)[far])
    assert np.allclose(int_sardf(x, y, 0.5, 0.2)[far], np.minimum(x, y)[far])


@pytest.mark.parametrize("name", ["hfDUni", "hfDInt", "hfDSub"])
def test_sardf_from_hyperfun_source(name):
    src = f"my_model(x[3], a[1]) {{ my_model = {name}(x[1], x[2], 1, 0.3); }}"
    lowered = hyperfun.loads(src).evaluate(PTS)
    interpreted = hyperfun.loads(src, strategy="interpret").evaluate(PTS)
    assert np.allclose(lowered, interpreted, rtol=1e-13, atol=1e-13)
    fn = uni_sardf if name == "hfDUni" else int_sardf
    second = -PTS[:, 1] if name == "hfDSub" else PTS[:, 1]
    assert np.allclose(lowered, fn(PTS[:, 0], second, 1.0, 0.3), rtol=1e-13, atol=1e-13)


def test_dellipsoid_is_the_distance_outside_a_sphere_and_an_ellipsoid():
    src = """
    my_model(x[3], a[1]) {
      array c[3];
      c = [1, 2, 3];
      my_model = hfDEllipsoid(x, c, A, B, C);
    }"""
    sphere = hyperfun.loads(src.replace("A, B, C", "2, 2, 2"))
    rng = np.random.default_rng(9)
    p = rng.uniform(-8, 8, size=(300, 3))
    r = np.linalg.norm(p - (1, 2, 3), axis=1)
    out = r > 2.01
    # Outside, Newton converges to the closest point: the distance to the sphere.
    assert np.allclose(sphere.evaluate(p)[out], 2 - r[out], atol=1e-6)
    ell = hyperfun.loads(src.replace("A, B, C", "4, 2, 1"))
    f = ell.evaluate(p)
    inside = ((p - (1, 2, 3)) / (4, 2, 1)) ** 2
    assert np.array_equal(f[inside.sum(axis=1) < 0.99] >= 0, np.ones((inside.sum(1) < 0.99).sum(), bool))
    assert np.all(f[inside.sum(axis=1) > 1.01] < 0)
    # The distance outside never exceeds the distance to the bounding sphere's centre.
    assert np.all(-f[inside.sum(axis=1) > 1.01] <= r[inside.sum(axis=1) > 1.01])
    interpreted = hyperfun.loads(src.replace("A, B, C", "4, 2, 1"), strategy="interpret")
    assert np.allclose(interpreted.evaluate(p), f, rtol=1e-13, atol=1e-13)


TOOLBOX = {
    "hfA_Clamp(x[1], -1, 2)": lambda x, y: np.where(x < -1, -1, np.where(x > 2, 2, x)),
    # The reference reads the bounds the other way round: 1 for 2 >= x >= -1 needs (x, 2, -1).
    "hfA_Pulse(x[1], 2, -1)": lambda x, y: ((x >= -1) & (x <= 2)).astype(float),
    "hfA_Step(x[1], 0.5)": lambda x, y: (x >= 0.5).astype(float),
    "hfA_SmoothStep(x[1], -1, 3)": lambda x, y: np.where(
        x > 3, 1.0, np.where(x < -1, 0.0, ((x + 1) / 4) ** 2 * (3 - 2 * (x + 1) / 4))),
    "hfA_Modulo(x[1], 1.5)": lambda x, y: np.mod(x, 1.5),
    "hfA_Floor(x[1])": lambda x, y: np.trunc(x),
}


@pytest.mark.parametrize("call", sorted(TOOLBOX))
def test_value_returning_attribute_toolbox(call):
    shape = hyperfun.loads(f"my_model(x[3], a[1]) {{ my_model = {call}; }}")
    assert not shape.warnings
    got = shape.evaluate(PTS)
    assert np.allclose(got, TOOLBOX[call](PTS[:, 0], PTS[:, 1]), atol=1e-12)
    interpreted = hyperfun.loads(f"my_model(x[3], a[1]) {{ my_model = {call}; }}",
                                 strategy="interpret").evaluate(PTS)
    assert np.allclose(interpreted, got, atol=1e-12)
