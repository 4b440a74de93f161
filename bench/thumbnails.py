"""G-code thumbnails of every gallery model, ray marched and from the layers, in one process.

    python bench/thumbnails.py [--repeat N] [MODEL ...]

Each model is sliced as ``bench/peers.py`` slices it (prusa-mk3s, 0.2 mm layers;
not timed), then its thumbnails at the profile's sizes are made both ways, as
``slice_model`` would make them: ``marched`` is the interval ray marcher on a
fresh shape (its interval box included, as a slice pays it once), ``layers``
the layer route (best of ``--repeat``). Times are CPU seconds of this process
(user and system), so a loaded machine inflates them less than wall time. The
``ratio`` is marched over layers. ``mean |d|`` and ``>32`` compare the two
pictures at each size with the camera framing the same box: the mean absolute
difference of premultiplied RGB (0..255) and the share of pixels off by more
than 32.
"""

from __future__ import annotations

import argparse

import numpy as np
from peers import FREPSLICE_SETTINGS, cpu_seconds

from frep import gallery, jit
from frep.shape import Shape
from slicer.preview.render import render_shape
from slicer.preview.stack import render_stack, stack_box
from slicer.preview.thumbnails import thumbnail_block
from slicer.sample.layers import LayerStack, slice_layers
from slicer.settings.fdm import Profile, apply_overrides, load_profile, parse_sizes


def difference(shape: Shape, layers: LayerStack, w: int, h: int) -> tuple[float, float]:
    """Mean |premultiplied RGB| difference of the two routes at ``w x h`` and the share of
    pixels off by more than 32, the camera framing the stack's box in both."""
    ss = 4 if max(w, h) <= 64 else 2
    new = render_stack(shape, layers, w, h, "iso", supersample=ss, margin=0.04)
    old = render_shape(shape, w, h, "iso", bed=None, plate=False, shadows=False, supersample=ss,
                       margin=0.04, frame=stack_box(layers))
    a, b = (np.asarray(x.image).astype(float) for x in (new, old))
    diff = np.abs(a[..., :3] * a[..., 3:] - b[..., :3] * b[..., 3:]).max(axis=2) / 255
    return float(diff.mean()), float((diff > 32).mean())


def measure(name: str, profile: Profile, repeat: int) -> str:
    """One table row: layers, both routes' CPU seconds, their ratio and the differences."""
    m = profile.machine
    sizes = parse_sizes(profile.gcode.thumbnails)
    shape = gallery.get(name).build()
    layers = slice_layers(shape, layer_height=profile.print.layer_height,
                          pitch=profile.print.resolution, bed=(m.bed_x, m.bed_y, m.max_z),
                          first_layer_height=profile.print.first_layer_height)
    fresh = gallery.get(name).build()  # the interval box is cached per shape
    t0 = cpu_seconds()
    thumbnail_block(fresh, sizes)
    marched = cpu_seconds() - t0
    best = float("inf")
    for _ in range(repeat):
        t0 = cpu_seconds()
        thumbnail_block(shape, sizes, layers)
        best = min(best, cpu_seconds() - t0)
    cells = []
    for w, h in sizes:
        mean, off = difference(shape, layers, w, h)
        cells.append(f"{mean:5.2f} {100 * off:5.2f}%")
    return (f"{name:<22} {len(layers.layers):>6} {marched:8.3f} {best:7.3f} "
            f"{marched / best:6.1f}  " + "  ".join(cells))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, metavar="N",
                    help="runs of the layer route per model; the best is shown")
    ap.add_argument("models", nargs="*", default=gallery.names(files=False))
    args = ap.parse_args()
    profile = apply_overrides(load_profile("prusa-mk3s"), FREPSLICE_SETTINGS)
    if jit.AVAILABLE and jit.enabled():
        jit.prepare()  # load the compiled kernels before any timing
    sizes = parse_sizes(profile.gcode.thumbnails)
    print(f"prusa-mk3s thumbnails {profile.gcode.thumbnails}; CPU seconds for all sizes; "
          f"numba {'on' if jit.enabled() else 'off'}")
    print(f"{'model':<22} {'layers':>6} {'marched':>8} {'layers':>7} {'ratio':>6}  "
          + "  ".join(f"{f'{w}x{h} mean|d| >32':>19}" for w, h in sizes))
    for name in args.models:
        print(measure(name, profile, max(1, args.repeat)), flush=True)


if __name__ == "__main__":
    main()
