"""PNG thumbnails of the model as G-code comment blocks, the form printers and hosts show."""

from __future__ import annotations

import base64
import binascii
import io
import re
from collections.abc import Sequence

import numpy as np

from frep.shape import Shape
from slicer.preview.render import render_shape
from slicer.preview.stack import render_stack
from slicer.preview.zbuffer import render_mesh
from slicer.sample.layers import LayerStack
from slicer.settings.fdm import MAX_THUMBNAIL

__all__ = ["read_thumbnails", "thumbnail_block", "thumbnail_png"]

#: Base64 characters per comment line, as PrusaSlicer writes them (printers expect short lines).
LINE = 78
_BEGIN = re.compile(r";\s*thumbnail begin (\d+)x(\d+) (\d+)\s*$")


def thumbnail_png(shape: Shape, width: int, height: int,
                  layers: LayerStack | None = None) -> bytes:
    """PNG bytes of an iso view of ``shape``, ``width x height``, transparent background.

    A mesh is drawn from its triangles (a z-buffer); a function from the
    ``layers`` it was sliced into when given (they find the surface, the
    function places it: :func:`~slicer.preview.stack.render_stack`), else by
    ray marching; all with the same camera, light and colours.
    """
    # Small images need more rays per pixel to read as a shape rather than noise.
    ss = 4 if max(width, height) <= 64 else 2
    mesh = getattr(shape, "mesh", None)  # a MeshShape's triangles (trimesh.Trimesh)
    if mesh is not None:
        repair = getattr(shape, "repair", None)
        closed = repair is not None and repair.watertight and repair.winding_consistent
        img = render_mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces),
                          width, height, "iso", supersample=ss, margin=0.04,
                          closed=closed).image
    elif layers is not None and layers.layers:
        img = render_stack(shape, layers, width, height, "iso", supersample=ss,
                           margin=0.04).image
    else:
        img = render_shape(shape, width, height, "iso", bed=None, plate=False, shadows=False,
                           supersample=ss, margin=0.04).image
    buf = io.BytesIO()
    # zlib level 6 (the default): 1.7 ms for a 220x124 thumbnail against 7.4 ms with
    # optimize, for 4 % more bytes (6,882 against 6,639).
    img.save(buf, format="PNG")
    return buf.getvalue()


def thumbnail_block(shape: Shape, sizes: Sequence[tuple[int, int]],
                    layers: LayerStack | None = None) -> str:
    """G-code comments holding one PNG thumbnail per size (PrusaSlicer's format).

    Each is ``; thumbnail begin WxH LEN``, the base64 text (LEN characters) in
    lines of at most 78, then ``; thumbnail end``, framed by ``;`` lines. Empty
    ``sizes`` give an empty string.

    Parameters
    ----------
    shape : Shape
        The model, in its own coordinates (only the view matters).
    sizes : sequence of (width, height) int
        Pixels; see :func:`parse_sizes`.
    layers : LayerStack, optional
        The layers ``shape`` was sliced into: a function is drawn from them
        (see :func:`thumbnail_png`).
    """
    out: list[str] = []
    for w, h in sizes:
        if not (1 <= w <= MAX_THUMBNAIL and 1 <= h <= MAX_THUMBNAIL):
            raise ValueError(f"thumbnail size {w}x{h}: each side must be 1..{MAX_THUMBNAIL} px")
        text = base64.b64encode(thumbnail_png(shape, w, h, layers)).decode("ascii")
        out.append(";")
        out.append(f"; thumbnail begin {w}x{h} {len(text)}")
        out.extend(f"; {text[i:i + LINE]}" for i in range(0, len(text), LINE))
        out.append("; thumbnail end")
        out.append(";")
    return "".join(line + "\n" for line in out)


def read_thumbnails(gcode: str) -> list[tuple[int, int, bytes]]:
    """The thumbnails in G-code text as ``(width, height, png_bytes)``, in file order.

    ValueError when a block is unterminated, or its length or base64 is wrong.
    """
    found: list[tuple[int, int, bytes]] = []
    lines = iter(gcode.splitlines())
    for line in lines:
        m = _BEGIN.match(line)
        if m is None:
            continue
        w, h, length = (int(g) for g in m.groups())
        chunks: list[str] = []
        for body in lines:
            if body.strip().startswith("; thumbnail end"):
                break
            chunks.append(body.lstrip(";").strip())
        else:
            raise ValueError(f"thumbnail {w}x{h} has no end line")
        text = "".join(chunks)
        if len(text) != length:
            raise ValueError(f"thumbnail {w}x{h}: {len(text)} base64 characters, header says "
                             f"{length}")
        try:
            found.append((w, h, base64.b64decode(text, validate=True)))
        except binascii.Error as exc:
            raise ValueError(f"thumbnail {w}x{h}: bad base64 ({exc})") from None
    return found
