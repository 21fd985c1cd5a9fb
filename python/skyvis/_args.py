# SPDX-License-Identifier: BSD-3-Clause
"""Checks of the arguments a researcher passes to the Python API: a wrong type or value is a
TypeError / ValueError that names the argument, never an error from deep inside numpy or the
binding."""
from __future__ import annotations

import math
import numbers
from typing import Any, Optional

import numpy as np


def _show(value: Any) -> str:
    """repr of a value, cut to a readable length for a one-line message."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _scalar(value: Any) -> Any:
    """A 0-d numpy array as its Python scalar (np.array(30.0) is a number too)."""
    return value.item() if isinstance(value, np.ndarray) and value.ndim == 0 else value


def real(name: str, value: Any, lo: Optional[float] = None, hi: Optional[float] = None, *,
         lo_open: bool = False, hi_open: bool = False) -> float:
    """``value`` as a float: TypeError for a non-number (bool and str included), ValueError for
    NaN, infinity or a value outside [lo, hi] (open ends with lo_open / hi_open)."""
    value = _scalar(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number, not {type(value).__name__} {_show(value)}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond float
        v = math.inf
    below = lo is not None and (v <= lo if lo_open else v < lo)
    above = hi is not None and (v >= hi if hi_open else v > hi)
    if not math.isfinite(v) or below or above:
        left = "(" if lo_open or lo is None else "["  # an unbounded end is open: inf is refused
        right = ")" if hi_open or hi is None else "]"
        span = f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"
        raise ValueError(f"{name} must be a finite number in {span}, not {_show(value)}")
    return v


def whole(name: str, value: Any, lo: Optional[int] = None, hi: Optional[int] = None) -> int:
    """``value`` as an int: TypeError for a non-number, ValueError for a fraction (1.7 is
    refused, not truncated) or a value outside [lo, hi]."""
    value = _scalar(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a whole number, not {type(value).__name__} {_show(value)}")
    if not isinstance(value, numbers.Integral) and not (math.isfinite(float(value)) and float(value) == int(value)):
        raise ValueError(f"{name} must be a whole number, not {_show(value)}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        left = "(-inf" if lo is None else f"[{lo}"
        right = "inf)" if hi is None else f"{hi}]"
        raise ValueError(f"{name} must be in {left}, {right}, not {_show(value)}")
    return v


def flag(name: str, value: Any) -> bool:
    """``value`` as a bool: True / False (numpy's too) or 1 / 0; TypeError otherwise."""
    value = _scalar(value)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral) and value in (0, 1):
        return bool(value)
    raise TypeError(f"{name} must be True or False, not {_show(value)}")


def text(name: str, value: Any) -> str:
    """``value`` if it is a str; TypeError otherwise."""
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, not {type(value).__name__} {_show(value)}")
    return value
