"""Support as the G-code lays it down, read back: under every steep overhang, clear of
the part by its gap, against the exact sections of a ball."""

from __future__ import annotations

import math

import numpy as np
import pytest

import frep
from slicer.plan.support import TOLERANCE
from tests.helpers.deposition import bands_of
from tests.helpers.slicing import bed_centre, slice_with

R = 10.0  # the ball's radius, mm; it stands on the bed, its centre at z = R
SUPPORT = ("Support", "Support interface")


@pytest.fixture(scope="module")
def ball():
    prof, result = slice_with(frep.sphere(R), "support_material=everywhere")
    return prof, bands_of(result.gcode.text(), prof.filament.diameter)


def _radius(z: float) -> float:
    """The ball's section radius at height ``z`` (mm), 0 outside it."""
    return math.sqrt(max(R * R - (z - R) ** 2, 0.0))


def _beads(layer, cx: float, cy: float, step: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Distance from the ball's axis (n,) of points every ``step`` mm along the layer's
    support beads, and each point's bead width (n,)."""
    rho, width = [], []
    for band in layer.bands:
        if band.category not in SUPPORT:
            continue
        pts = band.points
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            t = np.linspace(0.0, 1.0, max(2, math.ceil(math.dist(a, b) / step) + 1))
            p = a + (b - a) * t[:, None]
            rho.append(np.hypot(p[:, 0] - cx, p[:, 1] - cy))
            width.append(np.full(len(p), band.width))
    if not rho:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(rho), np.concatenate(width)


def test_support_beads_keep_their_gap_to_the_ball(ball):
    prof, layers = ball
    cx, cy = bed_centre(prof)
    p = prof.print
    gap = round(p.support_z_gap / p.layer_height)
    checked = 0
    for layer in layers:
        rho, width = _beads(layer, cx, cy)
        if not len(rho):
            continue
        mid = layer.z - layer.height / 2
        # Support keeps its gap to the part in every layer within the z gap.
        near = max(_radius(mid + i * p.layer_height) for i in range(-gap, gap + 1))
        edge = rho - width / 2  # the bead's edge nearest the ball
        assert edge.min() >= near + p.support_xy_gap - 0.03, (layer.z, edge.min() - near)
        checked += len(rho)
    assert checked > 1000


def test_every_steep_overhang_has_support_under_it(ball):
    """Every point of a layer's overhang steeper than ``support_angle`` has support under
    it: a support bead within a cell of the lines' grid, in the highest layer below the
    z gap where the point is clear of the part by the gaps, and halfway down from
    there to the bed."""
    prof, layers = ball
    cx, cy = bed_centre(prof)
    p = prof.print
    h = p.layer_height
    gap = round(p.support_z_gap / h)
    clear = p.support_xy_gap + p.extrusion_width / 2 + 2 * TOLERANCE + 0.05
    reach = math.tan(math.radians(p.support_angle)) * h
    by_top = {round(layer.z / h): layer for layer in layers}  # layer top / h
    ang = np.linspace(0, 2 * np.pi, 121)[:-1]
    tested = 0
    for j in sorted(by_top):
        below, here = _radius((j - 1.5) * h), _radius((j - 0.5) * h)
        if j < 2 or here - below <= reach or (j - 0.5) * h >= R:
            continue  # not an overhang beyond the angle (the ball's top half has none)
        # Support ends where the ball turns less steep than the angle, and rings
        # narrower than a line are not printed: points a line inside that.
        edge = R * math.sin(math.radians(p.support_angle)) - p.extrusion_width
        for rho in (r for r in (below + reach + 0.05, here - 0.05) if r <= edge):
            # The highest support layer whose part, within the z gap, is clear of rho.
            k = max((k for k in range(1, j - gap)
                     if max(_radius((k + i - 0.5) * h) for i in range(-gap, gap + 1))
                     + clear <= rho), default=None)
            if k is None:
                continue  # too near the bed for support to stand under it
            q = np.column_stack((cx + rho * np.cos(ang), cy + rho * np.sin(ang)))
            for layer in {k, max(1, k // 2)}:
                lines = [b.points for b in by_top[layer].bands if b.category in SUPPORT]
                assert lines, (j, rho, layer)
                d = np.min([_to_polyline(q, pts) for pts in lines], axis=0)
                # Within a grid cell's diagonal: the rows cross the ball's narrow
                # rings of support at a slant, so a point between two rows can lie
                # past both rows' ends. Without support under it, the nearest bead
                # is across the ball (12 mm or more).
                assert d.max() <= math.sqrt(2) * p.support_spacing + 0.1, (j, rho, layer)
                tested += 1
    assert tested >= 20


def _to_polyline(q: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance from each point of ``q`` (n, 2) to the polyline ``pts`` (m, 2): (n,)."""
    a, b = pts[:-1], pts[1:]
    ab = b - a
    t = np.clip(np.einsum("nmk,mk->nm", q[:, None, :] - a[None], ab)
                / np.maximum(np.einsum("mk,mk->m", ab, ab), 1e-12), 0.0, 1.0)
    foot = a[None] + t[..., None] * ab[None]
    return np.hypot(*(q[:, None, :] - foot).transpose(2, 0, 1)).min(axis=1)
