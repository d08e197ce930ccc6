"""Input checks shared by every public function.

Each check raises ``ValueError`` (or ``TypeError``) whose message starts with the parameter's
name, states the offending value and the allowed range, on one line.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def _fmt(x: float) -> str:
    return f"{x:g}" if isinstance(x, (int, float)) else repr(x)


def check_real(name: str, value: Any) -> float:
    """Return ``value`` as a finite float or raise naming ``name``.

    Parameters
    ----------
    name : str
        Argument name that starts the error message.
    value : object
        The value to check: a real number (``bool`` is refused).
    """
    if isinstance(value, bool):
        raise TypeError(f"{name}: expected a real number, got bool {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected a real number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return x


def check_range(
    name: str,
    value: Any,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """Check ``lo <= value <= hi`` (open ends on request) and return it as float.

    Parameters
    ----------
    name : str
        Argument name that starts the error message.
    value : object
        The value to check (a finite real number).
    lo, hi : float
        Allowed range; infinite by default.
    lo_open, hi_open : bool
        Exclude ``lo`` / ``hi`` themselves.
    unit : str
        Unit shown after the value and the range in the message.

    Examples
    --------
    >>> check_range("mass", 2.0, 0, lo_open=True)
    2.0
    """
    x = check_real(name, value)
    below = x <= lo if lo_open else x < lo
    above = x >= hi if hi_open else x > hi
    if below or above:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        u = f" {unit}" if unit else ""
        raise ValueError(
            f"{name}: {_fmt(x)}{u} is out of range; allowed {left}{_fmt(lo)}, {_fmt(hi)}{right}{u}"
        )
    return x


def check_positive(name: str, value: Any, unit: str = "") -> float:
    """Check ``value > 0``.

    Parameters
    ----------
    name, value, unit
        As in :func:`check_range`.
    """
    return check_range(name, value, 0.0, lo_open=True, unit=unit)


def check_nonneg(name: str, value: Any, unit: str = "") -> float:
    """Check ``value >= 0``.

    Parameters
    ----------
    name, value, unit
        As in :func:`check_positive`.
    """
    return check_range(name, value, 0.0, unit=unit)


def check_array(name: str, value: Any, *, positive: bool = False, min_len: int = 1) -> np.ndarray:
    """Return ``value`` as a 1-D finite float array (scalars become length-1).

    Parameters
    ----------
    name : str
        Argument name that starts the error message.
    value : array_like
        Scalar or 1-D sequence of real numbers.
    positive : bool
        Require every element ``> 0``.
    min_len : int
        Fewest elements allowed.
    """
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected an array of real numbers, got {value!r}") from None
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    if arr.size < min_len:
        raise ValueError(f"{name}: needs at least {min_len} value(s), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: all values must be finite (found NaN or inf)")
    if positive and np.any(arr <= 0):
        bad = arr[arr <= 0][0]
        raise ValueError(f"{name}: {bad:g} is out of range; allowed (0, inf)")
    return arr
