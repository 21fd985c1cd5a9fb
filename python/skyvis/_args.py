# SPDX-License-Identifier: BSD-3-Clause
"""Checks of the arguments a researcher passes to the Python API: a wrong type or value is a
TypeError / ValueError that names the argument, never an error from deep inside numpy or the
binding."""
from __future__ import annotations

import math
import numbers
from typing import Any, Optional


def real(name: str, value: Any, lo: Optional[float] = None, hi: Optional[float] = None, *,
         lo_open: bool = False, hi_open: bool = False) -> float:
    """``value`` as a float: TypeError for a non-number (bool and str included), ValueError for
    NaN, infinity or a value outside [lo, hi] (open ends with lo_open / hi_open)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number, not {type(value).__name__} {value!r}")
    v = float(value)
    below = lo is not None and (v <= lo if lo_open else v < lo)
    above = hi is not None and (v >= hi if hi_open else v > hi)
    if not math.isfinite(v) or below or above:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        span = f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"
        raise ValueError(f"{name} must be a finite number in {span}, not {value!r}")
    return v


def whole(name: str, value: Any, lo: Optional[int] = None, hi: Optional[int] = None) -> int:
    """``value`` as an int: TypeError for a non-number, ValueError for a fraction (1.7 is
    refused, not truncated) or a value outside [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a whole number, not {type(value).__name__} {value!r}")
    if not (math.isfinite(float(value)) and float(value) == int(value)):
        raise ValueError(f"{name} must be a whole number, not {value!r}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{name} must be in [{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}], "
                         f"not {value!r}")
    return v


def text(name: str, value: Any) -> str:
    """``value`` if it is a str; TypeError otherwise."""
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, not {type(value).__name__} {value!r}")
    return value
