"""Outlines drawn after Escher: the flying bird of *Day and Night* and the *Reptiles* lizard.

Coordinates in mm, traced by hand as half outlines and mirrored about the x
axis; a shear ``y += g(x)`` (a bijection of the plane, so the outline stays
simple) gives the lizard its curled tail.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

__all__ = ["BIRD", "LIZARD", "SQUARE"]

Point = tuple[float, float]

# Top view, flying towards +x: beak, head, a swept wing with feathered trailing
# edge, body and a forked tail (upper half, beak to tail).
_BIRD_HALF: list[Point] = [
    (15.5, 1.2), (14.0, 2.4), (12.0, 3.0), (10.0, 2.6), (8.0, 3.4),
    (6.5, 6.0), (5.0, 10.0), (2.5, 14.0), (-1.0, 17.5), (-5.0, 20.5), (-8.0, 22.0),
    (-8.5, 20.0), (-6.5, 18.0), (-9.0, 17.0), (-7.5, 14.5), (-10.0, 13.5), (-8.5, 11.0),
    (-11.0, 10.0), (-9.5, 7.5), (-11.5, 6.5), (-10.5, 3.5), (-13.0, 3.0),
    (-17.0, 5.5), (-18.0, 3.6), (-20.5, 4.0), (-19.5, 1.8),
]

# Top view, snout towards +x: head with eye bulges, front leg splayed forward
# with three toes, body, hind leg with three toes, tapering tail (upper half).
_LIZARD_HALF: list[Point] = [
    (36.0, 2.5), (33.0, 4.2), (29.0, 4.8), (26.0, 3.6), (22.0, 4.2),
    (20.0, 6.0), (22.0, 10.0), (25.0, 13.0), (28.5, 14.0), (25.5, 14.6), (26.5, 18.0),
    (24.0, 15.5), (21.5, 17.5), (21.5, 13.0), (18.0, 9.0), (16.0, 5.5),
    (10.0, 6.5), (2.0, 6.8), (-6.0, 6.0),
    (-8.0, 8.5), (-6.0, 13.0), (-4.5, 16.0), (-1.0, 17.0), (-4.0, 17.8), (-2.5, 21.0),
    (-5.5, 18.5), (-7.5, 20.5), (-7.5, 17.0), (-10.5, 12.0), (-12.0, 7.5), (-13.0, 5.0),
    (-18.0, 4.0), (-25.0, 3.0), (-32.0, 2.0), (-38.0, 1.2),
]


def _mirrored(nose: Point, half: Sequence[Point], tail: Point) -> list[Point]:
    lower = [(x, -y) for x, y in reversed(half)]
    return [nose, *half, tail, *lower]


def _sheared(points: Sequence[Point], g: Callable[[float], float]) -> list[Point]:
    return [(x, y + g(x)) for x, y in points]


def _tail_curl(x: float) -> float:
    # Tail curls sideways, head turns slightly the other way.
    if x < -10.0:
        return 9.0 * ((-10.0 - x) / 34.0) ** 2
    if x > 24.0:
        return -2.5 * ((x - 24.0) / 14.0) ** 2
    return 0.0


BIRD: list[Point] = _mirrored((18.0, 0.0), _BIRD_HALF, (-21.5, 0.0))
LIZARD: list[Point] = _sheared(_mirrored((38.0, 0.0), _LIZARD_HALF, (-44.0, 0.0)), _tail_curl)
SQUARE: list[Point] = [(-13.0, -13.0), (13.0, -13.0), (13.0, 13.0), (-13.0, 13.0)]
