"""A small G-code reader for tests: moves with their layer, feature type and extrusion."""

from __future__ import annotations

import re
from dataclasses import dataclass

_WORD = re.compile(r"([A-Z])(-?\d+(?:\.\d*)?)")


@dataclass(frozen=True)
class Move:
    """One G0/G1 move; ``de`` is the filament fed by this move (mm), in either E mode."""

    layer: int
    feature: str | None
    x0: float
    y0: float
    x: float
    y: float
    z: float
    e: float  # absolute E value after the move (as written, in absolute mode)
    de: float
    f: float


@dataclass(frozen=True)
class Program:
    """The moves of a G-code file and its comments."""

    moves: list[Move]
    comments: list[str]
    absolute_e: bool
    commands: list[str]


def read_gcode(text: str) -> Program:
    """Parse G-code text the way a printer would, tracking position, E mode and F."""
    x = y = z = e = f = 0.0
    absolute_e = True
    layer, feature = -1, None
    moves: list[Move] = []
    comments: list[str] = []
    commands: list[str] = []
    for raw in text.splitlines():
        code, _, comment = raw.partition(";")
        if comment and not code.strip():
            comments.append(comment)
            if comment.startswith("LAYER:"):
                layer = int(comment[6:])
            elif comment.startswith("TYPE:"):
                feature = comment[5:]
        code = code.strip()
        if not code:
            continue
        commands.append(code)
        head, *rest = code.split()
        words = {k: float(v) for k, v in _WORD.findall(" ".join(rest))}
        if head == "M82":
            absolute_e = True
        elif head == "M83":
            absolute_e = False
        elif head == "G92" and "E" in words:
            e = words["E"]
        elif head in ("G0", "G1"):
            nx, ny, nz = words.get("X", x), words.get("Y", y), words.get("Z", z)
            f = words.get("F", f)
            de = 0.0
            if "E" in words:
                de = words["E"] - e if absolute_e else words["E"]
                e = words["E"] if absolute_e else e + de
            moves.append(Move(layer, feature, x, y, nx, ny, nz, e, de, f))
            x, y, z = nx, ny, nz
    return Program(moves, comments, absolute_e, commands)


def extrusions_with_fan(text: str) -> list[tuple[int, str | None, int, str]]:
    """Every ``G1 X.. E..`` line as (layer, feature, fan 0-255 at that point, line)."""
    fan, feature, layer = 0, None, -1
    out = []
    for line in text.splitlines():
        if line.startswith("M106 S"):
            fan = int(line.split()[1][1:])
        elif line.startswith("M107"):
            fan = 0
        elif line.startswith(";TYPE:"):
            feature = line[6:]
        elif line.startswith(";LAYER:"):
            layer = int(line[7:])
        elif line.startswith("G1 X") and " E" in line:
            out.append((layer, feature, fan, line))
    return out
