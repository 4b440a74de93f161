"""Slicing a model for a test, and the toolpaths it gives: paths by layer and feature."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import shapely

from frep.shape import Shape
from slicer.pipeline import SliceResult, slice_model
from slicer.plan.toolpaths import Feature, LayerPlan, Path
from slicer.settings.fdm import Profile, apply_overrides, load_profile

#: Paths allowed outside the layer's regions: the skirt and brim, and support.
OUTSIDE = (Feature.SKIRT, Feature.SUPPORT, Feature.SUPPORT_INTERFACE)


def slice_with(shape: Shape, *sets: str, profile: str = "prusa-mk3s",
               ) -> tuple[Profile, SliceResult]:
    """``profile`` with ``sets`` applied, and ``shape`` sliced with it.

    No skirt (it would be in every first layer) and no thumbnails (no test here
    reads them; they take a render per slice).
    """
    prof = apply_overrides(load_profile(profile), ["skirt_loops=0", "thumbnails=''", *sets])
    return prof, slice_model(shape, prof)


def bed_centre(profile: Profile) -> tuple[float, float]:
    """Where the model's footprint is centred, mm."""
    return profile.machine.bed_x / 2, profile.machine.bed_y / 2


def layer_paths(plan: LayerPlan) -> list[Path]:
    """A layer's paths in print order: skirt and brim, support, then the islands."""
    return [*plan.skirt, *(p for isl in (*plan.support, *plan.islands) for p in isl.paths)]


def paths(result: SliceResult, *features: Feature) -> Iterator[tuple[int, Path]]:
    """(layer index, path) for the paths of ``features`` (all paths when none), bottom up."""
    for plan in result.toolpaths.layers:
        for p in layer_paths(plan):
            if not features or p.feature in features:
                yield plan.index, p


def points(found: list[tuple[int, Path]]) -> np.ndarray:
    """The points of the paths ``found`` by :func:`paths`, (n, 2)."""
    return np.vstack([p.points for _, p in found]).reshape(-1, 2)


def segments(path: Path) -> np.ndarray:
    """The nozzle's moves along ``path`` as (n, 2, 2) start and end points.

    A closed path ends where it began; moves shorter than 10 nm are left out,
    as the G-code writer leaves them out.
    """
    pts = np.vstack((path.points, path.points[:1])) if path.closed else path.points
    seg = np.stack((pts[:-1], pts[1:]), axis=1)
    return seg[np.hypot(*(seg[:, 1] - seg[:, 0]).T) >= 1e-5]


def assert_inside(result: SliceResult, tol: float = 0.02,
                  exempt: tuple[Feature, ...] = OUTSIDE) -> None:
    """Every point of every path lies on its layer's regions grown by ``tol`` (mm),
    but for the features in ``exempt``."""
    for plan in result.toolpaths.layers:
        area = shapely.union_all(list(result.layers.layers[plan.index].regions)).buffer(tol)
        shapely.prepare(area)
        for p in layer_paths(plan):
            if p.feature not in exempt:
                out = ~shapely.covers(area, shapely.points(p.points))
                assert not out.any(), (plan.index, p.feature, p.points[out][:3])
