"""Shipping a job's context to other machines: models rebuilt from their source, once per worker."""

from __future__ import annotations

import hashlib
import io
import pickle
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any

__all__ = ["ModelSource", "Shipment", "rebuilt"]


@dataclass(frozen=True, eq=False)
class ModelSource:
    """What a worker rebuilds a model from: a loader and the plain data it takes.

    ``load`` is a module-level function (sent by name, so it must be importable
    on the workers) and ``args`` plain values: a gallery name, a HyperFun file's
    text and options, a Python model file's text, a mesh file's bytes. A model
    holding Python callables, which cannot be pickled, travels this way.
    ``key`` (a digest of both) identifies the model in each worker's cache.
    """

    load: Callable[..., Any]
    args: tuple[Any, ...]
    key: str = field(init=False)

    def __post_init__(self) -> None:
        named = f"{self.load.__module__}:{self.load.__qualname__}"
        digest = hashlib.sha256(named.encode() + pickle.dumps(self.args, protocol=5))
        object.__setattr__(self, "key", digest.hexdigest())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ModelSource) and other.key == self.key

    def __hash__(self) -> int:
        return hash(self.key)

    def build(self) -> Any:
        """The model, loaded afresh."""
        return self.load(*self.args)


@lru_cache(maxsize=8)
def rebuilt(source: ModelSource) -> Any:
    """``source``'s model, built once per process (its compiled tape is kept with it)."""
    return source.build()


def _pickler_class() -> type:
    """cloudpickle's pickler (functions by value where they are not importable) when
    it is installed, else the standard one."""
    try:
        import cloudpickle
    except ImportError:
        return pickle.Pickler
    return cloudpickle.Pickler  # type: ignore[no-any-return]


def ship(context: Any, sources: Iterable[tuple[Any, ModelSource]] = ()) -> bytes:
    """``context`` pickled, with every model found in ``sources`` replaced by its source.

    Raises
    ------
    TypeError
        Something in ``context`` cannot be pickled (and has no source).
    """
    by_id = {id(model): (model, src) for model, src in sources}
    base = _pickler_class()

    class _Pickler(base):  # type: ignore[misc, valid-type]
        def reducer_override(self, obj: Any) -> Any:
            hit = by_id.get(id(obj))
            if hit is not None and hit[0] is obj:
                return rebuilt, (hit[1],)
            parent = getattr(super(), "reducer_override", None)
            return parent(obj) if parent is not None else NotImplemented

    buf = io.BytesIO()
    try:
        _Pickler(buf, protocol=5).dump(context)
    except (pickle.PicklingError, TypeError, AttributeError, RecursionError) as exc:
        raise TypeError(f"the job cannot be sent to other processes: {exc}") from exc
    return buf.getvalue()


class Shipment:
    """A job's context as it travels: pickled bytes, unpickled once where it is used.

    A Dask worker keeps the object it received and reuses it for every layer of
    the job, so models are rebuilt and compiled once per worker; sent on to
    another worker it travels as the same bytes again.
    """

    def __init__(self, blob: bytes) -> None:
        self.blob = blob

    @cached_property
    def value(self) -> Any:
        """The context itself."""
        return pickle.loads(self.blob)

    def __reduce__(self) -> tuple[Any, ...]:
        return Shipment, (self.blob,)
