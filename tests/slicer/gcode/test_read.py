"""Reading G-code back: moves with their layer, feature, filament, feed and fan; arcs."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from slicer.gcode.read import Move, read_extrusions, read_moves


def _one_layer(moves: str) -> str:
    return ";LAYER_CHANGE\n;Z:0.2\n;HEIGHT:0.2\nG1 Z0.2 F600\nG1 X10 Y0\n" + moves


def _radii(layer, cx, cy):
    ends = layer.segments.reshape(-1, 2)
    return np.hypot(ends[:, 0] - cx, ends[:, 1] - cy)


@pytest.mark.parametrize(("move", "cw"), [("G2 X10 Y0 I-10 J0 E5", True),
                                           ("G3 X10 Y0 I-10 J0 E5", False)])
def test_full_circle_arcs_become_chords_on_the_circle(move, cw):
    (layer,) = read_extrusions(_one_layer(move))
    r = _radii(layer, 0.0, 0.0)
    assert r == pytest.approx(10.0, abs=1e-9)
    a, b = layer.segments[:, :2], layer.segments[:, 2:]
    lengths = np.hypot(*(b - a).T)
    assert lengths.sum() == pytest.approx(2 * math.pi * 10, rel=1e-3)
    # Chords stay within the tolerance of the arc: the sagitta of each is small.
    mids = (a + b) / 2
    assert np.hypot(*mids.T).min() >= 10.0 - 0.0101
    turn = a[0, 0] * b[0, 1] - a[0, 1] * b[0, 0]  # sign of the first step's rotation
    assert (turn < 0) == cw
    # E spread over the arc: one width for the whole move, from its full length.
    assert len(set(layer.widths)) == 1


@pytest.mark.parametrize(("move", "centre", "extreme"), [
    # from (10, 0) to (0, 10); ``extreme`` is a point the arc must pass near
    ("G2 X0 Y10 I-10 J0 E1", (0, 0), (0, -10)),   # clockwise: the long way round
    ("G3 X0 Y10 I-10 J0 E1", (0, 0), (7.071, 7.071)),  # counter-clockwise: the quarter
    ("G2 X0 Y10 R10 E1", (10, 10), (2.929, 2.929)),    # R > 0: the shorter arc
    ("G3 X0 Y10 R-10 E1", (10, 10), (20, 10)),         # R < 0: the longer arc
])
def test_partial_arcs_go_the_right_way(move, centre, extreme):
    (layer,) = read_extrusions(_one_layer(move))
    assert _radii(layer, *centre) == pytest.approx(10.0, abs=1e-9)
    ends = layer.segments.reshape(-1, 2)
    assert np.hypot(*(ends - extreme).T).min() < 0.5
    assert layer.segments[0, :2].tolist() == [10.0, 0.0]
    assert layer.segments[-1, 2:].tolist() == [0.0, 10.0]


def test_arc_travel_and_arcs_without_a_centre():
    text = _one_layer("G2 X-10 Y0 I-10 J0\nG1 X-10 Y5 E1\nG3 X0 Y5 E2\n")
    (layer,) = read_extrusions(text)
    arc = layer.travels[1:].reshape(-1, 2)  # after the travel to the arc's start
    assert np.hypot(*arc.T) == pytest.approx(10.0, abs=1e-9) and len(arc) > 20
    assert layer.segments[-1].tolist() == [-10.0, 5.0, 0.0, 5.0]  # no I/J/R: a straight line


@pytest.mark.parametrize(("move", "length", "sweep"), [
    ("G3 X0 Y10 I-10 J0", math.pi / 2 * 10, math.pi / 2),   # a quarter, counter-clockwise
    ("G2 X0 Y10 I-10 J0", 3 * math.pi / 2 * 10, -3 * math.pi / 2),  # the long way round
    ("G2 X10 Y0 I-10 J0", 2 * math.pi * 10, -2 * math.pi),  # back to the start: a circle
    ("G2 X0 Y10 R10", math.pi / 2 * 10, -math.pi / 2),  # R > 0: the shorter arc
    ("G3 X0 Y10 R-10", 3 * math.pi / 2 * 10, 3 * math.pi / 2),  # R < 0: the longer arc
    ("G3 X0 Y10", math.hypot(10, 10), 0.0),  # no centre: a straight line
    ("G1 X0 Y10", math.hypot(10, 10), 0.0),
])
def test_move_length_follows_the_arc(move, length, sweep):
    *_, m = read_moves(f"G0 X10 Y0\n{move}\n")
    assert (m.x0, m.y0) == (10.0, 0.0)
    assert m.length == pytest.approx(length, rel=1e-12)
    assert m.sweep == pytest.approx(sweep)
    pts = m.points()
    assert pts[0] == (m.x0, m.y0) and pts[-1] == (m.x, m.y)
    # The chords are a little shorter than the arc, within the sagitta tolerance.
    chords = sum(math.dist(a, b) for a, b in itertools.pairwise(pts))
    assert length * (1 - 1e-3) <= chords <= length + 1e-9


@pytest.mark.parametrize("mode", ["M82", "M83"])
def test_filament_fed_in_either_e_mode(mode):
    absolute = mode == "M82"

    def e(total: float, step: float) -> str:
        return f"E{total if absolute else step}"

    text = "\n".join([mode, "G92 E0", f"G1 X10 {e(1.0, 1.0)}", f"G1 {e(0.2, -0.8)} F2100",
                      "G0 X20", f"G1 {e(1.0, 0.8)}", f"G1 X30 {e(2.5, 1.5)}",
                      "G92 E0" if absolute else "", f"G1 X40 {e(0.5, 0.5)}"])
    moves = read_moves(text)
    assert [m.de for m in moves] == pytest.approx([1.0, -0.8, 0.0, 0.8, 1.5, 0.5])
    assert [m.e for m in moves] == pytest.approx([1.0, 0.2, 0.2, 1.0, 2.5, 0.5 if absolute
                                                 else 3.0])
    retract = moves[1]
    assert (retract.x0, retract.y0) == (retract.x, retract.y) and retract.length == 0
    assert [m.f for m in moves] == [0.0, 2100.0, 2100.0, 2100.0, 2100.0, 2100.0]


LAYERED = {
    # frepslice: both marks per layer, numbered
    "frepslice": ";LAYER_CHANGE\n;Z:0.2\n;LAYER:0\nG1 X1 E1\n;LAYER_CHANGE\n;LAYER:1\nG1 X2 E2\n",
    # PrusaSlicer: unnumbered marks
    "prusaslicer": ";LAYER_CHANGE\n;Z:0.2\nG1 X1 E1\n;LAYER_CHANGE\n;Z:0.4\nG1 X2 E2\n",
    # Cura: numbered marks only
    "cura": ";LAYER:0\nG1 X1 E1\n;LAYER:1\nG1 X2 E2\n",
}


@pytest.mark.parametrize("flavour", sorted(LAYERED))
def test_layers_of_every_slicer(flavour):
    text = "G28\nG1 Z5 F600\n" + LAYERED[flavour]
    assert [m.layer for m in read_moves(text)] == [-1, 0, 1]
    assert len(read_extrusions(text)) == 2


def test_numbered_layers_keep_their_numbers():
    text = ";LAYER:0\nG1 X1 E1\n;LAYER:5\nG1 X2 E2\n;LAYER_CHANGE\nG1 X3 E3\n"
    moves = read_moves(text)
    assert [m.layer for m in moves] == [0, 5, 6]
    assert [m.mark for m in moves] == [1, 2, 3]


def test_annotations_follow_the_moves():
    text = "\n".join([";TYPE:External perimeter", ";WIDTH:0.45", ";HEIGHT:0.2", "G1 X1 E0.1",
                      ";WIDTH:0.62", "G1 X2 E0.2", ";TYPE:Gap fill", ";HEIGHT:0.3",
                      "G1 X3 E0.3"])
    first = read_moves("G1 X1 E1")[0]
    assert (first.feature, first.width, first.height) == (None, None, None)
    got = [(m.feature, m.width, m.height) for m in read_moves(text)]
    assert got == [("External perimeter", 0.45, 0.2), ("External perimeter", 0.62, 0.2),
                   ("Gap fill", 0.62, 0.3)]


@pytest.mark.parametrize(("command", "fan"), [
    ("M106 S255", 1.0), ("M106 S128", 128 / 255), ("M106", 1.0), ("M107", 0.0),
    ("M106 P0 S0.50", 0.5),  # RepRapFirmware writes fractions
    ("M106 P0 S1.00", 1.0), ("M106 S1", 1 / 255),  # Marlin's S is 0-255
    ("M106 P1 S255", 0.25),  # another fan: the part fan keeps its speed
])
def test_fan(command, fan):
    (_, m) = read_moves(f"M106 S0.25\nG1 X1\n{command}\nG1 X2 E1\n")
    assert m.fan == pytest.approx(fan)


def test_commands_and_words_as_other_programs_write_them():
    text = "g1 x1 y2 e.5 f600\nG01 X3\nG00 X4 Y5 Z0.3\nG1 X5 ; E9 in a comment\nM117 X9\n"
    moves = read_moves(text)
    assert [m.code for m in moves] == ["G1", "G1", "G0", "G1"]
    assert [(m.x, m.y, m.z) for m in moves] == [(1, 2, 0), (3, 2, 0), (4, 5, 0.3), (5, 5, 0.3)]
    assert [m.de for m in moves] == [0.5, 0.0, 0.0, 0.0]
    assert moves[-1].f == 600.0


def test_moves_are_values():
    (m,) = read_moves("G1 X3 Y4 E1")
    assert isinstance(m, Move) and m.length == 5.0 and m.centre is None
    with pytest.raises(AttributeError):
        m.x = 1.0  # type: ignore[misc]
