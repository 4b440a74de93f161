"""Adaptive layer heights against analytic cusps: spheres, cylinders, boxes, meshes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

import frep
from frep.mesh import from_trimesh
from slicer.sample.heights import AdaptiveLayers, SlopeProfile, adaptive_tops, choose_heights
from slicer.sample.layers import stream_layers

R = 10.0
SPEC = AdaptiveLayers(min_height=0.05, max_height=0.3, cusp=0.02, ratio=1.5)
BED = (250.0, 210.0, 210.0)


def _cusps(tops: list[float], heights: list[float], zmin: float) -> np.ndarray:
    """Each layer's largest distance from its printed side (the section at mid-height, a
    cylinder from the layer's bottom to its top) to the sphere of radius R."""
    out = []
    for top, h in zip(tops, heights, strict=True):
        a, b = zmin + top - h, zmin + top
        rho = math.sqrt(max(R * R - ((a + b) / 2) ** 2, 0.0))
        out.append(max(abs(math.hypot(rho, z) - R) for z in (a, b)))
    return np.array(out)


@pytest.fixture(scope="module", params=["function", "mesh"])
def sphere_layers(request):
    shape = frep.sphere(R) if request.param == "function" else \
        from_trimesh(trimesh.creation.icosphere(subdivisions=5, radius=R), "ball")
    tops, heights = adaptive_tops(shape, shape.bbox, -R, R, SPEC, 0.2)
    return request.param, tops, heights


def test_sphere_cusps_stay_within_the_bound(sphere_layers):
    kind, tops, heights = sphere_layers
    cusp = _cusps(tops, heights, -R)
    h = np.array(heights)
    mid = np.array(tops) - h / 2 - R
    nz = np.abs(mid) / R  # the sphere's normal at the layer's middle
    # Where the slope asks for less than the thinnest layer, that layer's own cusp.
    forced = 2 * SPEC.cusp / np.maximum(nz, 1e-9) < SPEC.min_height * 1.2
    limit = np.where(forced, np.maximum(SPEC.cusp, SPEC.min_height / 2), SPEC.cusp) * 1.05
    slack = 0.01 if kind == "mesh" else 0.0  # facets stand up to 0.01 mm off the ball
    assert np.all(cusp[1:] <= limit[1:] + slack), (cusp[1:] - limit[1:]).max()
    assert np.all(h[1:][~forced[1:]] > SPEC.min_height - 1e-9)


def test_sphere_layers_thin_at_the_poles_thick_at_the_equator(sphere_layers):
    _, tops, heights = sphere_layers
    h = np.array(heights)[1:]  # layer 0 has the first layer's height
    mid = np.array(tops)[1:] - h / 2 - R
    assert h[np.abs(mid) > 9.0].max() <= 0.06
    assert h[np.abs(mid) < 1.0].min() >= 0.29
    assert len(heights) < math.ceil((2 * R - 0.2) / 0.05) + 1
    assert abs(tops[-1] - 2 * R) < 1e-9
    ratio = h[1:] / h[:-1]
    assert ratio.max() <= SPEC.ratio + 1e-6 and ratio.min() >= 1 / SPEC.ratio - 1e-6


@pytest.mark.parametrize("model", ["function", "mesh"])
def test_a_vertical_cylinder_is_all_thickest_layers(model):
    height = 0.2 + 0.3 * 20
    shape = frep.cylinder(3.0, height) if model == "function" else \
        from_trimesh(trimesh.creation.cylinder(radius=3.0, height=height, sections=64), "can")
    lo = -height / 2
    tops, heights = adaptive_tops(shape, shape.bbox, lo, lo + height, SPEC, 0.2)
    assert heights[1:] == pytest.approx([0.3] * 20, abs=1e-9)
    assert tops[-1] == pytest.approx(height, abs=1e-12)


def test_a_box_ends_at_its_exact_top():
    stream = stream_layers(frep.box((6, 6, 10)), layer_height=0.2, pitch=0.05, bed=BED,
                           first_layer_height=0.2, adaptive=SPEC)
    assert stream.count == math.ceil((10 - 0.2) / 0.3) + 1
    assert stream.uniform_count == 50
    mids = np.array(stream.zs)
    heights = np.diff(np.concatenate([[0.0], 2 * mids[:1], mids[1:]]))
    steps = np.diff(mids)  # mid to mid: (h_i + h_i+1) / 2
    assert steps[1:-1] == pytest.approx([0.3] * (len(steps) - 2), abs=1e-9)
    last = 10.0 - 0.2 - 0.3 * (stream.count - 2)  # what is left for the top layer
    assert mids[-1] + last / 2 == pytest.approx(5.0, abs=2e-3)  # its top: the box's
    assert heights.size == stream.count


def test_a_thin_shelf_is_seen():
    """A plate with a shelf as thick as the thinnest layer (a step of the probes, so it
    crosses one), 3 mm wide, sticking out sideways: its flat top and bottom make the
    layers there thin."""
    z = 1.0171
    base = frep.box((8, 8, 2), center=(0, 0, 1))
    shelf = frep.box((3, 8, SPEC.min_height), center=(5.5, 0, z))
    shape = (base | shelf).bounded(((-5, -5, -1), (8, 5, 3)))
    tops, heights = adaptive_tops(shape, shape.bbox, 0.0, 2.0, SPEC, 0.2)
    near = [h for t, h in zip(tops, heights, strict=True) if t > z and t - h < z]
    assert near and max(near) <= SPEC.min_height + 1e-9
    assert max(heights[1:]) >= 0.2  # thick again away from it


def test_heights_hold_the_ratio_and_the_cusp_on_a_step_profile():
    nz = np.zeros(200)
    nz[120:124] = 1.0  # a flat at 6 mm: thinnest layers there, and a ramp down to them
    profile = SlopeProfile(0.0, 0.05, nz)
    heights = choose_heights(profile, SPEC, 0.0, 10.0, 0.2)
    h = np.array(heights)
    tops = np.cumsum(h)
    assert tops[-1] == pytest.approx(10.0)
    body = h[:-1]  # the top layer takes what is left
    assert (body[1:] / body[:-1]).max() <= SPEC.ratio + 1e-6
    assert (body[:-1] / body[1:]).max() <= SPEC.ratio + 1e-6
    at_flat = (tops > 6.05) & (tops - h < 6.15)
    assert h[at_flat].max() <= 0.05 + 1e-9
    assert h.max() == pytest.approx(0.3, rel=0.05)
