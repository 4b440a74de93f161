"""Adaptive layer heights: thin where the surface is shallow, thick where it is steep.

Each layer is printed as its mid-height section with vertical sides, so where
the surface has unit normal ``n`` the printed step stands off it by about
``|n_z| h / 2`` (a layer ``h`` thick). Layers are chosen bottom up so that this
*cusp* stays within ``cusp_height`` everywhere: a layer of height ``h`` may
span a stretch of the model only if ``h |n_z| / 2 <= cusp_height`` for the
flattest-lying (largest ``|n_z|``) surface point in it.

How the slope is known (:func:`slope_profile`): the model's z range is probed
at ``layer_height_min`` steps. At each probe height the section is cut at a
coarse pitch; its boundary vertices lie on the surface (crossings refined along
the lattice edges), and the exact normal there comes from the field's symbolic
gradient. Between two probes the sections' Hausdorff distance ``d`` bounds the
slope from below (the surface must move ``d`` sideways within the step, so
somewhere ``|n_z| >= d / sqrt(d^2 + step^2)``), which catches ledges and
shallow features whose edges no probe's boundary passes over: anything at
least a step tall crosses a probe, so thin shelves are seen, though a feature
lying wholly between two probes (thinner than ``layer_height_min``) is
not. Meshes use their facet normals instead: every facet crossing a step
counts, except horizontal facets on the model's very top and bottom, which the
first and last layers meet exactly.

Heights then go through a top-down pass so neighbouring layers differ by at
most ``layer_height_ratio`` (a thin layer ahead makes the ones below it thin in
time); the last layer ends exactly at the model's top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from frep.box import Box
from frep.eval_array import evaluate_xyz
from frep.gradient import gradient
from frep.shape import Shape
from frep.tape import Tape, compile_expr
from slicer.parallel import forked_map
from slicer.sample.plane import SelfSectioning
from slicer.sample.section import SIMPLIFY, section

__all__ = ["AdaptiveLayers", "SlopeProfile", "adaptive_tops", "choose_heights", "slope_profile"]

#: Heights are multiples of at most this fraction of ``layer_height_min`` (the top-down
#: pass works on that grid; see :func:`_grid_step`).
GRID_FRACTION = 0.1

#: Probe pitch (mm) across each probe section: coarse, since its boundary vertices
#: are refined onto the surface anyway.
PROBE_PITCH = 0.4


@dataclass(frozen=True)
class AdaptiveLayers:
    """What bounds adaptive layers: thinnest and thickest (mm), the allowed cusp (mm),
    and the largest height ratio of neighbouring layers."""

    min_height: float
    max_height: float
    cusp: float
    ratio: float


@dataclass(frozen=True)
class SlopeProfile:
    """The largest ``|n_z|`` of the surface in each step ``[z0 + k step, z0 + (k+1) step]``
    (model coordinates, mm)."""

    z0: float
    step: float
    nz: np.ndarray  # (n,) in 0..1

    def max_over(self, lo: float, hi: float) -> float:
        """The largest ``|n_z|`` between heights ``lo`` and ``hi``."""
        k0 = max(0, int(math.floor((lo - self.z0) / self.step + 1e-9)))
        k1 = min(len(self.nz), int(math.ceil((hi - self.z0) / self.step - 1e-9)))
        return float(self.nz[k0:k1].max()) if k1 > k0 else 0.0


def slope_profile(shape: Shape, bbox: Box, zmin: float, zmax: float, step: float) -> SlopeProfile:
    """The largest ``|n_z|`` of the surface per ``step`` of height between ``zmin`` and
    ``zmax`` (model coordinates): facet normals for a mesh, the field's gradient otherwise."""
    n = max(1, math.ceil((zmax - zmin) / step - 1e-9))
    step = (zmax - zmin) / n
    if isinstance(shape, SelfSectioning) and hasattr(shape, "mesh"):
        return SlopeProfile(zmin, step, _mesh_nz(shape.mesh, zmin, zmax, n))
    return SlopeProfile(zmin, step, _field_nz(shape, bbox, zmin, step, n))


def _mesh_nz(mesh: object, zmin: float, zmax: float, n: int) -> np.ndarray:
    """Per step, the largest ``|n_z|`` of the facets that cross it."""
    tri = np.asarray(mesh.triangles, dtype=np.float64)  # type: ignore[attr-defined]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normals, axis=1)
    ok = length > 0
    nz = np.abs(normals[ok, 2]) / length[ok]
    lo, hi = tri[ok, :, 2].min(axis=1), tri[ok, :, 2].max(axis=1)
    flat = hi - lo < 1e-6
    span = (zmax - zmin) * 1e-6
    # The top and bottom faces are met by the first and last layers' ends.
    ends = flat & ((lo <= zmin + span) | (hi >= zmax - span))
    step = (zmax - zmin) / n
    k0 = np.clip(np.floor((lo - zmin) / step + 1e-9).astype(np.int64), 0, n - 1)
    k1 = np.clip(np.ceil((hi - zmin) / step - 1e-9).astype(np.int64) - 1, 0, n - 1)
    k0, k1, nz = k0[~ends], np.maximum(k0, k1)[~ends], nz[~ends]
    counts = k1 - k0 + 1  # the steps each facet crosses, one entry per step
    first = np.repeat(np.cumsum(counts) - counts, counts)
    steps = np.repeat(k0, counts) + np.arange(int(counts.sum())) - first
    out = np.zeros(n)
    np.maximum.at(out, steps, np.repeat(nz, counts))
    return out


def _gradient_tapes(shape: Shape) -> tuple[Tape, Tape, Tape] | None:
    try:
        return tuple(compile_expr(g) for g in gradient(shape.field))  # type: ignore[return-value]
    except TypeError:
        return None  # a node without a derivative (Python code): finite differences


def _normal_z(shape: Shape, tapes: tuple[Tape, Tape, Tape] | None, xy: np.ndarray,
              z: float) -> np.ndarray:
    """``|n_z|`` of the surface at points ``xy`` (k, 2) of the plane ``z``."""
    x, y = xy[:, 0].copy(), xy[:, 1].copy()
    zz = np.full(len(x), z)

    def grad(x: np.ndarray, y: np.ndarray, zz: np.ndarray) -> np.ndarray:
        if tapes is not None:
            return np.stack([evaluate_xyz(t, x, y, zz) for t in tapes])
        e = 1e-4
        return np.stack([(evaluate_xyz(shape.tape, x + dx, y + dy, zz + dz)
                          - evaluate_xyz(shape.tape, x - dx, y - dy, zz - dz)) / (2 * e)
                         for dx, dy, dz in ((e, 0, 0), (0, e, 0), (0, 0, e))])

    # One Newton step onto the surface in the plane: the crossings are refined to a
    # hundredth of the pitch, and next to an edge of a blended field the gradient
    # turns within that.
    g = grad(x, y, zz)
    f = evaluate_xyz(shape.tape, x, y, zz)
    flat = g[0] ** 2 + g[1] ** 2
    ok = np.isfinite(f) & (flat > 0)
    k = np.where(ok, f / np.where(ok, flat, 1.0), 0.0)
    g = grad(x - k * g[0], y - k * g[1], zz)
    norm = np.linalg.norm(g, axis=0)
    ok = np.isfinite(norm) & (norm > 0)
    return np.abs(g[2, ok]) / norm[ok]


def _probe(shape: Shape, bbox: Box, tapes: tuple[Tape, Tape, Tape] | None, z: float,
           pitch: float) -> tuple[float, list[np.ndarray]]:
    """The largest ``|n_z|`` on the boundary of the section at ``z``, and its rings."""
    rings = [np.asarray(r.coords)[:, :2] for p in section(shape, bbox, z, pitch)
             for r in (p.exterior, *p.interiors)]
    if not rings:
        return 0.0, []
    nz = _normal_z(shape, tapes, np.concatenate(rings), z)
    return (float(nz.max()) if nz.size else 0.0), rings


def _field_nz(shape: Shape, bbox: Box, zmin: float, step: float, n: int,
              workers: int | None = None) -> np.ndarray:
    """Per step, the largest ``|n_z|`` from gradients at the probe sections' boundaries
    and from the sideways shift of the boundary between neighbouring probes."""
    tapes = _gradient_tapes(shape)
    _ = shape.tape  # compiled once, before the probes are forked
    pitch = min(PROBE_PITCH, max(bbox.hi[0] - bbox.lo[0], bbox.hi[1] - bbox.lo[1]) / 16)
    # The end probes sit half a step inside the model's extent: there is a section,
    # and its boundary is clear of the edges where a blended field's gradient turns.
    zs = [min(max(zmin + k * step, zmin + 0.5 * step), zmin + (n - 0.5) * step)
          for k in range(n + 1)]
    probes = list(forked_map(lambda z: _probe(shape, bbox, tapes, z, pitch), zs,
                             workers=workers))
    at_level = np.array([nz for nz, _ in probes])
    bounds = [shapely.MultiLineString(rings) if rings else None for _, rings in probes]
    out = np.maximum(at_level[:-1], at_level[1:])
    for k in range(n):
        a, b = bounds[k], bounds[k + 1]
        if a is None or b is None:
            continue  # a cap: the gradients at its one probe say how it lies
        # Less the sections' own error (thinning, refined crossings) on each side.
        d = max(0.0, shapely.hausdorff_distance(a, b) - 2 * (SIMPLIFY + 0.01 * pitch))
        out[k] = max(out[k], d / math.hypot(d, step))
    return out


def _grid_step(spec: AdaptiveLayers) -> float:
    """The grid step (mm) heights are multiples of: ``min_height / k`` for the least ``k``
    from ``1 / GRID_FRACTION`` up to 10 times that which makes ``max_height`` a multiple
    too (0.005 mm for 0.07 and 0.3), else ``GRID_FRACTION * min_height``."""
    k0 = round(1 / GRID_FRACTION)
    for k in range(k0, 10 * k0 + 1):
        steps = spec.max_height * k / spec.min_height
        if abs(steps - round(steps)) < 1e-6:
            return spec.min_height / k
    return GRID_FRACTION * spec.min_height


def choose_heights(profile: SlopeProfile, spec: AdaptiveLayers, start: float, end: float,
                   first: float) -> list[float]:
    """Heights of the layers from ``start`` to ``end`` (model mm) that keep the cusp within
    ``spec``, bottom up; ``first`` is the height of the layer just below ``start``.

    A top-down pass on a grid of at most ``GRID_FRACTION * min_height`` finds, for every
    height on the grid, the thickest layer that may start there and still leave
    the layers above within ``spec.ratio`` of each other; the bottom-up pass then
    takes the thickest allowed layer, at most ``ratio`` times the one below. The
    last layer ends exactly at ``end``: what is left is split in two rather than
    leave a sliver, so the top two layers may be down to half ``min_height``
    thick, and the last alone may break the ratio.
    """
    span = end - start
    if span <= 1e-9:
        return []
    delta = _grid_step(spec)
    m = math.ceil(span / delta - 1e-9)
    lo = max(1, round(spec.min_height / delta))
    hi = max(lo, math.floor(spec.max_height / delta + 1e-9))
    cusp_cap = _cusp_caps(profile, spec, start, end, delta, m, lo, hi)
    cap = np.zeros(m + hi + 1, dtype=np.int64)
    cap[m:] = hi  # past the top: no constraint
    for j in range(m - 1, -1, -1):
        c = int(cusp_cap[j])
        while c > lo and c > spec.ratio * cap[min(j + c, m)] + 1e-9:
            c -= 1
        cap[j] = c
    heights: list[float] = []
    j, prev = 0, first
    while j < m:
        c = int(cap[j])
        c = max(lo, min(c, math.floor(spec.ratio * prev / delta + 1e-9)))
        left = m - j
        if left <= c:
            c = left  # the last layer: it ends at the top
        elif left - c < lo:
            # No sliver at the top: the rest in two even layers, each within the cap
            # (they may be as thin as half the thinnest layer).
            c = math.ceil(left / 2)
        heights.append(c * delta)
        prev = c * delta
        j += c
    heights[-1] -= m * delta - span  # the grid's overshoot, under one grid step
    return heights


def _cusp_caps(profile: SlopeProfile, spec: AdaptiveLayers, start: float, end: float,
               delta: float, m: int, lo: int, hi: int) -> np.ndarray:
    """For each grid height ``start + j delta``, the thickest layer (in grid steps,
    ``lo`` to ``hi``) starting there whose flattest-lying surface keeps the cusp."""
    out = np.empty(m, dtype=np.int64)
    nz, z0, step = profile.nz, profile.z0, profile.step
    for j in range(m):
        z = start + j * delta
        k = max(0, int(math.floor((z - z0) / step + 1e-9)))
        c, worst = hi, 0.0
        # Bins are taken in order while the layer still reaches into them; each can
        # only lower the cap.
        while k < len(nz) and z0 + k * step < min(z + c * delta, end) - 1e-12:
            worst = max(worst, float(nz[k]))
            if worst > 0:
                c = min(c, math.floor(2.0 * spec.cusp / (worst * delta) + 1e-9))
            if c <= lo:
                c = lo
                break
            k += 1
        out[j] = max(lo, c)
    return out


def adaptive_tops(shape: Shape, bbox: Box, zmin: float, zmax: float, spec: AdaptiveLayers,
                  first: float) -> tuple[list[float], list[float]]:
    """Top (above ``zmin``) and thickness of every layer of ``shape`` between ``zmin`` and
    ``zmax`` (model mm): layer 0 is ``first`` thick, the rest adaptive."""
    height = zmax - zmin
    if height <= first + 1e-9:
        return [first], [first]
    profile = slope_profile(shape, bbox, zmin, zmax, spec.min_height)
    rest = choose_heights(profile, spec, zmin + first, zmax, first)
    heights = [first, *rest]
    tops = np.cumsum(heights)
    tops[-1] = height  # exactly the top, without the sum's rounding
    return [float(t) for t in tops], [float(h) for h in heights]
