"""Read HyperFun (``.hf``) models as frep shapes, with the reference interpreter's values.

>>> from frep.hyperfun import loads
>>> s = loads("m(x[3], a[1]) { m = 1 - x[1]^2 - x[2]^2 - x[3]^2; }")
>>> [float(v) for v in s.evaluate([[0, 0, 0], [2, 0, 0]])]
[1.0, -3.0]
"""

from frep.hyperfun.api import (
    ERROR_VALUE,
    HyperFunShape,
    load,
    loads,
    runtime_error_count,
    runtime_errors,
)
from frep.hyperfun.budget import Limits
from frep.hyperfun.errors import HyperFunError, HyperFunLimitError, HyperFunSyntaxError

__all__ = [
    "ERROR_VALUE",
    "HyperFunError",
    "HyperFunLimitError",
    "HyperFunShape",
    "HyperFunSyntaxError",
    "Limits",
    "load",
    "loads",
    "runtime_error_count",
    "runtime_errors",
]
