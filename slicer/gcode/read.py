"""Read any slicer's G-code back into per-layer extrusions, for previews."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

__all__ = ["Extrusions", "arc_points", "read_extrusions"]

_WORD = re.compile(r"([XYZEFIJR])\s*([-+]?\d*\.?\d+)")
#: Largest chord deviation from an arc, mm, when G2/G3 arcs are cut into segments.
ARC_TOLERANCE = 0.01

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


@dataclass(frozen=True)
class Extrusions:
    """One layer's moves: segments (n, 4) as x0, y0, x1, y1 mm, with width (n,) mm,
    category (n,) str, and travel segments (m, 4)."""

    index: int
    z: float
    segments: np.ndarray
    widths: np.ndarray
    categories: tuple[str, ...]
    travels: np.ndarray


class _Acc:
    def __init__(self, index: int) -> None:
        self.index, self.z = index, 0.0
        self.seg: list[tuple[float, float, float, float]] = []
        self.wid: list[float] = []
        self.cat: list[str] = []
        self.trav: list[tuple[float, float, float, float]] = []

    def done(self) -> Extrusions:
        return Extrusions(self.index, self.z, np.array(self.seg).reshape(-1, 4),
                          np.array(self.wid), tuple(self.cat), np.array(self.trav).reshape(-1, 4))


def read_extrusions(text: str, filament_diameter: float = 1.75) -> list[Extrusions]:
    """Layers of a G-code program, split at ``;LAYER_CHANGE`` / ``;LAYER:`` marks or Z moves.

    Widths come from ``;WIDTH:`` annotations, else from E and the layer height.
    """
    fil_area = math.pi * filament_diameter ** 2 / 4
    x = y = z = e = 0.0
    absolute_e, width, height, category = True, None, None, "Perimeter"
    layers: list[_Acc] = []
    cur: _Acc | None = None
    for raw in text.splitlines():
        code, _, comment = raw.partition(";")
        comment = comment.strip()
        if comment:
            low = comment.lower()
            is_mark = low.startswith(("layer_change", "layer:"))
            # PrusaSlicer and frepslice write both marks per layer, Cura only LAYER:.
            if is_mark and not (cur is not None and not cur.seg and not cur.trav):
                cur = _Acc(len(layers))
                layers.append(cur)
            elif low.startswith("type:"):
                category = CATEGORY.get(low[5:].strip(), comment[5:].strip())
            elif low.startswith("width:"):
                width = float(comment[6:])
            elif low.startswith("height:"):
                height = float(comment[7:])
        parts = code.split()
        if not parts:
            continue
        head = parts[0].upper()
        if head == "M82":
            absolute_e = True
        elif head == "M83":
            absolute_e = False
        elif head == "G92":
            w = dict(_WORD.findall(code.upper()))
            e = float(w.get("E", e))
        elif head in ("G0", "G1", "G00", "G01", "G2", "G3", "G02", "G03"):
            w = {k: float(v) for k, v in _WORD.findall(code.upper())}
            nx, ny, nz = w.get("X", x), w.get("Y", y), w.get("Z", z)
            de = 0.0
            if "E" in w:
                de = w["E"] - e if absolute_e else w["E"]
                e = w["E"] if absolute_e else e + de
            if head in ("G0", "G1", "G00", "G01"):
                pts = [(x, y), (nx, ny)]
            else:
                pts = arc_points(x, y, nx, ny, w, clockwise=head in ("G2", "G02"))
            if cur is not None:
                _add_moves(cur, pts, nz, de, width, height, fil_area, category)
            x, y, z = nx, ny, nz
    return [a.done() for a in layers if a.seg]


def _add_moves(cur: _Acc, pts: list[tuple[float, float]], z: float, de: float,
               width: float | None, height: float | None, fil_area: float,
               category: str) -> None:
    """Record the polyline ``pts`` of one move as extrusions (when ``de`` > 0) or travel."""
    segs = [(a[0], a[1], b[0], b[1]) for a, b in zip(pts[:-1], pts[1:])]
    length = sum(math.hypot(c - a, d - b) for a, b, c, d in segs)
    if length <= 0:
        return
    if de > 0:
        if not cur.seg:
            cur.z = z  # the height it prints at, not where the end block parks
        h = height or 0.2
        wd = width or (de * fil_area / length / h + h * (1 - math.pi / 4))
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
    full circle. Chords stay within :data:`ARC_TOLERANCE` of the arc. Without a
    usable centre the move is a straight line, as firmware treats it.
    """
    if "I" in words or "J" in words:
        cx, cy = x + words.get("I", 0.0), y + words.get("J", 0.0)
    elif "R" in words:
        r = words["R"]
        dx, dy = nx - x, ny - y
        chord = math.hypot(dx, dy)
        if chord == 0 or abs(r) < chord / 2 - 1e-9:
            return [(x, y), (nx, ny)]
        off = math.sqrt(max(r * r - chord * chord / 4, 0.0)) / chord
        # The centre of the shorter arc is left of the chord for G3, right for G2.
        side = (-1.0 if clockwise else 1.0) * (1.0 if r > 0 else -1.0)
        cx = (x + nx) / 2 - side * dy * off
        cy = (y + ny) / 2 + side * dx * off
    else:
        return [(x, y), (nx, ny)]
    radius = math.hypot(x - cx, y - cy)
    if radius == 0:
        return [(x, y), (nx, ny)]
    a0 = math.atan2(y - cy, x - cx)
    sweep = math.atan2(ny - cy, nx - cx) - a0
    full = math.hypot(nx - x, ny - y) < 1e-9
    if clockwise:
        sweep = -2 * math.pi if full else (sweep - 2 * math.pi if sweep >= 0 else sweep)
    else:
        sweep = 2 * math.pi if full else (sweep + 2 * math.pi if sweep <= 0 else sweep)
    # Sagitta r (1 - cos(step / 2)) <= tolerance; at least 4 chords per full turn.
    cos_half = max(1 - ARC_TOLERANCE / radius, -1.0)
    step = min(2 * math.acos(cos_half), math.pi / 2)
    n = max(1, math.ceil(abs(sweep) / step))
    pts = [(cx + radius * math.cos(a0 + sweep * k / n), cy + radius * math.sin(a0 + sweep * k / n))
           for k in range(n)]
    pts.append((nx, ny))  # the end the firmware reaches, even if I/J were rounded
    return pts
