"""The named views of renders and thumbnails: the direction the camera looks along."""

from __future__ import annotations

__all__ = ["VIEWS"]

#: View name -> direction the camera looks along (into the scene).
VIEWS: dict[str, tuple[float, float, float]] = {
    "iso": (-1.0, 1.0, -1.0),   # from the front right, above: the three visible faces alike
    "front": (0.0, 1.0, 0.0),
    "top": (0.0, 0.0, -1.0),
}
