"""Shipping a model: replaced by its source, rebuilt once per process, or refused clearly."""

from __future__ import annotations

import pickle
import threading

import numpy as np
import pytest

from frep import gallery, sphere
from frep.box import Box
from frep.shape import Shape
from frep.tape import Extern
from slicer.parallel.source import ModelSource, Shipment, rebuilt, ship


def _unpicklable() -> Shape:
    guard = threading.Lock()  # something no pickler can send

    def ball(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        with guard:
            return 8.0 - np.sqrt(x * x + y * y + z * z)

    return Shape(Extern(ball, "ball"), Box.of((-9, -9, -9), (9, 9, 9)))


def _gallery(name: str) -> Shape:
    return gallery.get(name).build()


def test_the_key_is_a_digest_of_loader_and_arguments() -> None:
    a, b = ModelSource(_gallery, ("sphere",)), ModelSource(_gallery, ("sphere",))
    assert a == b and hash(a) == hash(b) and len(a.key) == 64
    assert ModelSource(_gallery, ("torus",)) != a


def test_a_model_with_a_source_travels_as_the_source_and_is_rebuilt_once() -> None:
    model = _unpicklable()
    source = ModelSource(_gallery, ("sphere",))
    blob = ship({"model": model, "pitch": 0.1}, [(model, source)])
    assert len(blob) < 2000  # the source, not the tree
    first = Shipment(blob).value
    again = pickle.loads(pickle.dumps(Shipment(blob))).value
    assert first["pitch"] == 0.1
    assert first["model"] is again["model"] is rebuilt(source)  # one build per process
    inside, outside = first["model"].evaluate([[9.9, 0, 0], [10.1, 0, 0]])
    assert inside > 0 > outside  # the gallery's ball of radius 10 mm


def test_a_model_without_source_is_pickled_and_one_that_cannot_be_is_refused() -> None:
    ball = sphere(4.0)
    back = Shipment(ship((ball, 1))).value[0]
    assert back is not ball and back.evaluate([[1, 0, 0]])[0] == pytest.approx(
        ball.evaluate([[1, 0, 0]])[0])
    with pytest.raises(TypeError, match="cannot be sent to other processes"):
        ship(_unpicklable())
