"""Layers of a prism made once: which heights share the profile's section, and the spreading."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import TypeVar

import numpy as np

from frep.eval_array import evaluate_xyz
from frep.expr import Expr
from frep.prism import split_prism
from frep.shape import Shape
from frep.tape import compile_expr
from slicer.sample.plane import SelfSectioning

__all__ = ["items", "profile_layers", "profile_shape", "spread"]

R = TypeVar("R")


def profile_layers(shape: Shape, zs: list[float]) -> list[bool]:
    """Which heights ``zs`` (model mm) cut ``shape`` where it is a prism strictly inside
    its caps (:func:`frep.prism.split_prism`): there its section is its profile's."""
    if isinstance(shape, SelfSectioning) or not isinstance(shape.field, Expr):
        return [False] * len(zs)
    prism = split_prism(shape.field)
    if prism is None:
        return [False] * len(zs)
    z = np.asarray(zs, dtype=np.float64)
    ok = np.ones(z.size, dtype=bool)
    for cap in prism.caps:
        v = evaluate_xyz(compile_expr(cap), np.zeros(z.size), np.zeros(z.size), z)
        ok &= np.isfinite(v) & (v > 0)
    return ok.tolist()


def profile_shape(shape: Shape) -> Shape:
    """The prism ``shape``'s profile as a shape with the same box (x and y only)."""
    prism = split_prism(shape.field)
    if prism is None:
        raise ValueError("the shape is not a prism")
    return Shape(prism.profile, shape.bbox)


def items(zs: list[float], flat: list[bool]) -> list[tuple[float, bool]]:
    """What to make for the layers at ``zs``: ``(z, True)`` once, for the profile, first
    (when any layer is ``flat``), then ``(z, False)`` for each other layer in order."""
    head = [(zs[flat.index(True)], True)] if any(flat) else []
    return head + [(z, False) for z, f in zip(zs, flat, strict=True) if not f]


def spread(made: Iterator[R], flat: list[bool],
           again: Callable[[R], R] = lambda r: r) -> Iterator[R]:
    """Every layer's result in order, from ``made`` (what :func:`items` listed): the
    profile's where ``flat`` (``again(result)`` after its first use), the next one made
    otherwise. Closing this closes ``made``."""
    try:
        profile = next(made) if any(flat) else None
        used = False
        for f in flat:
            if not f:
                yield next(made)
                continue
            assert profile is not None
            yield again(profile) if used else profile
            used = True
    finally:
        made.close()  # type: ignore[attr-defined]
