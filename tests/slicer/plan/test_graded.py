"""Adaptive layers and graded infill through the pipeline: skins, E per height, densities."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import frep
from slicer.gcode.read import read_moves
from slicer.plan.flow import bead_spacing
from slicer.plan.solid import solid_counts
from slicer.settings.base import ProfileError
from slicer.settings.fdm import apply_overrides, load_profile
from tests.helpers.gcode import assert_flow
from tests.helpers.slicing import bed_centre, slice_with

ADAPTIVE = ["adaptive_layers=true", "layer_height_min=0.07", "layer_height_max=0.3",
            "cusp_height=0.02", "resolution=0.1", "perimeters=1", "top_layers=5"]


@pytest.fixture(scope="module")
def ball():
    return slice_with(frep.sphere(4.0), *ADAPTIVE)


def test_gcode_e_and_height_follow_each_layer(ball):
    prof, result = ball
    moves = read_moves(result.gcode.text())
    tops = {p.index: p.z for p in result.toolpaths.layers}
    heights = {p.index: p.height for p in result.toolpaths.layers}
    assert len(set(np.round(list(heights.values()), 3))) > 5
    for m in moves:
        if m.de > 0 and m.length > 0.05 and m.layer >= 0:
            assert m.height == pytest.approx(heights[m.layer], abs=1e-3)
            assert m.z == pytest.approx(tops[m.layer], abs=1e-3)
    assert "Internal infill" in assert_flow(moves, prof)
    for i in range(1, len(tops)):
        assert tops[i] - tops[i - 1] == pytest.approx(heights[i], abs=1e-6)


def test_the_top_skin_is_a_thickness(ball):
    """Along the ball's axis, where the top surface is level, no sparse infill lies within
    a skin's thickness (top_layers x layer_height) of the top, however thin the layers
    there (layers too small for a solid line give their slivers to sparse infill)."""
    prof, result = ball
    top = result.toolpaths.layers[-1].z
    axis = shapely.Point(bed_centre(prof)).buffer(1.0)
    thick = prof.print.top_layers * prof.print.layer_height

    def sparse_on_axis(plan) -> bool:
        return any(path.feature.name == "INTERNAL_INFILL" and len(path.points) > 1
                   and shapely.LineString(path.points).intersects(axis)
                   for isl in plan.islands for path in isl.paths)

    wide = [p for p in result.toolpaths.layers
            if sum(isl.outline.area for isl in p.islands) > np.pi * 1.5 ** 2]
    skin = [p for p in wide if p.z > top - thick + 1e-6]
    assert len(skin) > prof.print.top_layers  # thin layers: more than top_layers of them
    assert not any(sparse_on_axis(p) for p in skin)
    assert any(sparse_on_axis(p) for p in wide if p.z < top - thick - 0.3)


def test_solid_counts_reach_the_thickness():
    heights = [0.2, 0.05, 0.05, 0.1, 0.3, 0.3, 0.3, 0.1, 0.05, 0.05]
    tops = list(np.cumsum(heights))
    up, down = solid_counts(tops, heights, 4, 0.6, 0.3)
    assert up == 2  # layers 5 and 6 start within 0.6 mm above layer 4's top
    assert down == 4  # layers 0..3 end within 0.3 mm below layer 4's bottom (z 0.4)
    assert solid_counts(tops, heights, 9, 0.6, 0.3)[0] == 1  # past the top: solid


@pytest.fixture(scope="module")
def graded_box():
    return slice_with(frep.box((40, 40, 3)), 'infill_density="surface:0.1,0.5,10"',
                      "infill_pattern=rectilinear", "perimeters=1", "top_layers=2",
                      "bottom_layers=2", "resolution=0.1")


def _measured(result, prof, lo: float, hi: float, half: float = 20.0) -> float:
    """Sparse infill density between depths ``lo`` and ``hi`` below the sides of a box
    ``2 half`` wide, from the G-code's infill lines of the middle layers (length times
    bead spacing per area)."""
    cx, cy = bed_centre(prof)
    outer = shapely.box(cx - half + lo, cy - half + lo, cx + half - lo, cy + half - lo)
    ring = outer.difference(shapely.box(cx - half + hi, cy - half + hi, cx + half - hi,
                                        cy + half - hi))
    moves = [m for m in read_moves(result.gcode.text()) if m.feature == "Internal infill"
             and m.de > 0]
    layers = sorted({m.layer for m in moves})
    total = 0.0
    for m in moves:
        total += shapely.LineString([(m.x0, m.y0), (m.x, m.y)]).intersection(ring).length
    h = prof.print.layer_height
    return total * bead_spacing(prof.print.extrusion_width, h) / (ring.area * len(layers))


@pytest.mark.parametrize(("lo", "hi"), [(1.5, 3.5), (4.0, 6.0), (12.0, 16.0)])
def test_graded_density_matches_the_field(graded_box, lo, hi):
    prof, result = graded_box
    depth = np.linspace(lo, hi, 201)
    side = 40 - 2 * depth  # the ring's length at each depth weighs it
    want = np.average(0.5 - 0.4 * np.clip(depth / 10, 0, 1), weights=side)
    assert _measured(result, prof, lo, hi) == pytest.approx(want, abs=0.05)


def test_a_python_function_grades_the_infill():
    def field(x, y, z):
        return np.where(x < 0, 0.1, 0.4)

    prof = apply_overrides(load_profile("prusa-mk3s"), ["skirt_loops=0", "thumbnails=''"])
    from dataclasses import replace

    from slicer.pipeline import slice_model
    prof = replace(prof, print=replace(prof.print, infill_density=field, perimeters=1,
                                       top_layers=1, bottom_layers=1, resolution=0.1))
    result = slice_model(frep.box((30, 30, 1.2)), prof)
    cx, _ = bed_centre(prof)
    moves = [m for m in read_moves(result.gcode.text()) if m.feature == "Internal infill"]
    left = sum(m.length for m in moves if max(m.x, m.x0) < cx - 0.5)
    right = sum(m.length for m in moves if min(m.x, m.x0) > cx + 0.5)
    assert right / left == pytest.approx(4.0, rel=0.15)


def test_a_field_outside_0_to_1_is_refused():
    from dataclasses import replace

    from slicer.errors import SlicingError
    from slicer.pipeline import slice_model
    prof = load_profile("prusa-mk3s")
    prof = replace(prof, print=replace(prof.print, infill_density=lambda x, y, z: x * 0 + 1.5))
    with pytest.raises(SlicingError, match=r"\[print\] infill_density: .* gives 1\.5"):
        slice_model(frep.box((10, 10, 3)), prof)


@pytest.mark.parametrize(("sets", "message"), [
    (["layer_height_min=0.3", "layer_height_max=0.2"],
     "--set [print] layer_height_min: must not exceed layer_height_max"),
    (["cusp_height=0"], "--set [print] cusp_height: must be at least 0.001"),
    (["cusp_height=-1"], "--set [print] cusp_height: must be at least 0.001"),
    (["adaptive_layers=true", "layer_height_max=0.35"],
     "--set [print] layer_height_max: must be at most 0.75 x the nozzle diameter"),
    (['infill_density="volume:0.1"'], "--set [print] infill_density: expected a number 0 to 1"),
    (['infill_density="surface:0.1,1.5,3"'], "--set [print] infill_density: D1 must be 0 to 1"),
    (['infill_density="surface:0.1,0.5"'], "--set [print] infill_density: expected surface:"),
])
def test_bad_adaptive_and_field_settings_name_the_key(sets, message):
    with pytest.raises(ProfileError) as err:
        apply_overrides(load_profile("prusa-mk3s"), sets)
    assert str(err.value).startswith(message)
    assert "\n" not in str(err.value)


def test_graded_gyroid_is_denser_near_the_surface():
    """The gyroid's period follows the field: its line length per area (inverse spacing)
    near the sides against deep inside is near the densities' ratio there."""
    prof, result = slice_with(frep.box((36, 36, 1.6)), 'infill_density="surface:0.1,0.5,8"',
                              "infill_pattern=gyroid", "perimeters=1", "top_layers=1",
                              "bottom_layers=1", "resolution=0.1")
    near = _measured(result, prof, 1.0, 3.0, 18.0)  # field 0.45 to 0.35 there
    deep = _measured(result, prof, 10.0, 18.0, 18.0)  # field 0.1
    assert near == pytest.approx(0.4, abs=0.07)
    assert near / deep == pytest.approx(0.4 / 0.1, rel=0.25)
    assert deep == pytest.approx(0.1, abs=0.05)


def test_streamed_adaptive_graded_gcode_equals_the_whole_program():
    from slicer.pipeline import slice_model, stream_program

    prof = apply_overrides(load_profile("prusa-mk3s"), ["thumbnails=''", *ADAPTIVE,
                                                        'infill_density="surface:0.1,0.4,2"'])
    shape = frep.sphere(3.0)
    whole = slice_model(shape, prof).gcode.text()
    streamed = "".join(stream_program(shape, prof))

    def no_m73(text):
        return [line for line in text.splitlines() if not line.startswith("M73")]

    assert no_m73(streamed) == no_m73(whole)
