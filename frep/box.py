"""Axis-aligned bounding boxes in millimetres."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["MAX_COORDINATE", "Box"]

MAX_COORDINATE = 1e9
"""Largest coordinate (mm, 1000 km) of a box: beyond it a float holds no useful
fraction of a millimetre, and sample counts overflow integers."""


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box ``[lo, hi]``; each a 3-tuple of millimetres.

    Corners must be finite and within :data:`MAX_COORDINATE`; ValueError otherwise.
    """

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def __post_init__(self) -> None:
        if len(self.lo) != 3 or len(self.hi) != 3:
            raise ValueError("a box needs three coordinates for each corner")
        if not all(abs(v) <= MAX_COORDINATE for v in (*self.lo, *self.hi)):  # NaN fails too
            raise ValueError(f"box corners must be finite numbers within "
                             f"±{MAX_COORDINATE:g} mm, got {self.lo} .. {self.hi}")
        if any(not (a <= b) for a, b in zip(self.lo, self.hi, strict=True)):
            raise ValueError(f"box corners out of order: {self.lo} > {self.hi}")

    @classmethod
    def of(cls, lo: Sequence[float], hi: Sequence[float]) -> Box:
        """Build a box from any two sequences of three numbers."""
        return cls(tuple(float(v) for v in lo), tuple(float(v) for v in hi))  # type: ignore[arg-type]

    @classmethod
    def from_points(cls, points: np.ndarray) -> Box:
        """The smallest box holding ``points`` of shape (n, 3)."""
        pts = np.asarray(points, dtype=float)
        return cls.of(pts.min(axis=0), pts.max(axis=0))

    @property
    def size(self) -> tuple[float, float, float]:
        """Edge lengths in x, y, z."""
        return tuple(h - l for l, h in zip(self.lo, self.hi, strict=True))  # type: ignore[return-value]

    @property
    def center(self) -> tuple[float, float, float]:
        """The box's centre."""
        return tuple((l + h) / 2 for l, h in zip(self.lo, self.hi, strict=True))  # type: ignore[return-value]

    def corners(self) -> np.ndarray:
        """The eight corners, shape (8, 3)."""
        lo, hi = self.lo, self.hi
        return np.array(
            [[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
             for i in (0, 1) for j in (0, 1) for k in (0, 1)],
            dtype=float,
        )

    def union(self, other: Box) -> Box:
        """The smallest box holding both."""
        return Box.of(np.minimum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    def intersection(self, other: Box) -> Box | None:
        """The overlap, or None when the boxes are disjoint."""
        lo = np.maximum(self.lo, other.lo)
        hi = np.minimum(self.hi, other.hi)
        if np.any(lo > hi):
            return None
        return Box.of(lo, hi)

    def expanded(self, margin: float) -> Box:
        """The box grown by ``margin`` on every side."""
        return Box.of(np.subtract(self.lo, margin), np.add(self.hi, margin))
