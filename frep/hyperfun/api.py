"""``load`` / ``loads``: HyperFun text to a :class:`HyperFunShape`.

Runtime-error policy: where the reference interpreter reports a runtime error at
a point (division by ``|d| < 1e-6``, real power of a negative base, square root
or logarithm out of domain, unassigned variable, index out of range, a loop over
the iteration cap, ...), the point is **outside**: the field is
:data:`ERROR_VALUE` there. :func:`runtime_errors` / :func:`runtime_error_count`
report such points. A result that is not a finite number (NaN from ``inf - inf``,
or an infinity) counts as an error too: outside, as every frep consumer reads a
non-finite field value (:func:`frep.inside`).

Work is metered: see :mod:`frep.hyperfun.budget` for the one budget of operations
(loops, calls and points alike) and the time limit of a load.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from frep.box import Box
from frep.eval_array import evaluate_tape
from frep.expr import Const, Expr, Remap, Select, Var
from frep.hyperfun import ast
from frep.hyperfun.budget import Budget, Limits
from frep.hyperfun.domain import ArrDomain, HFExtern, NotLowerable, SymDomain
from frep.hyperfun.errors import HyperFunError, HyperFunLimitError
from frep.hyperfun.execute import Executor
from frep.hyperfun.library import Degenerate
from frep.hyperfun.parser import parse
from frep.shape import Shape
from frep.tape import Tape, compile_expr

__all__ = ["ERROR_VALUE", "HyperFunShape", "load", "loads", "runtime_error_count",
           "runtime_errors"]

log = logging.getLogger(__name__)

ERROR_VALUE = -1e30
"""Field value at points where the reference interpreter reports a runtime error."""

MAX_LOWERED_NODES = 200_000
#: Warnings logged per load; the rest are counted.
MAX_WARNINGS = 20
DEFAULT_BOX = Box.of((-10.0, -10.0, -10.0), (10.0, 10.0, 10.0))


@dataclass(frozen=True, eq=False)
class HyperFunShape(Shape):
    """A shape read from HyperFun, with its runtime-error indicator.

    ``error`` is a 0/1 field (None when the model can never fail): 1 where the
    reference interpreter reports a runtime error. ``lowered`` says whether the
    field is a plain expression (False: a masked interpreter inside an
    :class:`~frep.tape.Extern`). ``attributes`` holds the final ``s`` array, one
    field per item; ``sets_s`` says whether the program writes ``s`` at all.
    Moving or scaling the shape moves its attributes and error field with it.
    """

    error: Expr | None = None
    object_name: str = ""
    lowered: bool = True
    attributes: tuple[Expr, ...] = ()
    warnings: tuple[str, ...] = ()
    sets_s: bool = False
    #: Items of the object's parameter array ``a`` (its declared size) and how many were given.
    param_count: int = 0
    params_given: int = 0

    @cached_property
    def attribute_tapes(self) -> tuple[Tape, ...]:
        """The attribute fields compiled once, one tape per item of ``s``."""
        return tuple(compile_expr(a) for a in self.attributes)

    def evaluate_attributes(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """The final ``s`` array at ``points`` (n, 3): (n, k), k = the size of ``s``.

        NaN at runtime-error points, where the reference computes no attributes.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.empty((len(pts), len(self.attributes)))
        for i, tape in enumerate(self.attribute_tapes):
            out[:, i] = evaluate_tape(tape, pts)
        if out.size and self.error is not None:
            out[self.runtime_errors(pts)] = np.nan
        return out

    @property
    def has_colour(self) -> bool:
        """True when the program writes ``s`` and ``s[1..3]`` exist: a colour, as ``hfp -ct``."""
        return self.sets_s and len(self.attributes) >= 3

    def evaluate_colour(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """RGB in 0..1 from ``s[1..3]`` at ``points`` (n, 3): (n, 3), clipped; NaN at errors.

        ValueError if the model sets no colour (see :attr:`has_colour`).
        """
        if not self.has_colour:
            raise ValueError(f"{self.object_name or 'the model'} sets no colour in s[1..3]")
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.empty((len(pts), 3))
        for i, tape in enumerate(self.attribute_tapes[:3]):
            out[:, i] = evaluate_tape(tape, pts)
        if out.size and self.error is not None:
            out[self.runtime_errors(pts)] = np.nan
        return np.clip(out, 0.0, 1.0)

    def affine(self, matrix: np.ndarray, offset: Sequence[float]) -> HyperFunShape:
        """The moved model, its attributes and error field remapped with it."""
        moved = super().affine(matrix, offset)
        f = moved.field
        assert isinstance(f, Remap)
        remap: Callable[[Expr], Expr] = lambda e: Remap(e, f.x, f.y, f.z)  # noqa: E731
        return dataclasses.replace(
            self, field=f, bbox=moved.bbox, attributes=tuple(remap(a) for a in self.attributes),
            error=None if self.error is None else remap(self.error))

    def evaluate(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """Field values at ``points`` (n, 3); error points (and non-finite values) give
        ERROR_VALUE."""
        out = super().evaluate(points)
        return np.where(np.isfinite(out), out, ERROR_VALUE)

    def runtime_errors(self, points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """(n,) bool: True where the reference interpreter reports a runtime error, or
        where the value is not a finite number."""
        pts = np.asarray(points, dtype=np.float64)
        raw = super().evaluate(pts)
        bad = ~np.isfinite(raw)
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
         *, bbox: Any = None, strategy: str = "auto",
         limits: Limits | None = None) -> HyperFunShape:
    """Read a ``.hf`` file; see :func:`loads`."""
    p = Path(path)
    return loads(p.read_text(encoding="utf-8", errors="replace"), object=object, a=a,
                 path=str(p), bbox=bbox, strategy=strategy, limits=limits)


def loads(text: str, object: str | None = None, a: Sequence[float] | None = None,
          path: str = "<string>", *, bbox: Any = None, strategy: str = "auto",
          limits: Limits | None = None) -> HyperFunShape:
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
    limits : Limits, optional
        The evaluation budget (:mod:`frep.hyperfun.budget`); default
        :meth:`Limits.from_env`.

    Raises
    ------
    HyperFunSyntaxError, HyperFunLimitError, HyperFunError
    """
    if strategy not in ("auto", "lower", "interpret"):
        raise ValueError(f"unknown strategy {strategy!r}")
    budget = Budget(limits or Limits.from_env(), path)
    budget.start_load()
    warnings: list[str] = []
    program = parse(text, path, warnings)
    obj = _pick(program, object, path)
    budget.where = obj
    avals = _parameters(a, obj, path, warnings)
    _log_warnings(warnings)
    box = DEFAULT_BOX if bbox is None else _as_box(bbox)
    common = dict(bbox=box, object_name=obj.name, warnings=tuple(warnings),
                  sets_s=_writes_s(obj), param_count=obj.adim, params_given=len(a or []))
    if strategy != "interpret":
        try:
            return _lower(program, obj, avals, path, common, budget)
        except NotLowerable as exc:
            if strategy == "lower":
                raise HyperFunLimitError(f"cannot lower to an expression: {exc}",
                                         path, obj.line, obj.col) from None
            log.info("%s: interpreting %s (%s)", path, obj.name, exc)
    shape = _interpreted(program, obj, avals, path, common, budget)
    budget.end_load()
    return shape


def _parameters(a: Sequence[float] | None, obj: ast.Object, path: str,
                warnings: list[str]) -> list[float]:
    """The ``a`` array: given values (finite numbers), then zeros up to the object's size."""
    avals = [float(v) for v in (a or [])]
    for i, v in enumerate(avals):
        if not math.isfinite(v):
            raise HyperFunError(f"parameter a[{i + 1}] is {v} (parameters must be finite "
                                f"numbers)", path, obj.line, obj.col)
    if len(avals) > obj.adim:
        warnings.append(f"{path}: {len(avals)} parameters given, {obj.name} uses {obj.adim}")
    return (avals + [0.0] * obj.adim)[:obj.adim]


def _log_warnings(warnings: list[str]) -> None:
    for w in warnings[:MAX_WARNINGS]:
        log.warning("%s", w)
    if len(warnings) > MAX_WARNINGS:
        log.warning("... and %d more warnings", len(warnings) - MAX_WARNINGS)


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
           common: dict, budget: Budget) -> HyperFunShape:
    d = SymDomain(MAX_LOWERED_NODES, budget)
    xs, aslots, s = _args(d, obj, [Var(0), Var(1), Var(2)], avals)
    try:
        value = Executor(d, program, path).run_object(obj, xs, aslots, s)
    except Degenerate as exc:
        raise HyperFunError(str(exc), path, obj.line, obj.col) from None
    err = d.err
    if isinstance(value, Const) and not math.isfinite(value.value):
        # Not a finite number anywhere (``1e999``, ``1e999 - 1e999``): an error at every
        # point, so every consumer, intervals included, sees it outside at once.
        value, err = Const(ERROR_VALUE), Const(1.0)
    field = value if err is None else Select(err, Const(ERROR_VALUE), value)
    attrs = tuple(v if v is not None else Const(0.0) for v, _ in s)
    return HyperFunShape(field, error=err, lowered=True, attributes=attrs, **common)


def _writes_s(obj: ast.Object) -> bool:
    """Whether the object assigns ``s`` or passes it to a function (which may write it).

    The walk keeps its own stack: a chain of thousands of operators is a deep tree.
    """
    todo: list[object] = [obj.body, obj.result]
    while todo:
        node = todo.pop()
        if isinstance(node, ast.AssignIndex | ast.AssignList) and node.array == "s":
            return True
        if isinstance(node, ast.Call) and any(isinstance(a, ast.ArrayArg) and a.name == "s"
                                              for a in node.args):
            return True
        if isinstance(node, ast.BodyCall) and len(node.arrays) == 3 \
                and node.arrays[2].name == "s":
            return True
        if isinstance(node, tuple):
            todo.extend(node)
        elif isinstance(node, ast.Node):
            todo.extend(getattr(node, f.name) for f in dataclasses.fields(node))
    return False


def _interpreted(program: ast.Program, obj: ast.Object, avals: list[float], path: str,
                 common: dict, budget: Budget) -> HyperFunShape:
    last: list[Any] = [None]  # one run remembered: the field, errors and attributes share it

    def run(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                   list[np.ndarray]]:
        seen = last[0]  # read once: another thread may replace it
        if seen is not None and all(a.shape == b.shape and np.array_equal(a, b)
                                    for a, b in zip(seen[0], (x, y, z), strict=True)):
            return seen[1]
        budget.grant(x.shape[0])
        d = ArrDomain(x.shape[0], budget)
        xs, aslots, s = _args(d, obj, [x, y, z], avals)
        value = Executor(d, program, path).run_object(obj, xs, aslots, s)
        value = np.broadcast_to(np.asarray(value, dtype=np.float64), x.shape)
        attrs = [np.broadcast_to(np.asarray(0.0 if v is None else v, dtype=np.float64), x.shape)
                 for v, _ in s]
        last[0] = (tuple(np.array(a, copy=True) for a in (x, y, z)), (value, d.err, attrs))
        return value, d.err, attrs

    def field(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        value, err, _ = run(x, y, z)
        return np.where(err, ERROR_VALUE, value)

    def error(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        return run(x, y, z)[1].astype(np.float64)

    def attribute(i: int) -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
        return lambda x, y, z: run(x, y, z)[2][i]

    try:  # wrong-size arrays are static: report them now, as the lowering does
        run(np.zeros(1), np.zeros(1), np.zeros(1))
    except Degenerate as exc:
        raise HyperFunError(str(exc), path, obj.line, obj.col) from None
    attrs = tuple(HFExtern(attribute(i), name=f"hyperfun-s{i + 1}:{obj.name}")
                  for i in range(obj.sdim))
    return HyperFunShape(HFExtern(field, name=f"hyperfun:{obj.name}"),
                         error=HFExtern(error, name=f"hyperfun-errors:{obj.name}"),
                         lowered=False, attributes=attrs, **common)
