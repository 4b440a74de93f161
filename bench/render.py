"""Render timings: the sphere and the largest gallery models at 400 px, with and without shadows.

Run by hand: ``python bench/render.py``. Prints seconds per render and the ratio of
interval segment tests to rays, measured in this run.
"""

from __future__ import annotations

import time

from frep import gallery
from slicer.preview import raymarch
from slicer.preview.render import render_shape
from slicer.preview.thumbnails import thumbnail_block


def _timed(fn):  # type: ignore[no-untyped-def]
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def main() -> None:
    calls = {"n": 0, "boxes": 0}
    inner = raymarch.interval_sign

    def counting(prog, *box):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        calls["boxes"] += len(box[0])
        return inner(prog, *box)

    raymarch.interval_sign = counting  # type: ignore[assignment]
    render_shape(gallery.get("sphere").build(), 32)  # compile once (JIT backends), untimed
    print(f"{'model':16} {'shadows':>7} {'seconds':>8} {'boxes/ray':>9} {'steps':>6}")
    for name in ("sphere", "torus", "sphere-spirals", "rind"):
        shape = gallery.get(name).build()
        for shadows in (False, True):
            calls.update(n=0, boxes=0)
            _, dt = _timed(lambda: render_shape(shape, 400, shadows=shadows))
            rays = (400 * 2) ** 2
            print(f"{name:16} {str(shadows):>7} {dt:8.2f} {calls['boxes'] / rays:9.2f} "
                  f"{calls['n']:6d}")
    _, dt = _timed(lambda: thumbnail_block(gallery.get("rind").build(), [(16, 16), (220, 124)]))
    print(f"thumbnails 16x16 + 220x124 of rind: {dt:.2f} s")


if __name__ == "__main__":
    main()
