"""Built-in models, addressed as ``gallery:NAME`` (``gallery:NAME.hf``: their HyperFun files)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from importlib import resources
from pathlib import Path

from frep import escher
from frep.primitives import box, sphere, torus
from frep.shape import Shape

__all__ = ["HYPERFUN", "GalleryModel", "get", "hyperfun_path", "names"]


@dataclass(frozen=True)
class GalleryModel:
    """A named model factory with a one-line description."""

    name: str
    description: str
    build: Callable[[], Shape]


def _sphere() -> Shape:
    """A ball of radius 10 mm."""
    return sphere(10.0)


def _torus() -> Shape:
    """A torus lying flat: major radius 15 mm, tube radius 5 mm."""
    return torus(15.0, 5.0)


def _csg() -> Shape:
    """A 20 mm cube minus a ball of radius 13 mm at its centre: a cube with round windows."""
    return box((20.0, 20.0, 20.0)) - sphere(13.0)


_PYTHON = {
    m.name: m
    for m in (
        GalleryModel("sphere", "ball of radius 10 mm", _sphere),
        GalleryModel("torus", "torus, major radius 15 mm, tube radius 5 mm", _torus),
        GalleryModel("csg", "20 mm cube minus a ball of radius 13 mm", _csg),
        GalleryModel("day-and-night", "Escher: 10 tiles (two rows of 5), a bird becoming a square",
                     escher.day_and_night),
        GalleryModel("day-and-night-solid", "Escher: one solid, bird at the bottom, "
                     "square at the top (40 mm)", escher.day_and_night_solid),
        GalleryModel("reptile-relief", "Escher: a lizard relief on a 96 x 56 mm block",
                     escher.reptile_relief),
        GalleryModel("sphere-spirals", "Escher: 40 mm spherical shell of four spiral bands",
                     escher.sphere_spirals),
        GalleryModel("rind", "Escher: a 60 mm head with eyes as a helical ribbon of 1.6 mm shell",
                     escher.rind),
    )
}

#: The Escher models also shipped as HyperFun files (``frep/escher/hf/NAME.hf``).
HYPERFUN = ("day-and-night", "day-and-night-solid", "reptile-relief", "sphere-spirals", "rind")


def hyperfun_path(name: str) -> Path:
    """The packaged HyperFun file of gallery model ``name`` (one of :data:`HYPERFUN`)."""
    if name not in HYPERFUN:
        raise KeyError(name)
    return Path(str(resources.files("frep.escher").joinpath("hf", f"{name}.hf")))


def _hyperfun(name: str) -> Shape:
    """The HyperFun file read by :mod:`frep.hyperfun`, in the Python model's box (hfp's -b)."""
    from frep import hyperfun  # the reader is only imported when a file is loaded

    return hyperfun.load(hyperfun_path(name), bbox=_PYTHON[name].build().bbox)


_MODELS = {
    **_PYTHON,
    **{f"{n}.hf": GalleryModel(f"{n}.hf", f"HyperFun file of {n} (frep/escher/hf/{n}.hf)",
                               partial(_hyperfun, n)) for n in HYPERFUN},
}


def names(*, files: bool = True) -> list[str]:
    """Names of the built-in models, sorted; ``files=False`` leaves out the ``NAME.hf`` copies."""
    return sorted(n for n in _MODELS if files or not n.endswith(".hf"))


def get(name: str) -> GalleryModel:
    """The built-in model ``name``; KeyError if there is none."""
    return _MODELS[name]
