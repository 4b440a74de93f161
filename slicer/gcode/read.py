"""Read G-code back, from any slicer: every move, and per-layer extrusions for previews.

:func:`iter_moves` follows a program the way a printer runs it, tracking the
position, the E axis in either mode, the feed rate and the fan, together with
the annotations slicers write (``;LAYER:``, ``;TYPE:``, ``;WIDTH:``,
``;HEIGHT:``). :func:`read_extrusions` groups those moves into layers of
segments for the previewer.

Examples
--------
>>> text = "M83\\n;LAYER:0\\n;TYPE:Perimeter\\nG1 X10 Y0 E0.5 F1200\\nG0 X10 Y5"
>>> [(m.code, m.layer, m.feature, m.length, m.de) for m in read_moves(text)]
[('G1', 0, 'Perimeter', 10.0, 0.5), ('G0', 0, 'Perimeter', 5.0, 0.0)]
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from slicer.plan.flow import width_for_spacing

__all__ = ["ARC_TOLERANCE", "CATEGORY", "MAX_ARC_CHORDS", "MAX_ARC_RADIUS", "MAX_BEAD",
           "MAX_COORDINATE", "Extrusions", "GcodeReadError", "Move", "arc_points", "iter_moves",
           "read_extrusions", "read_moves"]

_WORD = re.compile(r"([XYZEFIJR])\s*([-+]?\d*\.?\d+)")
_FAN_WORD = re.compile(r"([PS])\s*([-+]?\d*\.?\d+)")
#: Largest chord deviation from an arc, mm, when G2/G3 arcs are cut into segments.
ARC_TOLERANCE = 0.01
#: Most chords one arc is cut into (a full circle of 10 m radius needs about 2,200).
MAX_ARC_CHORDS = 4096
#: Arcs of a larger radius, mm, are read as straight lines (10 m: no printer is larger).
MAX_ARC_RADIUS = 10_000.0
#: Widths and heights, mm, beyond which an annotation is taken for garbage and ignored.
MAX_BEAD = 20.0
#: Coordinates, mm, beyond which a move is an error (1 km: no printer is larger).
MAX_COORDINATE = 1e6
#: Largest ``;LAYER:`` number read; larger ones count as unnumbered marks.
MAX_LAYER_NUMBER = 10**9


class GcodeReadError(ValueError):
    """A move that no printer could make (a coordinate not finite, or beyond a kilometre);
    ``line`` is its 1-based line number."""

    def __init__(self, line: int, reason: str) -> None:
        super().__init__(f"line {line}: {reason}")
        self.line, self.reason = line, reason

#: Move commands as written (``G01`` is ``G1``) to the code a :class:`Move` carries.
_MOVES = {"G0": "G0", "G00": "G0", "G1": "G1", "G01": "G1", "G2": "G2", "G02": "G2",
          "G3": "G3", "G03": "G3"}

#: ``;TYPE:`` values of frepslice, PrusaSlicer and Cura, to one preview category.
CATEGORY = {
    "external perimeter": "External perimeter",
    "overhang perimeter": "Overhang perimeter",
    "wall-outer": "External perimeter",
    "perimeter": "Perimeter",
    "wall-inner": "Perimeter",
    "internal infill": "Internal infill",
    "fill": "Internal infill",
    "solid infill": "Solid infill",
    "skin": "Solid infill",
    "top solid infill": "Top solid infill",
    "support material": "Support",
    "support": "Support",
    "support material interface": "Support interface",
    "support-interface": "Support interface",
    "skirt/brim": "Skirt/Brim",
    "skirt": "Skirt/Brim",
    "brim": "Skirt/Brim",
    "bridge infill": "Bridge",
    "gap fill": "Gap fill",
    "bridge": "Bridge",
    "internal bridge": "Bridge",
    "support interface": "Support interface",
    "support transition": "Support",
    # OrcaSlicer and Bambu Studio names
    "outer wall": "External perimeter",
    "overhang wall": "Overhang perimeter",
    "inner wall": "Perimeter",
    "sparse infill": "Internal infill",
    "internal solid infill": "Solid infill",
    "bottom surface": "Solid infill",
    "top surface": "Top solid infill",
}



@dataclass(frozen=True, slots=True)
class Move:
    """One G0/G1/G2/G3 move and the state the program had set when it ran.

    ``code`` is ``"G0"`` to ``"G3"`` (``G01`` reads as ``G1``). ``layer`` is the
    number of the latest ``;LAYER:n`` mark, or one more than the layer before
    at a ``;LAYER_CHANGE`` (files that number no layers count from 0); -1
    before the first mark. ``mark`` counts the layer marks of either kind read
    before the move. ``feature`` is the latest ``;TYPE:`` as written;
    ``width`` and ``height`` the latest ``;WIDTH:`` and ``;HEIGHT:``, mm (all
    None until given). The move runs from (``x0``, ``y0``) to (``x``, ``y``)
    and ends at height ``z``, mm. ``e`` is the E axis after it and ``de`` the
    filament it fed, mm (negative: a retraction), in either E mode. ``f`` is
    the feed rate in effect, mm/min, and ``fan`` the part fan, 0 to 1. An arc
    turns ``sweep`` radians (positive: counter-clockwise) around ``centre``;
    straight moves, and arcs without a usable centre, have None and 0.
    """

    code: str
    layer: int
    mark: int
    feature: str | None
    width: float | None
    height: float | None
    x0: float
    y0: float
    x: float
    y: float
    z: float
    e: float
    de: float
    f: float
    fan: float
    centre: tuple[float, float] | None = None
    sweep: float = 0.0

    @property
    def length(self) -> float:
        """Length of the path in xy, mm, along the arc for G2/G3."""
        if self.centre is None:
            return math.hypot(self.x - self.x0, self.y - self.y0)
        return math.hypot(self.x0 - self.centre[0], self.y0 - self.centre[1]) * abs(self.sweep)

    def points(self) -> list[tuple[float, float]]:
        """The path as a polyline from start to end: arcs in chords within :data:`ARC_TOLERANCE`."""
        if self.centre is None:
            return [(self.x0, self.y0), (self.x, self.y)]
        return _chords(self.x0, self.y0, self.x, self.y, self.centre, self.sweep)


class _Machine:
    """What the program has set so far: position, E mode and axis, feed, fan, annotations."""

    def __init__(self) -> None:
        self.x = self.y = self.z = self.e = self.f = self.fan = 0.0
        self.absolute_e = True
        self.layer, self.mark = -1, 0
        self.feature: str | None = None
        self.width: float | None = None
        self.height: float | None = None

    def note(self, comment: str) -> None:
        """Follow one annotation (a comment, stripped)."""
        low = comment.lower()
        if low.startswith("layer_change"):
            self.mark += 1
            self.layer += 1
        elif low.startswith("layer:"):
            self.mark += 1
            number = _number(comment[6:], None)
            if number is not None and number.is_integer() and abs(number) <= MAX_LAYER_NUMBER:
                self.layer = int(number)
            else:
                self.layer += 1
        elif low.startswith("type:"):
            self.feature = comment[5:].strip()
        elif low.startswith("width:"):
            self.width = _bead(comment[6:], self.width)
        elif low.startswith("height:"):
            self.height = _bead(comment[7:], self.height)

    def run(self, code: str) -> Move | None:
        """Run one command; the move it makes, if it is one."""
        parts = code.split()
        if not parts:
            return None
        head = parts[0].upper()
        if head == "M82":
            self.absolute_e = True
        elif head == "M83":
            self.absolute_e = False
        elif head == "G92":
            w = dict(_WORD.findall(code.upper()))
            self.e = float(w.get("E", self.e))
            if not math.isfinite(self.e):
                raise ValueError(f"E is not a finite number in {code.strip()[:60]!r}")
        elif head in ("M106", "M107"):
            self._fan(head, code)
        elif head in _MOVES:
            return self._move(_MOVES[head], code)
        return None

    def _fan(self, head: str, code: str) -> None:
        w = dict(_FAN_WORD.findall(code.upper()))
        if float(w.get("P", 0)) != 0:
            return  # another fan than the part fan
        if head == "M107":
            self.fan = 0.0
            return
        s = w.get("S", "255")
        value = float(s)
        # RepRapFirmware writes fractions (S0.50); Marlin and Klipper 0-255 (S128).
        self.fan = min(max(value if "." in s and value <= 1 else value / 255, 0.0), 1.0)

    def _move(self, code: str, text: str) -> Move:
        w = {k: float(v) for k, v in _WORD.findall(text.upper())}
        for axis in "XYZEF":
            limit = MAX_COORDINATE if axis in "XYZ" else math.inf
            if axis in w and not (math.isfinite(w[axis]) and abs(w[axis]) <= limit):
                what = ("not a finite number" if not math.isfinite(w[axis])
                        else f"beyond {MAX_COORDINATE:g} mm")
                raise ValueError(f"{axis} is {what} in {text.strip()[:60]!r}")
        nx, ny, nz = w.get("X", self.x), w.get("Y", self.y), w.get("Z", self.z)
        self.f = w.get("F", self.f)
        de = 0.0
        if "E" in w:
            de = w["E"] - self.e if self.absolute_e else w["E"]
            self.e = w["E"] if self.absolute_e else self.e + de
        arc = None
        if code in ("G2", "G3"):
            arc = _arc(self.x, self.y, nx, ny, w, clockwise=code == "G2")
        move = Move(code, self.layer, self.mark, self.feature, self.width, self.height,
                    self.x, self.y, nx, ny, nz, self.e, de, self.f, self.fan,
                    None if arc is None else arc[0], 0.0 if arc is None else arc[1])
        self.x, self.y, self.z = nx, ny, nz
        return move


def _number(text: str, default: float | None) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return default
    return value if math.isfinite(value) else default


def _bead(text: str, default: float | None) -> float | None:
    """A ``;WIDTH:`` or ``;HEIGHT:`` value, mm; one that is not in (0, MAX_BEAD] is ignored."""
    value = _number(text, None)
    return value if value is not None and 0 < value <= MAX_BEAD else default


def iter_moves(text: str | Iterable[str]) -> Iterator[Move]:
    """Every G0/G1/G2/G3 move of a G-code program, in order, with its annotations.

    ``text`` is the program, or its lines (read lazily, e.g. an open file). A
    line's comment is read before its command. ``M82``/``M83`` set the E mode,
    ``G92 E`` the E axis, ``M106``/``M107`` the part fan; other commands move
    nothing here. Annotated widths and heights outside (0, :data:`MAX_BEAD`]
    are ignored, as are ``;LAYER:`` numbers that are not integers up to 1e9.

    Raises
    ------
    GcodeReadError
        For a move to a coordinate that is not finite or beyond
        :data:`MAX_COORDINATE`, or an E or F that is not finite.
    """
    machine = _Machine()
    lines = text.splitlines() if isinstance(text, str) else text
    for number, raw in enumerate(lines, start=1):
        code, _, comment = raw.partition(";")
        comment = comment.strip()
        if comment:
            machine.note(comment)
        try:
            move = machine.run(code)
        except ValueError as exc:
            raise GcodeReadError(number, str(exc)) from None
        if move is not None:
            yield move


def read_moves(text: str | Iterable[str]) -> list[Move]:
    """The moves of :func:`iter_moves` as a list."""
    return list(iter_moves(text))


@dataclass(frozen=True)
class Extrusions:
    """One layer's moves: segments (n, 4) as x0, y0, x1, y1 mm, with width (n,) mm,
    category (n,) str, and travel segments (m, 4); ``height`` is the layer's thickness
    (mm, from ``;HEIGHT:``; 0 when the program does not say)."""

    index: int
    z: float
    segments: np.ndarray
    widths: np.ndarray
    categories: tuple[str, ...]
    travels: np.ndarray
    height: float = 0.0


class _Acc:
    def __init__(self, index: int) -> None:
        self.index, self.z, self.height = index, 0.0, 0.0
        self.seg: list[tuple[float, float, float, float]] = []
        self.wid: list[float] = []
        self.cat: list[str] = []
        self.trav: list[tuple[float, float, float, float]] = []

    def done(self) -> Extrusions:
        return Extrusions(self.index, self.z, np.array(self.seg).reshape(-1, 4),
                          np.array(self.wid), tuple(self.cat), np.array(self.trav).reshape(-1, 4),
                          self.height)


def read_extrusions(text: str | Iterable[str], filament_diameter: float = 1.75,
                    max_layers: int | None = None) -> list[Extrusions]:
    """Layers of a G-code program, split at ``;LAYER_CHANGE`` / ``;LAYER:`` marks.

    Moves before the first mark are left out, and a mark with no move since the
    one before it (PrusaSlicer and frepslice write both per layer, Cura only
    ``LAYER:``) starts no new layer. Widths come from ``;WIDTH:`` annotations,
    else from E and the layer height (at most :data:`MAX_BEAD`); ``;TYPE:`` values
    map to categories by :data:`CATEGORY`.

    Raises
    ------
    GcodeReadError
        For a move no printer could make (see :func:`iter_moves`).
    ValueError
        With more than ``max_layers`` layers (when given), once the one past it starts.
    """
    fil_area = math.pi * filament_diameter ** 2 / 4
    layers: list[_Acc] = []
    cur: _Acc | None = None
    mark = 0
    for move in iter_moves(text):
        if move.mark != mark:
            mark = move.mark
            if cur is None or cur.seg or cur.trav:
                if max_layers is not None and len(layers) >= max_layers:
                    raise ValueError(f"more than {max_layers} layers")
                cur = _Acc(len(layers))
                layers.append(cur)
        if cur is not None:
            category = "Perimeter" if move.feature is None else \
                CATEGORY.get(move.feature.lower(), move.feature)
            _add_moves(cur, move.points(), move.z, move.de, move.width, move.height, fil_area,
                       category)
    return [a.done() for a in layers if a.seg]


def _add_moves(cur: _Acc, pts: list[tuple[float, float]], z: float, de: float,
               width: float | None, height: float | None, fil_area: float,
               category: str) -> None:
    """Record the polyline ``pts`` of one move as extrusions (when ``de`` > 0) or travel."""
    segs = [(a[0], a[1], b[0], b[1]) for a, b in itertools.pairwise(pts)]
    length = sum(math.hypot(c - a, d - b) for a, b, c, d in segs)
    if length <= 0:
        return
    if de > 0:
        if not cur.seg:
            cur.z = z  # the height it prints at, not where the end block parks
            cur.height = height or 0.0
        h = height or 0.2
        wd = width or min(width_for_spacing(de * fil_area / length / h, h), MAX_BEAD)
        for seg in segs:
            cur.seg.append(seg)
            cur.wid.append(wd)
            cur.cat.append(category)
    else:
        cur.trav.extend(segs)


def arc_points(x: float, y: float, nx: float, ny: float, words: dict[str, float],
               clockwise: bool) -> list[tuple[float, float]]:
    """Points along a G2 (clockwise) or G3 arc from (x, y) to (nx, ny), ends included.

    The centre is at offset ``I``, ``J`` from the start, or found from the radius
    ``R`` (negative: the longer arc). Ending where it starts with ``I``/``J`` is a
    full circle. Chords stay within :data:`ARC_TOLERANCE` of the arc, at most
    :data:`MAX_ARC_CHORDS` of them. Without a usable centre (none, or more than
    :data:`MAX_ARC_RADIUS` away) the move is a straight line, as firmware treats it.
    """
    arc = _arc(x, y, nx, ny, words, clockwise)
    if arc is None:
        return [(x, y), (nx, ny)]
    return _chords(x, y, nx, ny, *arc)


def _arc(x: float, y: float, nx: float, ny: float, words: dict[str, float],
         clockwise: bool) -> tuple[tuple[float, float], float] | None:
    """Centre and signed sweep (radians) of an arc move; None without a usable centre."""
    if "I" in words or "J" in words:
        cx, cy = x + words.get("I", 0.0), y + words.get("J", 0.0)
    elif "R" in words:
        r = words["R"]
        if not abs(r) <= MAX_ARC_RADIUS:
            return None
        dx, dy = nx - x, ny - y
        chord = math.hypot(dx, dy)
        if chord == 0 or abs(r) < chord / 2 - 1e-9:
            return None
        off = math.sqrt(max(r * r - chord * chord / 4, 0.0)) / chord
        # The centre of the shorter arc is left of the chord for G3, right for G2.
        side = (-1.0 if clockwise else 1.0) * (1.0 if r > 0 else -1.0)
        cx = (x + nx) / 2 - side * dy * off
        cy = (y + ny) / 2 + side * dx * off
    else:
        return None
    if not 0 < math.hypot(x - cx, y - cy) <= MAX_ARC_RADIUS:
        return None  # no centre, or one so far that the arc is a straight line
    a0 = math.atan2(y - cy, x - cx)
    sweep = math.atan2(ny - cy, nx - cx) - a0
    full = math.hypot(nx - x, ny - y) < 1e-9
    if clockwise:
        sweep = -2 * math.pi if full else (sweep - 2 * math.pi if sweep >= 0 else sweep)
    else:
        sweep = 2 * math.pi if full else (sweep + 2 * math.pi if sweep <= 0 else sweep)
    return (cx, cy), sweep


def _chords(x: float, y: float, nx: float, ny: float, centre: tuple[float, float],
            sweep: float) -> list[tuple[float, float]]:
    """The arc from (x, y) turning ``sweep`` around ``centre`` as chords, ending at (nx, ny)."""
    cx, cy = centre
    radius = math.hypot(x - cx, y - cy)
    a0 = math.atan2(y - cy, x - cx)
    # Sagitta r (1 - cos(step / 2)) <= tolerance; at least 4 chords per full turn.
    cos_half = max(1 - ARC_TOLERANCE / radius, -1.0)
    step = min(2 * math.acos(cos_half), math.pi / 2)
    n = min(max(1, math.ceil(abs(sweep) / step)), MAX_ARC_CHORDS)
    pts = [(cx + radius * math.cos(a0 + sweep * k / n), cy + radius * math.sin(a0 + sweep * k / n))
           for k in range(n)]
    pts.append((nx, ny))  # the end the firmware reaches, even if I/J were rounded
    return pts
