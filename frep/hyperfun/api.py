"""``load`` / ``loads``: HyperFun text to a :class:`HyperFunShape`.

Runtime-error policy: where the reference interpreter reports a runtime error at
a point (division by ``|d| < 1e-6``, real power of a negative base, square root
or logarithm out of domain, unassigned variable, index out of range, a loop over
the iteration cap, ...), the point is **outside**: the field is
:data:`ERROR_VALUE` there. :func:`runtime_errors` / :func:`runtime_error_count`
report such points; a NaN result (e.g. ``inf - inf``) counts as an error too.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from frep.box import Box
from frep.eval_array import evaluate_tape
from frep.expr import Const, Expr, Select, Var
from frep.hyperfun import ast
from frep.hyperfun.domain import ArrDomain, HFExtern, NotLowerable, SymDomain
from frep.hyperfun.errors import HyperFunError, HyperFunLimitError
from frep.hyperfun.execute import Executor
from frep.hyperfun.library import _Degenerate
from frep.hyperfun.parser import parse
from frep.shape import Shape
from frep.tape import compile_expr

__all__ = ["ERROR_VALUE", "HyperFunShape", "load", "loads", "runtime_error_count",
           "runtime_errors"]

log = logging.getLogger(__name__)

ERROR_VALUE = -1e30
"""Field value at points where the reference interpreter reports a runtime error."""

MAX_LOWERED_NODES = 200_000
DEFAULT_BOX = Box.of((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))


@dataclass(frozen=True, eq=False)
class HyperFunShape(Shape):
    """A shape read from HyperFun, with its runtime-error indicator.

    ``error`` is a 0/1 field (None when the model can never fail): 1 where the
    reference interpreter reports a runtime error. ``lowered`` says whether the
    field is a plain expression (False: a masked interpreter inside an
    :class:`~frep.tape.Extern`). ``attributes`` holds the final ``s`` array.
    """

    error: Expr | None = None
    object_name: str = ""
    lowered: bool = True
    attributes: tuple[Expr, ...] = ()
    warnings: tuple[str, ...] = ()

    def evaluate(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """Field values at ``points`` (n, 3); error points (and NaN) give ERROR_VALUE."""
        out = super().evaluate(points)
        return np.where(np.isnan(out), ERROR_VALUE, out)

    def runtime_errors(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(n,) bool: True where the reference interpreter reports a runtime error."""
        pts = np.asarray(points, dtype=np.float64)
        raw = super().evaluate(pts)
        bad = np.isnan(raw)
        if self.error is not None:
            bad |= evaluate_tape(_error_tape(self), pts) != 0
        return bad

    def bounded(self, box: Box | Sequence[Sequence[float]]) -> HyperFunShape:
        """The same model with another bounding box."""
        return dataclasses.replace(self, bbox=_as_box(box))


_TAPES: dict[int, Any] = {}


def _error_tape(shape: HyperFunShape) -> Any:
    key = id(shape.error)
    if key not in _TAPES:
        _TAPES[key] = (shape.error, compile_expr(shape.error))  # type: ignore[arg-type]
    return _TAPES[key][1]


def runtime_errors(shape: HyperFunShape, points: Any) -> np.ndarray:
    """(n,) bool mask of runtime-error points of ``shape`` at ``points`` (n, 3)."""
    return shape.runtime_errors(points)


def runtime_error_count(shape: HyperFunShape, points: Any) -> int:
    """How many of ``points`` (n, 3) are runtime-error points of ``shape``."""
    return int(np.count_nonzero(shape.runtime_errors(points)))


def _as_box(box: Any) -> Box:
    if isinstance(box, Box):
        return box
    return Box.of(box[0], box[1])


def load(path: str | Path, object: str | None = None, a: Sequence[float] | None = None,
         *, bbox: Any = None, strategy: str = "auto") -> HyperFunShape:
    """Read a ``.hf`` file; see :func:`loads`."""
    p = Path(path)
    return loads(p.read_text(encoding="utf-8", errors="replace"), object=object, a=a,
                 path=str(p), bbox=bbox, strategy=strategy)


def loads(text: str, object: str | None = None, a: Sequence[float] | None = None,
          path: str = "<string>", *, bbox: Any = None, strategy: str = "auto") -> HyperFunShape:
    """Parse HyperFun source and return the chosen object as a shape.

    Parameters
    ----------
    text : str
        The program.
    object : str, optional
        Object name (case-insensitive). Default as ``hfp``: ``my_model`` if
        present, else the first object.
    a : sequence of float, optional
        The parameter array; missing items are 0.0 (``hfp``'s default).
    path : str
        File name used in error messages.
    bbox : Box or ((x0, y0, z0), (x1, y1, z1)), optional
        Default ``hfp``'s -10..10 on each axis.
    strategy : {"auto", "lower", "interpret"}
        "lower" requires an expression (raising when the program has a
        point-dependent loop or is too large); "interpret" always uses the masked
        array interpreter; "auto" lowers when possible.

    Raises
    ------
    HyperFunSyntaxError, HyperFunLimitError, HyperFunError
    """
    warnings: list[str] = []
    program = parse(text, path, warnings)
    obj = _pick(program, object, path)
    avals = [float(v) for v in (a or [])]
    if len(avals) > obj.adim:
        warnings.append(f"{path}: {len(avals)} parameters given, {obj.name} uses {obj.adim}")
    avals = (avals + [0.0] * obj.adim)[:obj.adim]
    for w in warnings:
        log.warning("%s", w)
    box = DEFAULT_BOX if bbox is None else _as_box(bbox)
    common = dict(bbox=box, object_name=obj.name, warnings=tuple(warnings))
    if strategy not in ("auto", "lower", "interpret"):
        raise ValueError(f"unknown strategy {strategy!r}")
    if strategy != "interpret":
        try:
            return _lower(program, obj, avals, path, common)
        except NotLowerable as exc:
            if strategy == "lower":
                raise HyperFunLimitError(f"cannot lower to an expression: {exc}",
                                         path, obj.line, obj.col) from None
            log.info("%s: interpreting %s (%s)", path, obj.name, exc)
    return _interpreted(program, obj, avals, path, common)


def _pick(program: ast.Program, name: str | None, path: str) -> ast.Object:
    if name is not None:
        obj = program.find(name)
        if obj is None:
            names = ", ".join(o.name for o in program.objects)
            raise HyperFunError(f"no object {name!r} (objects: {names})", path, 1, 1)
        return obj
    return program.find("my_model") or program.objects[0]


def _args(d: Any, obj: ast.Object, x: list[Any], avals: list[float]) -> tuple[list, list, list]:
    xs = [(x[i] if i < 3 else d.const(0.0), None) for i in range(obj.xdim)]
    aslots = [(d.const(v), None) for v in avals]
    s = [(d.const(0.0), None) for _ in range(obj.sdim)]
    return xs, aslots, s


def _lower(program: ast.Program, obj: ast.Object, avals: list[float], path: str,
           common: dict) -> HyperFunShape:
    d = SymDomain(MAX_LOWERED_NODES)
    xs, aslots, s = _args(d, obj, [Var(0), Var(1), Var(2)], avals)
    try:
        value = Executor(d, program, path).run_object(obj, xs, aslots, s)
    except _Degenerate as exc:
        raise HyperFunError(str(exc), path, obj.line, obj.col) from None
    err = d.err
    field = value if err is None else Select(err, Const(ERROR_VALUE), value)
    attrs = tuple(v if v is not None else Const(0.0) for v, _ in s)
    return HyperFunShape(field, error=err, lowered=True, attributes=attrs, **common)


def _interpreted(program: ast.Program, obj: ast.Object, avals: list[float], path: str,
                 common: dict) -> HyperFunShape:
    def run(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = ArrDomain(x.shape[0])
        xs, aslots, s = _args(d, obj, [x, y, z], avals)
        value = Executor(d, program, path).run_object(obj, xs, aslots, s)
        value = np.broadcast_to(np.asarray(value, dtype=np.float64), x.shape)
        return value, d.err

    def field(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        value, err = run(x, y, z)
        return np.where(err, ERROR_VALUE, value)

    def error(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        return run(x, y, z)[1].astype(np.float64)

    try:  # wrong-size arrays are static: report them now, as the lowering does
        run(np.zeros(1), np.zeros(1), np.zeros(1))
    except _Degenerate as exc:
        raise HyperFunError(str(exc), path, obj.line, obj.col) from None
    return HyperFunShape(HFExtern(field, name=f"hyperfun:{obj.name}"),
                         error=HFExtern(error, name=f"hyperfun-errors:{obj.name}"),
                         lowered=False, **common)
