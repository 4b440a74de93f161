"""Hostile G-code read back: garbage annotations ignored, absurd arcs straight, bad moves named."""

from __future__ import annotations

import pytest

from printers.gcode import CommandTooLong, command_word, parse_estimate, source_lines
from slicer.gcode.read import (
    MAX_ARC_CHORDS,
    GcodeReadError,
    read_extrusions,
    read_moves,
)

HEAD = "M83\n;LAYER:0\n;TYPE:Perimeter\n;WIDTH:0.45\n;HEIGHT:0.2\n"


@pytest.mark.parametrize("note", [";WIDTH:abc", ";WIDTH:nan", ";WIDTH:1e300", ";WIDTH:-5",
                                  ";WIDTH:inf", ";HEIGHT:", ";HEIGHT:nan", ";HEIGHT:0",
                                  ";WIDTH:" + "9" * 400])
def test_garbage_widths_and_heights_are_ignored(note: str) -> None:
    (m,) = read_moves(f"{HEAD}{note}\nG1 X10 E1\n")
    assert (m.width, m.height) == (0.45, 0.2)


def test_a_width_from_absurd_e_is_capped() -> None:
    (layer,) = read_extrusions("M83\n;LAYER:0\nG1 X0.001 E9999999999999\n")
    assert layer.widths.tolist() == [20.0]


@pytest.mark.parametrize("arc", ["G2 X0 Y0 I100000000000000000 E1", "G2 X0 Y0 I10000000000000 E1",
                                 "G3 X5 Y0 R100000000000000 E1", "G2 X5 Y5 I" + "9" * 400,
                                 "G2 X0 Y0 I20000 E1"])
def test_arcs_of_absurd_radius_are_straight_lines(arc: str) -> None:
    (m,) = read_moves(f"M83\n{arc}\n")
    assert m.centre is None and len(m.points()) == 2


def test_chords_per_arc_are_capped() -> None:
    (m,) = read_moves("M83\nG2 X0 Y0 I9999 E1\n")  # a full circle just under 10 m
    assert m.centre is not None and len(m.points()) <= MAX_ARC_CHORDS + 1


@pytest.mark.parametrize(("line", "reason"), [
    ("G1 X" + "9" * 400 + " E1", "X is not a finite number"),
    ("G1 X10000000 E1", "X is beyond 1e+06 mm"),
    ("G1 Y-" + "9" * 400, "Y is not a finite number"),
    ("G1 E" + "9" * 400, "E is not a finite number"),
    ("G92 E" + "9" * 400, "E is not a finite number"),
    ("G0 F" + "9" * 400 + " X1", "F is not a finite number"),
])
def test_impossible_moves_name_their_line(line: str, reason: str) -> None:
    with pytest.raises(GcodeReadError) as err:
        read_moves(f"{HEAD}{line}\n")
    assert err.value.line == 6 and reason in err.value.reason


def test_layer_numbers_beyond_reason_count_on() -> None:
    moves = read_moves(f"M83\n;LAYER:3\nG1 X1 E1\n;LAYER:{'9' * 5000}\nG1 X2 E1\n"
                       ";LAYER:1e400\nG1 X3 E1\n;LAYER:2.5\nG1 X4 E1\n")
    assert [m.layer for m in moves] == [3, 4, 5, 6]


def test_preview_reading_stops_at_its_layer_cap() -> None:
    text = "M83\n" + "".join(f";LAYER:{i}\nG1 X{i % 2} Y1 E1\n" for i in range(20))
    assert len(read_extrusions(text, max_layers=20)) == 20
    with pytest.raises(ValueError, match="more than 10 layers"):
        read_extrusions(text, max_layers=10)


def test_streamed_layer_numbers_and_commands_of_any_length() -> None:
    lines = [";LAYER:" + "9" * 5000, "G1 X1", ";LAYER:7", "G1 X2"]
    assert [s.layer for s in source_lines(lines)] == [None, 7]
    assert command_word("G" + "0" * 5000 + "1") == "G1"
    assert command_word("G\u00b2") == "G\u00b2"  # a digit int() refuses
    assert parse_estimate("; estimated printing time = " + "9" * 400 + "s") is None
    with pytest.raises(CommandTooLong, match="line 2: a command of 407 characters"):
        list(source_lines(["G28", "G1 X" + "9" * 400 + " E1"]))
