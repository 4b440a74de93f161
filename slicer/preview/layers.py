"""Layer preview images: extrusions to scale, coloured by feature, with legend and scale bar."""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence

import numpy as np
from PIL import Image, ImageDraw

from slicer.gcode.read import CATEGORY, Extrusions
from slicer.plan.toolpaths import LayerPlan

__all__ = ["COLOURS", "MAX_PREVIEW_SIZE", "MAX_SHEET_PIXELS", "MIN_PREVIEW_SIZE", "TRAVEL",
           "check_layer_spec", "check_preview_size", "contact_sheet", "draw_bitmap",
           "draw_layer", "extrusions_of", "legend_rows", "max_preview_layers",
           "parse_layer_spec", "sheet_cell_size", "stack_layers"]

#: Feature colours, close to what PrusaSlicer's preview uses so users recognise them.
COLOURS: dict[str, tuple[int, int, int]] = {
    "External perimeter": (255, 125, 56),
    "Perimeter": (255, 230, 77),
    "Overhang perimeter": (0, 0, 255),
    "Internal infill": (176, 48, 41),
    "Solid infill": (150, 84, 204),
    "Top solid infill": (240, 64, 64),
    "Bridge": (77, 128, 186),
    "Gap fill": (210, 160, 160),
    "Support": (0, 200, 0),
    "Support interface": (0, 110, 0),
    "Skirt/Brim": (0, 135, 135),
}
OTHER = (128, 128, 128)
TRAVEL = (120, 160, 255)
BACKGROUND = (255, 255, 255)
_LEGEND_W = 150


#: Layers a G-code preview reads unless ``FREPSLICE_PREVIEW_LAYERS`` says otherwise (each
#: layer read takes about 2.5 KB; 20,000 layers of 0.05 mm are a metre tall).
PREVIEW_LAYERS = 20_000
#: Largest contact sheet, pixels (192 MB of RGB); beyond it the cells are drawn smaller.
MAX_SHEET_PIXELS = 64_000_000
#: Preview image heights, px: the margins and labels need the least, memory caps the most.
MIN_PREVIEW_SIZE, MAX_PREVIEW_SIZE = 64, 8192

_SPEC_ITEM = re.compile(r"(\d{1,12})(?:-(\d{1,12}))?")


def max_preview_layers() -> int:
    """The most layers a G-code preview reads: ``FREPSLICE_PREVIEW_LAYERS``, else
    :data:`PREVIEW_LAYERS`."""
    text = os.environ.get("FREPSLICE_PREVIEW_LAYERS", "").strip()
    return int(text) if text.isdigit() and 0 < int(text) < 10**9 else PREVIEW_LAYERS


def check_preview_size(size: int) -> int:
    """``size`` (a preview's image height, px) if it is one; ValueError saying the range."""
    if not MIN_PREVIEW_SIZE <= size <= MAX_PREVIEW_SIZE:
        raise ValueError(f"must be {MIN_PREVIEW_SIZE}..{MAX_PREVIEW_SIZE} px (got {size})")
    return size


def check_layer_spec(spec: str) -> None:
    """Check the syntax of a layer spec (see :func:`parse_layer_spec`); ValueError if bad."""
    parse_layer_spec(spec, None)


def parse_layer_spec(spec: str, count: int | None) -> list[int]:
    """Layer indices from ``N``, ``A,B,C``, ``A-B``, ``every:N`` or ``all``; ValueError if bad.

    Each layer is chosen once, in the order first given. Ranges are checked
    against the ``count`` layers present before any is listed, so
    ``0-100000000000`` is an error, not a list of 1e11 numbers; with ``count``
    None only the syntax is checked (and ``[]`` returned).
    """
    spec = spec.strip().lower()
    last = "" if count is None else f" (layers 0..{count - 1})"
    if spec == "all":
        return [] if count is None else list(range(count))
    if spec.startswith("every:"):
        if not re.fullmatch(r"\d{1,12}", spec[6:].strip()):
            raise ValueError("every:N needs a whole number N >= 1")
        step = int(spec[6:])
        if step <= 0:
            raise ValueError("every:N needs N >= 1")
        return [] if count is None else list(range(0, count, step))
    out: dict[int, None] = {}
    for part in spec.split(","):
        m = _SPEC_ITEM.fullmatch(part.strip())
        if m is None:
            raise ValueError(f"{part.strip()[:40]!r} is not a layer N or a range A-B "
                             "(expected N, A,B,C, A-B, every:N or all)")
        lo = int(m.group(1))
        hi = lo if m.group(2) is None else int(m.group(2))
        if lo > hi:
            raise ValueError(f"range {part.strip()} runs backwards")
        if count is not None:
            if hi >= count:
                raise ValueError(f"layer {hi if lo < count else lo} does not exist{last}")
            out.update(dict.fromkeys(range(lo, hi + 1)))
    return list(out)


def sheet_cell_size(count: int, size: int, legend: bool = True) -> int:
    """The height, px, of each of ``count`` cells of a contact sheet asked at ``size``: smaller
    when the sheet would pass :data:`MAX_SHEET_PIXELS`; ValueError when even the smallest
    cells would."""
    cols = math.ceil(math.sqrt(count))
    rows = math.ceil(count / cols)

    def pixels(h: int) -> int:
        return cols * (h + (_LEGEND_W if legend else 0)) * rows * h

    if pixels(size) <= MAX_SHEET_PIXELS:
        return size
    if pixels(MIN_PREVIEW_SIZE) > MAX_SHEET_PIXELS:
        raise ValueError(f"{count} layers do not fit a contact sheet of "
                         f"{MAX_SHEET_PIXELS // 1_000_000} megapixels; choose fewer (every:N) "
                         "or write a folder")
    lo, hi = MIN_PREVIEW_SIZE, size
    while lo < hi:  # the largest height that fits
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if pixels(mid) <= MAX_SHEET_PIXELS else (lo, mid - 1)
    return lo


#: Largest pixel pitch of a bitmap stack a preview believes, mm.
MAX_STACK_PITCH = 10.0


def stack_layers(manifest: object) -> tuple[float, list[tuple[str, int, float]]]:
    """The pixel pitch (mm) and the layers, ``(file, index, z_mm)``, of a bitmap stack's
    parsed ``manifest.json``; ValueError saying what is wrong with it."""
    if not isinstance(manifest, dict) or manifest.get("format") != "frepslice-bitmap-stack":
        got = manifest.get("format") if isinstance(manifest, dict) else type(manifest).__name__
        raise ValueError(f"manifest format {str(got)[:40]!r}, not frepslice-bitmap-stack")
    pitch = manifest.get("pixel_pitch_mm")
    if isinstance(pitch, bool) or not isinstance(pitch, int | float) or \
            not 0 < pitch <= MAX_STACK_PITCH:
        raise ValueError(f"pixel_pitch_mm must be a number in (0, {MAX_STACK_PITCH:g}] mm "
                         f"(got {str(pitch)[:40]})")
    entries = manifest.get("layers")
    if not isinstance(entries, list):
        raise ValueError("layers must be a list")
    out = []
    for k, e in enumerate(entries):
        ok = isinstance(e, dict) and isinstance(e.get("file"), str) and \
            isinstance(e.get("index"), int) and not isinstance(e.get("index"), bool) and \
            abs(e["index"]) < 10**9 and isinstance(e.get("z_mm"), int | float) and \
            not isinstance(e.get("z_mm"), bool) and math.isfinite(e["z_mm"])
        if not ok:
            raise ValueError(f"layer {k} must have a file, an integer index and a finite z_mm")
        out.append((e["file"], int(e["index"]), float(e["z_mm"])))
    return float(pitch), out


def _nice_length(span_mm: float) -> float:
    target = span_mm / 5
    for base in (1, 2, 5):
        for exp in range(-2, 4):
            v = base * 10 ** exp
            if v >= target:
                return float(v)
    return float(10 ** 4)


def draw_layer(layer: Extrusions, bounds: Sequence[float], size: int = 800,
               travel: bool = False, legend: bool = True,
               categories: Sequence[str] | None = None) -> Image.Image:
    """Draw one layer to scale.

    Parameters
    ----------
    layer : Extrusions
    bounds : (4,) float
        ``x0, y0, x1, y1`` in mm: the area shown (the same for every layer of a set).
    size : int
        Height of the drawing in pixels; the legend adds a column on the right.
    travel : bool
        Draw travel moves, and list them in the legend.
    categories : sequence of str, optional
        Features the legend lists (default: those in this layer); pass those of a
        whole set so every image of it has the same legend.
    """
    x0, y0, x1, y1 = bounds
    margin = 30
    span = max(x1 - x0, y1 - y0, 1e-6)
    scale = (size - 2 * margin) / span
    width = size + (_LEGEND_W if legend else 0)
    img = Image.new("RGB", (width, size), BACKGROUND)
    d = ImageDraw.Draw(img)

    def px(x: float, y: float) -> tuple[float, float]:
        return margin + (x - x0) * scale, size - margin - (y - y0) * scale

    if travel:
        for a, b, c, e in layer.travels:
            d.line([px(a, b), px(c, e)], fill=TRAVEL, width=1)
    for (a, b, c, e), w, cat in zip(layer.segments, layer.widths, layer.categories,
                                    strict=True):
        colour = COLOURS.get(cat, OTHER)
        lw = max(1, round(w * scale))
        d.line([px(a, b), px(c, e)], fill=colour, width=lw)
        if lw > 3:  # round the joints so lines look like beads, not dashes
            r = lw / 2
            for cx, cy in (px(a, b), px(c, e)):
                d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=colour)
    thick = f"   h = {layer.height:.3f} mm" if layer.height > 0 else ""
    d.text((8, 6), f"layer {layer.index}   z = {layer.z:.2f} mm{thick}", fill=(0, 0, 0))
    bar = _nice_length(span)
    bx, by = margin, size - 12
    d.line([(bx, by), (bx + bar * scale, by)], fill=(0, 0, 0), width=3)
    d.text((bx + bar * scale + 6, by - 6), f"{bar:g} mm", fill=(0, 0, 0))
    if legend:
        shown = set(layer.categories) if categories is None else set(categories)
        _legend(d, size, sorted(shown, key=_order), travel)
    return img


def _order(cat: str) -> int:
    names = list(COLOURS)
    return names.index(cat) if cat in names else len(names)


def legend_rows(cats: Sequence[str], travel: bool) -> list[tuple[str, tuple[int, int, int]]]:
    """The legend's rows, top to bottom: (label, colour), features in the usual order."""
    rows = [(cat, COLOURS.get(cat, OTHER)) for cat in sorted(set(cats), key=_order)]
    return rows + ([("Travel", TRAVEL)] if travel else [])


def _legend(d: ImageDraw.ImageDraw, left: int, cats: list[str], travel: bool) -> None:
    y = 30
    for cat, colour in legend_rows(cats, travel):
        d.rectangle([left + 8, y, left + 22, y + 12], fill=colour)
        d.text((left + 28, y), cat, fill=(0, 0, 0))
        y += 20


def contact_sheet(images: Sequence[Image.Image], columns: int | None = None) -> Image.Image:
    """Lay images out in a grid, row by row."""
    if not images:
        raise ValueError("no layers to show")
    cols = columns or math.ceil(math.sqrt(len(images)))
    rows = math.ceil(len(images) / cols)
    w, h = images[0].size
    sheet = Image.new("RGB", (cols * w, rows * h), BACKGROUND)
    for k, im in enumerate(images):
        sheet.paste(im, ((k % cols) * w, (k // cols) * h))
    return sheet


def draw_bitmap(bitmap: Image.Image, pitch: float, index: int, z: float,
                size: int = 800) -> Image.Image:
    """Draw one layer of a bitmap stack to scale: solid dark on white, label and scale bar.

    Parameters
    ----------
    bitmap : Image
        The layer image as stored (row 0 the +y edge), any mode; non-zero is solid.
    pitch : float
        Millimetres per pixel.
    """
    margin = 30
    grey = bitmap.convert("L")
    w, h = grey.size
    scale = (size - 2 * margin) / max(w, h, 1)  # screen pixels per bitmap pixel
    shown = grey.resize((max(1, round(w * scale)), max(1, round(h * scale))),
                        Image.Resampling.NEAREST if scale >= 1 else Image.Resampling.BOX)
    img = Image.new("RGB", (size, size), BACKGROUND)
    ink = Image.new("RGB", shown.size, COLOURS["External perimeter"])
    img.paste(ink, (margin, size - margin - shown.height), shown)
    d = ImageDraw.Draw(img)
    d.text((8, 6), f"layer {index}   z = {z:.3f} mm", fill=(0, 0, 0))
    mm_px = scale / pitch
    bar = _nice_length(max(w, h) * pitch)
    bx, by = margin, size - 12
    d.line([(bx, by), (bx + bar * mm_px, by)], fill=(0, 0, 0), width=3)
    d.text((bx + bar * mm_px + 6, by - 6), f"{bar:g} mm", fill=(0, 0, 0))
    return img


def extrusions_of(plan: LayerPlan) -> Extrusions:
    """A planned layer as the previewer's segments: what its G-code lays down, no travel.

    Drawn from the toolpaths themselves, so a preview made while slicing needs
    no G-code read back; categories are those :func:`~slicer.gcode.read.read_extrusions`
    gives for the same ``;TYPE:`` annotations.
    """
    segs: list[np.ndarray] = []
    widths: list[float] = []
    cats: list[str] = []
    paths = [*plan.skirt, *(p for i in plan.support for p in i.paths),
             *(p for i in plan.islands for p in i.paths)]
    for path in paths:
        pts = np.vstack((path.points, path.points[:1])) if path.closed else path.points
        seg = np.hstack((pts[:-1], pts[1:]))
        seg = seg[np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) > 0]
        name = CATEGORY.get(path.feature.value.lower(), path.feature.value)
        segs.append(seg)
        widths.extend([path.width] * len(seg))
        cats.extend([name] * len(seg))
    segments = np.vstack(segs) if segs else np.zeros((0, 4))
    return Extrusions(plan.index, plan.z, segments, np.array(widths), tuple(cats),
                      np.zeros((0, 4)), plan.height)

