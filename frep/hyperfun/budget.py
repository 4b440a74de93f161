"""The work a HyperFun model may do: one budget of operations, and a time limit for loading.

An *operation* is one arithmetic step of the program (an operator, a comparison, a
built-in or library step) at one point. The interpreter takes each step for a
whole batch of points at once, and a step also costs :data:`STEP_COST` operations
for the batch, whatever its size: that is what the step costs in time when few
points are left (one point in a loop, or the symbolic run that lowers a model).

One budget covers everything a model does, in loops, in calls of other objects
and at every point:

- loading (parsing, lowering to an expression, the test run at one point) may
  spend ``load_ops`` operations and ``seconds`` of wall-clock time;
- afterwards each evaluation of ``n`` points brings ``ops_per_point * (n +
  STEP_COST)`` operations; what a batch leaves unspent is kept for later ones,
  up to ``reserve``.

A model lowered to an expression spends nothing after loading: its cost per point
is its size, which the lowering caps. When the budget runs out, evaluation stops
with a :class:`~frep.hyperfun.errors.HyperFunLimitError` located at the innermost
loop or call running at the time (``file:line:col``). The reference interpreter
has no such limit: a loop that never ends at some point hangs it.

The defaults can be raised for a process with the environment variables named
in :data:`ENVIRONMENT`, or per model with ``load(..., limits=Limits(...))``.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, fields, replace

from frep.hyperfun import ast
from frep.hyperfun.errors import HyperFunError, HyperFunLimitError

__all__ = ["ENVIRONMENT", "STEP_COST", "Budget", "Limits"]

STEP_COST = 2000
"""Operations one step costs for its batch, on top of one per point."""

#: Environment variable of each limit (read by :meth:`Limits.from_env`).
ENVIRONMENT = {
    "load_ops": "FREPSLICE_HF_LOAD_OPS",
    "ops_per_point": "FREPSLICE_HF_OPS_PER_POINT",
    "reserve": "FREPSLICE_HF_RESERVE",
    "seconds": "FREPSLICE_HF_SECONDS",
}


@dataclass(frozen=True)
class Limits:
    """How much a HyperFun model may spend (see the module docstring).

    ``load_ops`` operations and ``seconds`` for loading; ``ops_per_point`` per
    point evaluated afterwards, with up to ``reserve`` unspent operations kept.
    """

    load_ops: float = 2e8
    ops_per_point: float = 2e4
    reserve: float = 1e8
    seconds: float = 30.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"Limits.{f.name} must be a positive number (got {v!r})")

    @classmethod
    def from_env(cls, environ: dict[str, str] | None = None) -> Limits:
        """The defaults, each replaced by its environment variable when set.

        Raises
        ------
        HyperFunError
            A variable that is not a positive number.
        """
        env = os.environ if environ is None else environ
        values: dict[str, float] = {}
        for name, var in ENVIRONMENT.items():
            text = env.get(var, "").strip()
            if not text:
                continue
            try:
                v = float(text.replace("_", ""))
            except ValueError:
                v = math.nan
            if not (math.isfinite(v) and v > 0):
                raise HyperFunError(f"{var}={text[:40]!r}: expected a positive number",
                                    var, 0, 0)
            values[name] = v
        return replace(cls(), **values)




class Budget:
    """The operations and time one loaded model has left; charged by the value domains.

    ``sites`` is the stack of loops and calls the executor is inside, innermost
    last: an exhausted budget names the innermost one.
    """

    def __init__(self, limits: Limits, path: str, where: ast.Node | None = None) -> None:
        self.limits = limits
        self.path = path
        self.where = where
        self.sites: list[ast.Node] = []
        self.left = float(limits.load_ops)
        self.deadline: float | None = None
        self.loading = False

    # -- phases -----------------------------------------------------------------------
    def start_load(self) -> None:
        """Loading begins: the load allowance and the wall clock start."""
        self.left = float(self.limits.load_ops)
        self.deadline = time.monotonic() + self.limits.seconds
        self.loading = True

    def end_load(self) -> None:
        """Loading is over: what is left of it (up to the reserve) is kept for evaluations."""
        self.left = min(self.left, float(self.limits.reserve))
        self.deadline = None
        self.loading = False

    def grant(self, points: int) -> None:
        """An evaluation of ``points`` points begins (no-op while loading)."""
        if self.loading:
            return
        lim = self.limits
        self.left = min(self.left, lim.reserve) + lim.ops_per_point * (points + STEP_COST)
        self.sites.clear()  # a previous evaluation may have stopped half-way

    # -- charging ---------------------------------------------------------------------
    def spend(self, points: int) -> None:
        """One step over ``points`` points."""
        self.left -= points + STEP_COST
        if self.left < 0:
            raise self._exhausted()
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise self._timed_out()

    def _site(self) -> tuple[str, int, int]:
        node = self.sites[-1] if self.sites else self.where
        if node is None:
            return "the model", 0, 0
        if isinstance(node, ast.While):
            what = "this loop"
        elif isinstance(node, ast.BodyCall | ast.Call):
            what = f"this call of {node.name}"
        elif isinstance(node, ast.Index | ast.AssignIndex):
            what = f"this indexing of {node.array}"
        else:
            what = f"object {getattr(node, 'name', '')}"
        return what, node.line, node.col

    def _exhausted(self) -> HyperFunLimitError:
        what, line, col = self._site()
        lim = self.limits
        if self.loading:
            detail = (f"loading may spend {lim.load_ops:,.0f} operations "
                      f"({ENVIRONMENT['load_ops']} raises it)")
        else:
            detail = (f"{lim.ops_per_point:,.0f} operations per point and "
                      f"{lim.reserve:,.0f} in reserve ({ENVIRONMENT['ops_per_point']} and "
                      f"{ENVIRONMENT['reserve']} raise them)")
        self.left = 0.0
        return HyperFunLimitError(f"evaluation budget exhausted in {what}: {detail}",
                                  self.path, line, col)

    def _timed_out(self) -> HyperFunLimitError:
        what, line, col = self._site()
        return HyperFunLimitError(
            f"loading took more than {self.limits.seconds:g} s, stopped in {what} "
            f"({ENVIRONMENT['seconds']} raises the limit)", self.path, line, col)
