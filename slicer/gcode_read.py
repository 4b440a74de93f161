"""Read any slicer's G-code back into per-layer extrusions, for previews."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

__all__ = ["Extrusions", "read_extrusions"]

_WORD = re.compile(r"([XYZEF])(-?\d*\.?\d+)")

#: ``;TYPE:`` values of frepslice, PrusaSlicer and Cura, to one preview category.
CATEGORY = {
    "external perimeter": "External perimeter",
    "overhang perimeter": "External perimeter",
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
        elif head in ("G0", "G1"):
            w = {k: float(v) for k, v in _WORD.findall(code.upper())}
            nx, ny, nz = w.get("X", x), w.get("Y", y), w.get("Z", z)
            de = 0.0
            if "E" in w:
                de = w["E"] - e if absolute_e else w["E"]
                e = w["E"] if absolute_e else e + de
            if cur is not None:
                length = math.hypot(nx - x, ny - y)
                if length > 0 and de > 0:
                    if not cur.seg:
                        cur.z = nz  # the height it prints at, not where the end block parks
                    h = height or 0.2
                    wd = width or (de * fil_area / length / h + h * (1 - math.pi / 4))
                    cur.seg.append((x, y, nx, ny))
                    cur.wid.append(wd)
                    cur.cat.append(category)
                elif length > 0:
                    cur.trav.append((x, y, nx, ny))
            x, y, z = nx, ny, nz
    return [a.done() for a in layers if a.seg]
