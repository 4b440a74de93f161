"""Travel: retraction length and speed, z-hop, combing inside the part."""

from __future__ import annotations

import pytest
from shapely.geometry import LineString

import frep
from slicer.gcode.read import read_moves
from tests.helpers.slicing import slice_with


def _retractions(moves):
    return [m for m in moves if m.de < 0 and (m.x, m.y) == (m.x0, m.y0)]


@pytest.mark.parametrize(("length", "speed"), [(0.8, 35.0), (2.5, 60.0)])
def test_retraction_length_and_speed(length, speed):
    two = frep.sphere(4).translate(-6, 0, 0) | frep.sphere(4).translate(6, 0, 0)
    _, result = slice_with(two, f"retraction.length={length}", f"retraction.speed={speed}")
    layers = result.gcode.text().split("M73 P100")[0]  # without the end block's own
    r = _retractions(read_moves(layers))
    assert r and all(m.de == pytest.approx(-length) and m.f == pytest.approx(speed * 60)
                     for m in r)


def test_z_hop_lifts_retracted_travel():
    two = frep.sphere(3).translate(-5, 0, 0) | frep.sphere(3).translate(5, 0, 0)
    prof, result = slice_with(two, "z_hop=0.4")
    text = result.gcode.text().split(";LAYER:10\n")[1].split(";LAYER:11")[0]
    z = (10 + 1) * prof.print.layer_height
    lifts = [ln.split()[1] for ln in text.splitlines() if ln.startswith("G1 Z")]
    # Retracted travel (to the layer and between the balls) is lifted; printing is not.
    assert lifts[:2] == [f"Z{z + 0.2:.3f}", f"Z{z + 0.4:.3f}"] and f"Z{z:.3f}" in lifts
    assert lifts.count(f"Z{z + 0.4:.3f}") >= 2


def _ring_model():
    # A plate with a large hole: infill on both sides makes travels across the hole.
    return frep.box((30, 30, 1.2)) - frep.cylinder(9, 10)


def test_combing_keeps_travel_inside_and_saves_retractions():
    counts = {}
    for comb in (True, False):
        prof, result = slice_with(_ring_model(), f"combing={str(comb).lower()}",
                                  "infill_pattern=rectilinear")
        counts[comb] = result.gcode.stats.retractions
        if comb:
            moves = read_moves(result.gcode.text())
            regions = {p.index: p.islands[0].outline.buffer(prof.print.extrusion_width / 2 + 0.01)
                       for p in result.toolpaths.layers}
            retracted = False
            for m in moves:
                if m.de < 0:
                    retracted = True
                elif m.de > 0:
                    retracted = False
                elif m.layer >= 0 and (m.x, m.y) != (m.x0, m.y0) and not retracted:
                    seg = LineString([(m.x0, m.y0), (m.x, m.y)])
                    assert regions[m.layer].covers(seg)
    assert counts[True] < counts[False]
