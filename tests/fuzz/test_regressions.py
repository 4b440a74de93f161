"""Inputs that once broke frepslice, found by hand or by the fuzzer, run as a user runs them.

Each file under ``tests/regressions/fuzz/`` gave a traceback, a hang, a huge
allocation or silent garbage. Each runs here through ``python -m slicer`` in a
process of its own (timeout and memory cap as the fuzzer's), and must give the
expected one-line error, or succeed (None).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.fuzz.mutate import COARSE, RENDER, SMALL_MODEL
from tests.fuzz.runner import Case, Outcome, run_cases

FUZZ = Path(__file__).resolve().parent.parent / "regressions" / "fuzz"

#: How each kind of file is run: ``{file}`` is the regression file's name in the folder.
COMMANDS = {
    "profile": ("slice", "m.py", "-p", "{file}", "-o", "out.gcode"),
    "set": ("slice", "m.py", "-o", "out.gcode", "--set", "{content}"),
    "preview": ("preview", "{file}", "-o", "out.png", "--layers", "all", "--size", "64"),
    "print": ("print", "{file}", "--port", "/dev/ttyFUZZ-none"),
    "mesh": ("slice", "{file}", "-o", "out.gcode", *COARSE),
    "python": ("slice", "{file}", "-o", "out.gcode", *COARSE),
    "hyperfun": ("render", "{file}", "-o", "out.png", *RENDER),
}
NO_PORT = r"port /dev/ttyFUZZ-none not found"

#: (file, command) -> the expected error (a regex of the error line), or None: success.
CASES: dict[tuple[str, str], str | None] = {
    ("profile/not_utf8.toml", "profile"): r"not_utf8.toml:3:25: not UTF-8 text \(byte 0xe9\)",
    ("profile/int_400_digits.toml", "profile"):
        r"int_400_digits.toml \[print\] layer_height: must be at most 2 \(expected 0.01 to 2 "
        r"mm; got an integer of 400 digits\)",
    ("profile/int_5000_digits.toml", "profile"):
        r"int_5000_digits.toml:3:14: a number of more than 4300 digits",
    ("profile/speed_1e-300.toml", "profile"):
        r"speed_1e-300.toml \[speed\] perimeter: must be at least 1 \(expected 1 to 1000 "
        r"mm/s; got 1e-300\)",
    ("profile/name_line_break.toml", "profile"):
        r"name_line_break.toml \[machine\] name: expected one line of text",
    ("profile/start_long_command.toml", "profile"):
        r"start_long_command.toml \[gcode\] start: line 1 is a command of 105 characters; "
        r"printers read at most 96",
    ("set/two_lines.txt", "set"): r"--set layer_height=0.2\\nperimeters=3: one value per --set",
    ("set/int_5000_digits.txt", "set"): r"--set perimeters=9+\.\.\.: a number of more than 4300",
    ("set/int_400_digits.txt", "set"): r"--set \[print\] layer_height: must be at most 2",
    ("gcode/width_abc.gcode", "preview"): None,
    ("gcode/width_nan.gcode", "preview"): None,
    ("gcode/width_1e300.gcode", "preview"): None,
    ("gcode/height_empty.gcode", "preview"): None,
    ("gcode/height_nan.gcode", "preview"): None,
    ("gcode/arc_radius_1e17.gcode", "preview"): None,
    ("gcode/arc_radius_1e13.gcode", "preview"): None,
    ("gcode/layer_5000_digits.gcode", "preview"): None,
    ("gcode/layer_5000_digits.gcode", "print"): NO_PORT,
    ("gcode/coordinate_400_digits.gcode", "preview"):
        r"coordinate_400_digits.gcode:5: X is not a finite number in 'G1 X9+",
    ("gcode/coordinate_400_digits.gcode", "print"):
        r"coordinate_400_digits.gcode:5: a command of 407 characters; printers read at most 96",
    ("gcode/coordinate_1e7.gcode", "preview"): r"coordinate_1e7.gcode:5: X is beyond 1e\+06 mm",
    ("gcode/command_5000_characters.gcode", "print"):
        r"command_5000_characters.gcode:5: a command of 5001 characters",
    ("gcode/command_5000_characters.gcode", "preview"): None,
    ("gcode/many_layers.gcode", "preview"):
        r"many_layers.gcode: more than 20 layers; a preview reads at most 20 "
        r"\(FREPSLICE_PREVIEW_LAYERS=N raises it\)",
    ("mesh/overlay_sliver.stl", "mesh"): None,
    ("mesh/facet_in_facet.stl", "mesh"):
        r"facet_in_facet.stl:24: a facet starts inside facet 3, after 2 of its vertices",
    ("hyperfun/long_token.hf", "hyperfun"):
        r"long_token.hf:4:1: Right bracket expected \(found '9{30}'\.\.\. \(2544 characters\)\)$",
    ("stack/layers_int.zip", "preview"): r"layers_int.zip: not a readable bitmap stack "
                                          r"\(layers must be a list\)",
    ("stack/pitch_zero.zip", "preview"): r"pitch_zero.zip: not a readable bitmap stack "
                                          r"\(pixel_pitch_mm must be a number in \(0, 10\] mm",
    ("stack/pitch_list.zip", "preview"): r"pitch_list.zip: .*pixel_pitch_mm must be a number",
    ("stack/entry_str.zip", "preview"): r"entry_str.zip: .*layer 0 must have a file, an "
                                         r"integer index and a finite z_mm",
    ("stack/manifest_list.zip", "preview"): r"manifest_list.zip: .*manifest format 'list', "
                                             r"not frepslice-bitmap-stack",
    ("stack/not_png.zip", "preview"): r"not_png.zip: .*manifest.json: not a readable image",
    ("python/raises_long_message.py", "python"):
        r"raises_long_message.py: the model file raised ValueError: x{300} \.\.\.$",
}
# Two layers' regions that touch at a vertex intersect in polygons and a point, which the
# planner's skin areas once passed on to GEOS ("Unable to determine overlay result geometry
# dimension"); both now slice.
CASES[("mesh/crossing_shells.stl", "mesh")] = None
CASES[("mesh/touching_regions.stl", "mesh")] = None
ENV = {"gcode/many_layers.gcode": {"FREPSLICE_PREVIEW_LAYERS": "20"}}


def _case(name: str, command: str) -> Case:
    path = FUZZ / name
    content = path.read_text(encoding="utf-8", errors="replace")
    args = tuple(a.format(file=path.name, content=content) for a in COMMANDS[command])
    files = {"m.py": SMALL_MODEL} if command in ("profile", "set") else {}
    if command != "set":
        files[path.name] = path.read_bytes()
    return Case("regression", f"{name} ({command})", args, files, ENV.get(name, {}))


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Every case, two at a time, each through ``python -m slicer`` of its own."""
    keys = list(CASES)
    results = run_cases([_case(*k) for k in keys], tmp_path_factory.mktemp("regressions"),
                        exec_each=True)
    return dict(zip(keys, results, strict=True))


def _check(result, expected: str | None) -> None:  # type: ignore[no-untyped-def]
    assert result.ok, f"{result.outcome.value}: {result.reason}\n{result.stderr[-2000:]}"
    if expected is None:
        assert result.outcome is Outcome.SUCCESS, result.stderr[-2000:]
        return
    assert result.outcome is Outcome.CLEAN_ERROR, result.stdout[-2000:]
    (line,) = [ln for ln in result.stderr.splitlines() if "error:" in ln]
    assert re.search(expected, line), line


@pytest.mark.parametrize("key", list(CASES), ids=lambda k: f"{k[0]}-{k[1]}")
def test_regression(key: tuple[str, str], outcomes: dict) -> None:
    _check(outcomes[key], CASES[key])


def test_every_file_is_run() -> None:
    files = {str(p.relative_to(FUZZ)) for p in FUZZ.rglob("*") if p.is_file()}
    assert files == {name for name, _ in CASES}


def test_long_parameters_are_cut_short_in_errors() -> None:
    from slicer.cli.models import ModelError, parse_floats

    with pytest.raises(ModelError) as err:
        parse_floats("1,2," + "9" * 5000, None, "--param")
    assert str(err.value).endswith("... (5004 characters)") and len(str(err.value)) < 150
