"""Resolve a MODEL argument (gallery name, Python, HyperFun or mesh file) to a shape."""

from __future__ import annotations

import argparse
import math
import runpy
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from slicer.errors import SlicingError

if TYPE_CHECKING:  # the modeller is imported when a model is loaded
    from frep.box import Box
    from frep.shape import Shape

__all__ = ["MESH_FORMATS", "HyperFunOptions", "ModelError", "explain", "load_model"]

#: Mesh file suffixes (read by :func:`frep.mesh.load_mesh`).
MESH_FORMATS = (".stl", ".obj", ".ply", ".off", ".3mf")


class ModelError(Exception):
    """The model argument cannot be turned into a shape."""


@dataclass(frozen=True)
class HyperFunOptions:
    """Options that apply to ``.hf`` models.

    ``units`` is millimetres per model unit; ``bbox`` is in model units.
    """

    object: str | None = None
    params: tuple[float, ...] | None = None
    bbox: tuple[float, float, float, float, float, float] | None = None
    units: float = 1.0


def load_model(spec: str, hf: HyperFunOptions = HyperFunOptions()) -> tuple[Shape, str]:
    """The shape named by ``spec`` and a display name for it.

    Mesh files (STL, OBJ, PLY, OFF, 3MF) give a :class:`frep.mesh.MeshShape`,
    repaired where possible (repairs are logged on ``frep.mesh`` and kept in
    ``shape.repair``); unreadable ones raise :class:`frep.mesh.MeshError`.
    """
    from frep import gallery

    if spec.startswith("gallery:"):
        name = spec.split(":", 1)[1]
        try:
            entry = gallery.get(name)
        except KeyError:
            raise ModelError(f"unknown gallery model {name!r} "
                             f"(available: {', '.join(gallery.names())})") from None
        return entry.build(), spec
    path = Path(spec)
    if not path.is_file():
        raise ModelError(f"{spec}: no such model file (or use gallery:NAME; "
                         "see 'frepslice gallery')")
    if path.suffix.lower() == ".py":
        return _load_python(path), path.name
    if path.suffix.lower() == ".hf":
        return _load_hyperfun(path, hf), path.name
    if path.suffix.lower() == ".vm":
        return _load_vm(path, hf), path.name
    if path.suffix.lower() in MESH_FORMATS:
        from frep.mesh import load_mesh  # trimesh is imported only for meshes

        return load_mesh(path), path.name
    raise ModelError(f"{spec}: unknown model type {path.suffix!r} (expected .py, .hf, .vm or "
                     f"a mesh: {', '.join(MESH_FORMATS)})")


#: The longest exception message of a model file repeated in an error, characters.
MAX_RAISED = 300


def _one_line(text: str) -> str:
    """``text``'s first line, cut at :data:`MAX_RAISED` characters."""
    lines = text.strip().splitlines() or [""]
    line = lines[0]
    cut = len(line) > MAX_RAISED or len(lines) > 1
    return (line[:MAX_RAISED] + " ...") if cut else line


def _load_python(path: Path) -> Shape:
    from frep.shape import Shape

    # A Python model is the user's own program, run like a script; untrusted
    # model files belong in HyperFun, which is parsed and never executed.
    try:
        namespace = runpy.run_path(str(path), run_name="__frepslice_model__")
    except SystemExit as exc:
        raise ModelError(f"{path}: the model file exited (code {exc.code})") from None
    except Exception as exc:  # the user's code may raise anything: report it in one line
        raise ModelError(f"{path}: the model file raised {type(exc).__name__}: "
                         f"{_one_line(str(exc))}") from None
    model = namespace.get("model")
    if model is None:
        raise ModelError(f"{path}: defines no 'model' (assign a frep shape to 'model')")
    if not isinstance(model, Shape):
        kind = type(model).__name__
        article = "an" if kind[:1].lower() in "aeiou" else "a"
        raise ModelError(f"{path}: 'model' is {article} {kind}, not a frep shape")
    return model


def _load_hyperfun(path: Path, opts: HyperFunOptions) -> Shape:
    from frep import hyperfun

    shape = hyperfun.load(str(path), object=opts.object,
                          a=list(opts.params) if opts.params is not None else None,
                          bbox=_bbox(opts))
    return _scaled(shape, opts)


def _load_vm(path: Path, opts: HyperFunOptions) -> Shape:
    """A Fidget / libfive ``.vm`` file; ``--bbox`` and ``--units`` as for HyperFun files."""
    from frep import vm

    return _scaled(vm.load(path, bbox=_bbox(opts)), opts)


def _bbox(opts: HyperFunOptions) -> Box | None:
    """The ``--bbox`` box of a HyperFun or ``.vm`` file, if given."""
    from frep.box import Box

    try:
        bbox = None if opts.bbox is None else Box.of(opts.bbox[:3], opts.bbox[3:])
    except ValueError as exc:
        raise ModelError(f"--bbox: {exc}") from None
    return bbox


def _scaled(shape: Shape, opts: HyperFunOptions) -> Shape:
    """``shape`` scaled by ``--units``."""
    if opts.units != 1.0:
        try:
            shape = shape.scale(opts.units)
        except ValueError as exc:
            raise ModelError(f"--units {opts.units:g}: {exc}") from None
    return shape


def parse_floats(text: str, count: int | None, what: str) -> Sequence[float]:
    """Comma-separated numbers, ``count`` of them if given; ModelError otherwise."""
    shown = repr(text) if len(text) <= 80 else f"{text[:60]!r}... ({len(text)} characters)"
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ModelError(f"{what}: expected comma-separated numbers, got {shown}") from None
    if not all(math.isfinite(v) for v in values):
        raise ModelError(f"{what}: expected finite numbers, got {shown}")
    if count is not None and len(values) != count:
        raise ModelError(f"{what}: expected {count} numbers, got {len(values)}")
    return values


def hyperfun_options(args: argparse.Namespace) -> HyperFunOptions:
    """The ``--object``, ``--param``, ``--bbox`` and ``--units`` options of a command."""
    params = tuple(parse_floats(args.param, None, "--param")) if args.param else None
    bbox = tuple(parse_floats(args.bbox, 6, "--bbox")) if args.bbox else None
    if not (math.isfinite(args.units) and args.units > 0):
        raise ModelError(f"--units: must be a finite positive number (got {args.units:g})")
    return HyperFunOptions(object=args.object, params=params, bbox=bbox,  # type: ignore[arg-type]
                           units=args.units)


def explain(shape: Shape, exc: SlicingError) -> SlicingError:
    """``exc`` with the fix a HyperFun model needs: ``--bbox`` where the message says
    ``Shape.bounded`` (the Python way), ``--param`` where an empty model was given none of
    the parameters its object declares."""
    from frep.hyperfun.api import HyperFunShape

    if not isinstance(shape, HyperFunShape):
        return exc
    text = str(exc).replace("(Shape.bounded)", "(--bbox=x0,y0,z0,x1,y1,z1 in model units)")
    if text.startswith("the model is empty") and shape.param_count and not shape.params_given:
        text += (f"; object {shape.object_name} declares {shape.param_count} parameter(s) "
                 f"a[1..{shape.param_count}], all 0 unless given: --param a1,a2,...")
    return SlicingError(text)
