"""Model renders: image sizes, silhouettes and hit depths against analytic solids."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import frep
from frep import X, Y, Z
from slicer.cli import main as cli
from slicer.cli import render as render_cli
from slicer.preview.raymarch import first_hits, tight_box
from slicer.preview.render import BACKGROUND_RGB, render_shape

BOX10 = frep.Box.of((-10.5,) * 3, (10.5,) * 3)
R2 = X * X + Y * Y + Z * Z


def _fields() -> dict[str, frep.Shape]:
    """A ball of radius 10 as a distance and as fields no sphere tracer could step on."""
    return {
        "distance": frep.sphere(10.0),
        "steep": frep.Shape(1e4 * (100 - R2), BOX10),  # Lipschitz constant ~2e5
        "cubed": frep.Shape((100 - R2) * (100 - R2) * (100 - R2), BOX10),  # flat at the surface
        "r-function": frep.Shape(100 - R2, BOX10) & frep.half_space((0, 0, -1), 20.0),
    }


@pytest.mark.parametrize("field", list(_fields()))
@pytest.mark.parametrize("view", ["iso", "front", "top"])
def test_sphere_silhouette_matches_the_analytic_disc(field, view):
    shape = _fields()[field]
    r = render_shape(shape, 96, 72, view, plate=False, shadows=False, supersample=1)
    assert r.image.size == (96, 72) and r.image.mode == "RGBA"
    cam = r.camera
    # Placed as the slicer places it: centred on the bed, standing on z = 0.
    centre = cam.project(np.array([[125.0, 105.0, 10.0]]))[0]
    rad = 10.0 / cam.pixel
    cols, rows = np.meshgrid(np.arange(96) + 0.5, np.arange(72) + 0.5)
    dist = np.hypot(cols - centre[0], rows - centre[1])
    hit = r.coverage > 0.5
    assert np.all(hit[dist < rad - 0.75]) and not np.any(hit[dist > rad + 0.75])
    alpha = np.asarray(r.image)[..., 3]
    assert np.array_equal(alpha > 0, hit)  # transparent exactly where nothing was hit


@pytest.mark.parametrize("field", list(_fields()))
def test_hit_depths_on_the_sphere(field):
    """Rays straight down meet the ball at z = sqrt(100 - x^2 - y^2)."""
    shape = _fields()[field]
    rng = np.random.default_rng(3)
    xy = rng.uniform(-11, 11, (2000, 2))
    origins = np.column_stack([xy, np.full(len(xy), 50.0)])
    hit, t = first_hits(shape, origins, np.array([0.0, 0.0, -1.0]), BOX10, 0.2)
    rho2 = (xy ** 2).sum(axis=1)
    expected = rho2 < 100
    sure = np.abs(rho2 - 100) > 0.5  # a grazing ray may catch or miss the rim by a hair
    assert np.array_equal(hit[sure], expected[sure])
    z = 50.0 - t[hit & expected]
    assert z == pytest.approx(np.sqrt(100 - rho2[hit & expected]), abs=1e-3)


def test_csg_of_r_functions_hits_only_the_cube_top():
    """A 20 mm cube minus a ball of radius 13: from above, the top face or nothing."""
    shape = frep.box((20.0, 20.0, 20.0)) - frep.sphere(13.0)
    g = np.linspace(-9.9, 9.9, 67)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    origins = np.column_stack([x, y, np.full(x.size, 40.0)])
    hit, t = first_hits(shape, origins, np.array([0.0, 0.0, -1.0]), tight_box(shape), 0.1)
    rho2 = x * x + y * y
    sure = np.abs(rho2 - 69) > 0.5
    assert np.array_equal(hit[sure], rho2[sure] > 69)
    assert 40.0 - t[hit] == pytest.approx(10.0, abs=1e-3)


def test_a_plate_thinner_than_a_ray_step_is_found():
    """A 0.3 mm sheet in a 40 mm box: intervals cannot prove it away, samples catch it."""
    sheet = frep.box((30.0, 30.0, 0.3), (0, 0, 5.0)).bounded(((-20,) * 3, (20,) * 3))
    origins = np.array([[0.0, 0.0, 30.0], [3.0, -7.0, 30.0], [25.0, 0.0, 30.0]])
    hit, t = first_hits(sheet, origins, np.array([0.0, 0.0, -1.0]), sheet.bbox, 0.5)
    assert hit.tolist() == [True, True, False]
    assert 30.0 - t[:2] == pytest.approx(5.15, abs=1e-3)


def test_plate_under_the_model_and_opaque_image():
    r = render_shape(frep.sphere(10.0), 120, view="iso", supersample=1)
    px = np.asarray(r.image)
    assert px.shape == (120, 120, 4) and np.all(px[..., 3] == 255)
    # Straight below the ball on the image (towards the viewer on the plate): plate, not sky.
    bottom = r.camera.project(np.array([[125.0 + 12, 105.0 - 12, 0.0]]))[0].astype(int)
    colour = px[bottom[1], bottom[0], :3] / 255
    assert not np.allclose(colour, BACKGROUND_RGB, atol=0.02)
    assert r.coverage.sum() > 0


def _main(argv: list[str]) -> int:
    parser_extra = [render_cli.add_commands]
    original = cli._extra_commands
    cli._extra_commands = lambda: parser_extra  # type: ignore[assignment]
    try:
        return cli.main(argv)
    finally:
        cli._extra_commands = original  # type: ignore[assignment]


@pytest.mark.parametrize(("size", "expected"), [("64", (64, 64)), ("80x48", (80, 48))])
def test_render_cli_writes_a_png_of_the_size_asked(tmp_path, size, expected):
    out = tmp_path / "ball.png"
    assert _main(["render", "gallery:sphere", "-o", str(out), "--size", size, "--view", "top",
                  "--supersample", "1"]) == 0
    with Image.open(out) as img:
        assert img.format == "PNG" and img.size == expected
    assert [p.name for p in tmp_path.iterdir()] == ["ball.png"]


@pytest.mark.parametrize(("args", "message"), [
    (["gallery:nope", "-o", "x.png"], "unknown gallery model"),
    (["gallery:sphere", "-o", "x.jpg"], "must be a .png"),
    (["gallery:sphere", "-o", "x.png", "--size", "0"], "--size 0"),
    (["gallery:sphere", "-o", "x.png", "--size", "axb"], "--size axb"),
    (["gallery:sphere", "-o", "x.png", "--set", "nonsense=1"], "nonsense"),
])
def test_render_cli_errors_are_one_line(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    assert _main(["render", *args]) == 1
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


TWO_TONE = """Ball(x[3], a[1], s[3]) {
array c[3];
c = [0, 0, 0]; s = [0, 0, 1];
d = hfA_SetColor(x[3], s, 0, 1, 0);   -- green on the upper half, blue below
Ball = hfSphere(x, c, 10);
}
"""


@pytest.mark.parametrize("colour", [True, False])
def test_hyperfun_colours_paint_the_surface(colour):
    from frep.hyperfun import loads

    shape = loads(TWO_TONE, bbox=((-11,) * 3, (11,) * 3))
    r = render_shape(shape, 80, 80, "front", plate=False, shadows=False, supersample=1,
                     colour=colour)
    assert r.coloured is colour
    px = np.asarray(r.image)[..., :3].astype(float)
    centre_row = r.camera.project(np.array([[125.0, 105.0, 10.0]]))[0][1]
    rows = np.arange(80)[:, None] + 0.5 + np.zeros((1, 80))
    full = r.coverage == 1
    upper, lower = full & (rows < centre_row - 2), full & (rows > centre_row + 2)
    assert upper.sum() > 300 and lower.sum() > 300
    red, green, blue = (px[..., k] for k in range(3))
    if colour:  # s[1..3] as RGB: green above the equator, blue below
        assert np.all(green[upper] > red[upper]) and np.all(green[upper] > blue[upper])
        assert np.all(blue[lower] > red[lower]) and np.all(blue[lower] > green[lower])
    else:  # the plain filament orange
        assert np.all(red[full] > green[full]) and np.all(green[full] > blue[full])


def test_render_cli_says_when_it_uses_the_models_colours(tmp_path, capsys):
    model = tmp_path / "ball.hf"
    model.write_text(TWO_TONE)
    out = tmp_path / "ball.png"
    assert _main(["render", str(model), "-o", str(out), "--size", "48", "--supersample", "1",
                  "--bbox=-11,-11,-11,11,11,11"]) == 0
    assert "the model's colours" in capsys.readouterr().out
    assert _main(["render", str(model), "-o", str(out), "--size", "48", "--supersample", "1",
                  "--bbox=-11,-11,-11,11,11,11", "--no-colour"]) == 0
    assert "colours" not in capsys.readouterr().out


def test_the_caption_measures_the_solid_not_its_box():
    from frep import sphere
    from slicer.preview.render import solid_extent

    ball = sphere(8.0).bounded(((-9.4, -9.4, -9.4), (9.4, 9.4, 9.4)))  # a loose box
    extent, _ = solid_extent(ball)
    assert extent.size == pytest.approx((16.0, 16.0, 16.0), abs=0.01)


def test_rendering_an_empty_model_is_the_same_error_as_slicing_it():
    from frep import sphere
    from slicer.errors import SlicingError
    from slicer.preview.render import render_shape

    nothing = sphere(1.0, (100, 100, 100)).bounded(((-5, -5, -5), (5, 5, 5)))
    with pytest.raises(SlicingError, match="the model is empty"):
        render_shape(nothing, 64)
