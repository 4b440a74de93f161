"""The bead's flow model: the cross-section E is computed from gives the bead spacing."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from slicer.gcode import extrusion_per_mm
from slicer.plan.flow import bead_area, bead_spacing, width_for_spacing


@given(st.floats(0.2, 2.0), st.floats(0.02, 0.19))
def test_spacing_is_the_band_of_the_cross_section(width, height):
    # A band one spacing wide and one layer high holds the bead's cross-section.
    assert bead_spacing(width, height) * height == pytest.approx(bead_area(width, height))
    assert width_for_spacing(bead_spacing(width, height), height) == pytest.approx(width)


def test_e_comes_from_the_same_cross_section():
    w, h, d = 0.45, 0.2, 1.75
    assert extrusion_per_mm(w, h, d) == pytest.approx(bead_area(w, h) / (math.pi * d * d / 4))
    assert bead_spacing(w, h) == pytest.approx(0.40708, abs=1e-5)  # as PrusaSlicer spaces
