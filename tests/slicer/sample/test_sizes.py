"""Coarse layer sizes ahead of slicing, and the remaining time they give M73 in a stream."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import frep
from slicer.gcode import stream_gcode
from slicer.pipeline import layer_weights, slice_model, stream_program
from slicer.plan.planner import iter_plans
from slicer.sample.layers import slice_layers, stream_layers
from slicer.sample.sizes import layer_sizes
from slicer.settings.fdm import apply_overrides, load_profile

_M73 = re.compile(r"^M73 P\d+ R(\d+)", re.M)


def test_sizes_of_a_ball_are_its_discs():
    r = 10.0
    shape = frep.sphere(r)
    zs = np.linspace(-9.5, 9.5, 39)
    sizes = layer_sizes(shape, shape.bbox, zs)
    rho = np.sqrt(r * r - zs * zs)
    wide = rho > 4  # a coarse grid (48 samples across) sees big discs well
    assert sizes[wide, 0] == pytest.approx(math.pi * rho[wide] ** 2, rel=0.06)
    assert sizes[wide, 1] == pytest.approx(2 * math.pi * rho[wide], rel=0.08)


def test_weights_follow_the_layers_to_come():
    """A cone's layers shrink upwards: with its sizes the time left falls faster than the
    count of layers left, and closer to the whole program's own remaining time."""
    prof = apply_overrides(load_profile("prusa-mk3s"), ["thumbnails=''"])
    shape = frep.cone(12.0, 16.0)
    m = prof.machine
    stack = slice_layers(shape, layer_height=0.2, pitch=0.05, bed=(m.bed_x, m.bed_y, m.max_z))
    stream = stream_layers(shape, layer_height=0.2, pitch=0.05,
                           bed=(m.bed_x, m.bed_y, m.max_z))
    weights = layer_weights(stream.sizes(), prof)
    n = len(stack.layers)
    assert len(weights) == n

    def remaining(w):
        text = "".join(stream_gcode(iter_plans(stack.layers, n, prof.print), n, prof,
                                    weights=w))
        return np.array([int(x) for x in _M73.findall(text)])

    exact = np.array([int(x) for x in _M73.findall(slice_model(shape, prof).gcode.text())])
    guessed, counted = remaining(weights), remaining(None)
    k = min(len(exact), len(guessed), len(counted))
    err_guessed = np.abs(guessed[1:k] - exact[1:k]).mean()
    err_counted = np.abs(counted[1:k] - exact[1:k]).mean()
    assert err_guessed < err_counted


def test_a_stream_looks_ahead_at_its_layers():
    prof = load_profile("prusa-mk3s")
    m = prof.machine
    stream = stream_layers(frep.sphere(5.0), layer_height=0.2, pitch=0.05,
                           bed=(m.bed_x, m.bed_y, m.max_z))
    sizes = stream.sizes()
    assert sizes.shape == (stream.count, 2) and sizes[:, 0].max() > 0
    assert list(stream_program(frep.sphere(2.0), apply_overrides(prof, ["thumbnails=''"])))
