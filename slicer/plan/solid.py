"""Top and bottom skins as thicknesses, for layers of varying height."""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["solid_counts"]


def solid_counts(tops: Sequence[float], heights: Sequence[float], i: int, top: float,
                 bottom: float) -> tuple[int, int]:
    """How many layers above and below layer ``i`` its top and bottom skins look at, when
    the skins are ``top`` and ``bottom`` mm thick and layers vary in height.

    Above: every layer whose bottom lies less than ``top`` above layer ``i``'s top;
    below: every layer whose top lies less than ``bottom`` below layer ``i``'s bottom.
    Counts run past the stack's ends where the thickness does (those layers are
    empty, so the skin is solid there). Uniform layers give ``top / h`` and ``bottom / h``.
    """
    eps = 1e-6
    up = 0
    while up < 1 + math.ceil(top / max(min(heights), 1e-3)) and \
            (tops[i + up] if i + up < len(tops) else math.inf) < tops[i] + top - eps:
        up += 1
    floor = tops[i] - heights[i]
    down = 0
    while i - down - 1 >= -1 and (tops[i - down - 1] if i - down - 1 >= 0 else 0.0) > \
            floor - bottom + eps:  # layer -1 is the bed, its top z = 0
        down += 1
    return up, down
