"""Models that the toolpath tests and the G-code tests both slice."""

from __future__ import annotations

import frep
from frep.shape import Shape


def tee() -> Shape:
    """A 4 mm post, 6 mm tall, carrying 20 mm arms (2 mm thick) from z = 6: support
    belongs under the arms only."""
    return frep.box((4, 4, 6), (0, 0, 3)) | frep.box((20, 4, 2), (0, 0, 7))


def bridge_deck() -> Shape:
    """Two pillars 14 mm apart, 5 mm tall, under a 1.4 mm deck: its first layer bridges."""
    pillars = frep.box((3, 10, 5), (-8.5, 0, 2.5)) | frep.box((3, 10, 5), (8.5, 0, 2.5))
    return pillars | frep.box((20, 10, 1.4), (0, 0, 5.7))
