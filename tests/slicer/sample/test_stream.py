"""Slicing as a stream: footprint, layers as they are sampled, plans and G-code per layer."""

from __future__ import annotations

import math

import pytest

import frep
from slicer.errors import SlicingError
from slicer.gcode import emit_gcode, stream_gcode
from slicer.gcode.read import read_moves
from slicer.pipeline import stream_program
from slicer.plan.planner import iter_plans, plan_layers
from slicer.sample.extent import footprint
from slicer.sample.layers import slice_layers, stream_layers
from slicer.settings.fdm import apply_overrides, load_profile

PITCH = 0.1
BED = (250.0, 210.0, 210.0)


@pytest.mark.parametrize(("shape", "expected"), [
    (frep.sphere(7.0, (5.0, -3.0, 1.0)), (-2.0, -10.0, 12.0, 4.0)),
    (frep.box((4.0, 9.0, 3.0), (1.0, 2.0, 0.0)), (-1.0, -2.5, 3.0, 6.5)),
    (frep.torus(8.0, 2.0), (-10.0, -10.0, 10.0, 10.0)),
    # A pin 0.6 mm wide sticking out of a block: the footprint reaches its tip.
    (frep.box((10.0, 10.0, 4.0)) | frep.box((0.6, 0.6, 1.0), (7.0, 0.0, 0.0)),
     (-5.0, -5.0, 7.3, 5.0)),
])
def test_footprint_is_the_solids_extent(shape, expected):
    assert footprint(shape, PITCH, 0.2) == pytest.approx(expected, abs=2e-3)


def _kw(**extra):
    return dict(layer_height=0.2, pitch=PITCH, bed=BED, **extra)


def test_streamed_layers_equal_the_sliced_ones():
    shape = frep.sphere(10.0) - frep.cylinder(4.0, 30.0)
    ref = slice_layers(shape, **_kw())
    stream = stream_layers(shape, **_kw())
    layers = list(stream.layers)
    # Height 2 sqrt(10^2 - 4^2) = 18.33 mm: 92 layers.
    assert stream.count == len(ref.layers) == len(layers) == 92
    dx = stream.placement.offset[0] - ref.placement.offset[0]
    dy = stream.placement.offset[1] - ref.placement.offset[1]
    assert math.hypot(dx, dy) < PITCH / 10
    for mine, theirs in zip(layers, ref.layers, strict=True):
        assert (mine.index, mine.z, mine.height) == (theirs.index, theirs.z, theirs.height)
        assert sum(p.area for p in mine.regions) == pytest.approx(
            sum(p.area for p in theirs.regions), rel=1e-9)
        b = [p.bounds for p in mine.regions]
        assert min(x[0] for x in b) >= stream.bounds[0] - 1e-3
        assert max(x[2] for x in b) <= stream.bounds[2] + 1e-3
    # The sphere sits centred on the bed.
    cx = (stream.bounds[0] + stream.bounds[2]) / 2
    assert cx == pytest.approx(BED[0] / 2, abs=1e-9)


def test_the_bed_is_checked_before_any_layer():
    off_the_bed = frep.sphere(5.0, (2.0, 50.0, 5.0))  # kept where it is, it reaches y < 0
    with pytest.raises(SlicingError, match="does not fit the bed"):
        stream_layers(off_the_bed, **_kw(keep_position=True))


class _Counting:
    """An iterator of layers that records how many have been read."""

    def __init__(self, layers):
        self._it = iter(layers)
        self.read = 0

    def __iter__(self):
        return self

    def __next__(self):
        layer = next(self._it)
        self.read += 1
        return layer


@pytest.mark.parametrize("top", [0, 1, 3])
def test_a_layer_is_planned_once_the_layers_its_skins_need_are_known(top):
    proc = apply_overrides(load_profile("prusa-mk3s"), [f"top_layers={top}"]).print
    stack = slice_layers(frep.sphere(5.0), **_kw())
    source = _Counting(stack.layers)
    for i, plan in enumerate(iter_plans(source, len(stack.layers), proc)):
        assert plan.index == i
        assert source.read == min(len(stack.layers), i + 1 + max(1, top))


@pytest.mark.parametrize("sets", [[], ["support_material=everywhere", "top_layers=2"]])
def test_streamed_gcode_equals_the_whole_program_but_for_m73(sets):
    profile = apply_overrides(load_profile("prusa-mk3s"), ["thumbnails=''", *sets])
    stack = slice_layers(frep.sphere(6.0) | frep.box((14, 3, 3), (0, 0, 4)), **_kw())
    whole = emit_gcode(plan_layers(stack, profile.print), profile, "m").text()
    streamed = "".join(stream_gcode(iter_plans(stack.layers, len(stack.layers), profile.print),
                                    len(stack.layers), profile, "m"))

    def no_m73(text):
        return [line for line in text.splitlines() if not line.startswith("M73")]

    assert no_m73(streamed) == no_m73(whole)
    pcts = [int(line.split("P")[1].split()[0]) for line in streamed.splitlines()
            if line.startswith("M73")]
    assert pcts == sorted(pcts) and pcts[0] == 0 and pcts[-1] == 100
    assert len(pcts) == len(stack.layers) + 1


def test_stream_program_prints_the_model_it_was_given():
    """Parsed back, the streamed sphere's outer wall lies at r - w/2 on every layer."""
    profile = apply_overrides(load_profile("prusa-mk3s"), ["overhangs=false"])
    r = 10.0
    moves = read_moves("".join(stream_program(frep.sphere(r), profile)))
    cx, cy = profile.machine.bed_x / 2, profile.machine.bed_y / 2
    w, h = profile.print.extrusion_width, profile.print.layer_height
    radii: dict[int, list[float]] = {}
    for m in moves:
        if m.feature == "External perimeter" and m.de > 0:
            radii.setdefault(m.layer, []).append(math.hypot(m.x - cx, m.y - cy))
    assert len(radii) >= 90
    for layer, rs in radii.items():
        z_mid = (layer + 0.5) * h - r
        expected = math.sqrt(r * r - z_mid * z_mid) - w / 2
        assert max(abs(v - expected) for v in rs) < 0.02, layer
