"""Named infill density fields, as TOML and ``--set`` give them: their syntax and ranges.

``infill_density`` is a number (0 to 1) or one of these strings:

- ``"surface:D0,D1,MM"``: density ``D1`` at the model's surface, falling linearly
  to ``D0`` at depth ``MM`` (mm) and below;
- ``"attribute:N"``: the HyperFun model's attribute ``s[N]`` (1-based, as HyperFun
  counts), a density at each point;
- ``"hyperfun:FILE.hf"`` or ``"hyperfun:FILE.hf:OBJECT"``: the value of a HyperFun
  object (the file's ``my_model`` or first object, or the one named), in the
  model's coordinates.

Field values must lie in 0..1; the planner refuses a point outside, naming the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["FIELD_KINDS", "FieldSpec", "check_field"]

#: The named fields ``infill_density`` takes.
FIELD_KINDS = ("surface", "attribute", "hyperfun")

#: The deepest ``surface`` grading, mm.
MAX_DEPTH = 1000.0


@dataclass(frozen=True)
class FieldSpec:
    """A named density field: its kind and its parameters (numbers, or a file and object)."""

    kind: str
    numbers: tuple[float, ...] = ()
    path: str = ""
    object: str = ""

    def __str__(self) -> str:
        if self.kind == "surface":
            return "surface:" + ",".join(f"{v:g}" for v in self.numbers)
        if self.kind == "attribute":
            return f"attribute:{int(self.numbers[0])}"
        return f"hyperfun:{self.path}" + (f":{self.object}" if self.object else "")

    @property
    def nominal(self) -> float:
        """A representative density (for guesses of time before slicing), 0..1."""
        if self.kind == "surface":
            return (self.numbers[0] + self.numbers[1]) / 2
        return 0.5


def _numbers(where: str, text: str, count: int, example: str) -> tuple[float, ...]:
    parts = [t.strip() for t in text.split(",")]
    try:
        values = tuple(float(t) for t in parts)
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{where}: expected {example} (got {text!r})")
    return values


def check_field(where: str, text: str) -> FieldSpec:
    """The field ``text`` names; ProfileError naming ``where`` (file and key) if it is bad."""
    from slicer.settings.base import ProfileError, shown

    kind, sep, rest = text.partition(":")
    kind = kind.strip()
    if not sep or kind not in FIELD_KINDS:
        raise ProfileError(f"{where}: expected a number 0 to 1 or a field "
                           f"({', '.join(k + ':...' for k in FIELD_KINDS)}; got {shown(text)})")
    try:
        if kind == "surface":
            d0, d1, depth = _numbers(where, rest, 3, "surface:D0,D1,MM")
            for name, v in (("D0", d0), ("D1", d1)):
                if not 0 <= v <= 1:
                    raise ValueError(f"{where}: {name} must be 0 to 1 (got {v:g})")
            if not 0 < depth <= MAX_DEPTH:
                raise ValueError(f"{where}: MM must be above 0 and at most {MAX_DEPTH:g} mm "
                                 f"(got {depth:g})")
            return FieldSpec(kind, (d0, d1, depth))
        if kind == "attribute":
            (n,) = _numbers(where, rest, 1, "attribute:N")
            if n != int(n) or not 1 <= n <= 64:
                raise ValueError(f"{where}: N must be an integer 1 to 64 (got {n:g})")
            return FieldSpec(kind, (float(n),))
        path, _, obj = rest.strip().partition(".hf:")
        path = path if not obj else path + ".hf"
        if not path.lower().endswith(".hf"):
            raise ValueError(f"{where}: expected hyperfun:FILE.hf or hyperfun:FILE.hf:OBJECT "
                             f"(got {shown(text)})")
        return FieldSpec(kind, (), path, obj.strip())
    except ValueError as exc:
        raise ProfileError(str(exc)) from None
