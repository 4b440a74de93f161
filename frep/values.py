"""What a field value says about a point: the inside predicate and the rule for NaN and inf.

A point is **inside** where the field is a finite number ``>= 0``. A value that is
not a finite number (NaN, as from ``inf - inf`` or ``sqrt(-1)``; ``+inf`` or
``-inf``, as from an overflow) says nothing about the solid and counts as
**outside**, like a point where a HyperFun program reports a runtime error. Every
consumer reads the field this way: slicing, rendering, layer bitmaps, mesh
export, and the interval evaluators, whose bounds prove a box outside when no
point of it can give a finite value.

>>> import numpy as np
>>> inside(np.array([1.0, 0.0, -1.0, np.nan, np.inf, -np.inf])).tolist()
[True, True, False, False, False, False]
>>> finite_field(np.array([2.0, np.nan, np.inf])).tolist()
[2.0, -1.0, -1.0]
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["OUTSIDE", "finite_field", "inside"]

OUTSIDE = -1.0
"""The value a non-finite field value is read as: outside, and finite for arithmetic."""


def inside(values: Any) -> np.ndarray:
    """The one inside predicate: finite and ``>= 0`` (bool array of the values' shape)."""
    v = np.asarray(values, dtype=np.float64)
    return np.isfinite(v) & (v >= 0)


def finite_field(values: Any) -> np.ndarray:
    """The values as consumers read them: each NaN or infinity replaced by :data:`OUTSIDE`.

    Returns a new float64 array; finite values are unchanged, so the sign of every
    value agrees with :func:`inside`.
    """
    v = np.asarray(values, dtype=np.float64)
    return np.where(np.isfinite(v), v, OUTSIDE)
