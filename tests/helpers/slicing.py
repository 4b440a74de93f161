"""Slicing a model for a test, and the G-code reader the toolpath tests share.

``read_moves`` follows ``;WIDTH:``, ``;HEIGHT:`` and G2/G3 arcs.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import pytest
from shapely.geometry import Point

from slicer.gcode import extrusion_per_mm
from slicer.pipeline import slice_model
from slicer.settings.fdm import apply_overrides, load_profile

_WORD = re.compile(r"([A-Z])(-?\d+(?:\.\d*)?)")


@dataclass(frozen=True)
class Mv:
    """One move: where, what, and how much filament; ``length`` follows arcs."""

    layer: int
    feature: str | None
    width: float
    height: float
    x0: float
    y0: float
    x: float
    y: float
    de: float
    length: float
    f: float
    code: str


def read_moves(text: str) -> list[Mv]:
    """Every G0-G3 move with its layer, ;TYPE:, ;WIDTH: and ;HEIGHT:, E in either mode."""
    x = y = e = f = 0.0
    absolute = True
    layer, feature, width, height = -1, None, 0.0, 0.0
    out = []
    for raw in text.splitlines():
        code, _, comment = raw.partition(";")
        if comment and not code.strip():
            if comment.startswith("LAYER:"):
                layer = int(comment[6:])
            elif comment.startswith("TYPE:"):
                feature = comment[5:]
            elif comment.startswith("WIDTH:"):
                width = float(comment[6:])
            elif comment.startswith("HEIGHT:"):
                height = float(comment[7:])
        code = code.strip()
        if not code:
            continue
        head, *rest = code.split()
        w = {k: float(v) for k, v in _WORD.findall(" ".join(rest))}
        if head == "M82":
            absolute = True
        elif head == "M83":
            absolute = False
        elif head == "G92" and "E" in w:
            e = w["E"]
        elif head in ("G0", "G1", "G2", "G3"):
            nx, ny = w.get("X", x), w.get("Y", y)
            f = w.get("F", f)
            de = 0.0
            if "E" in w:
                de = w["E"] - e if absolute else w["E"]
                e = w["E"] if absolute else e + de
            length = math.hypot(nx - x, ny - y)
            if head in ("G2", "G3"):
                cx, cy = x + w["I"], y + w["J"]
                r = math.hypot(w["I"], w["J"])
                a0, a1 = math.atan2(y - cy, x - cx), math.atan2(ny - cy, nx - cx)
                sweep = (a1 - a0) % (2 * math.pi) if head == "G3" else (a0 - a1) % (2 * math.pi)
                length = r * sweep
            out.append(Mv(layer, feature, width, height, x, y, nx, ny, de, length, f, head))
            x, y = nx, ny
    return out


def expected_flow(m: Mv, profile) -> float:
    """Filament per mm for move ``m`` by the flow model (bridges: a round bead)."""
    d = profile.filament.diameter
    if m.feature == "Bridge infill":
        noz = profile.machine.nozzle_diameter
        return profile.print.bridge_flow * noz * noz / (d * d)
    return extrusion_per_mm(m.width, m.height, d)


def assert_flow(moves: list[Mv], profile) -> set[str]:
    """Every extrusion within 2% of the flow model; returns the features seen."""
    seen = set()
    for m in moves:
        if m.de > 0 and m.length > 0.05 and m.layer >= 0:
            assert m.de / m.length == pytest.approx(expected_flow(m, profile), rel=0.02), m
            seen.add(m.feature)
    return seen


def assert_inside(result, moves: list[Mv], tol: float = 0.02,
                  exempt: tuple[str, ...] = ("Skirt/Brim", "Support material",
                                             "Support material interface")) -> None:
    """Nothing extruded outside the layer's regions (except skirt, brim and support)."""
    regions = {p.index: p.islands for p in result.toolpaths.layers}
    areas = {i: result.layers.layers[i].regions for i in regions}
    from shapely.ops import unary_union
    merged = {i: unary_union(a).buffer(tol) for i, a in areas.items()}
    for m in moves:
        if m.de > 0 and m.layer >= 0 and m.feature not in exempt:
            assert merged[m.layer].covers(Point(m.x, m.y)), m


def slice_with(shape, *sets: str, profile: str = "prusa-mk3s"):
    prof = apply_overrides(load_profile(profile), ["skirt_loops=0", *sets])
    result = slice_model(shape, prof)
    return prof, result, read_moves(result.gcode.text())
