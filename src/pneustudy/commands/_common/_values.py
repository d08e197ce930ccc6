"""Parsing option values: value specs, integers, numbers, seeds, and the strict types of a parser."""

from __future__ import annotations

import argparse
import math
import re
from typing import Callable

import numpy as np

from ..._api import fill_doc as _fill_doc
from ...io import shorten as _short
from . import MAX_POINTS


def parse_spec(text: str, option: str, *, lo: float = -math.inf, hi: float = math.inf,
               lo_open: bool = False, unit: str = "") -> np.ndarray:
    """Parse ``40``, ``3,7,10`` or ``start:stop:step`` (inclusive) into a sorted-as-given array.

    Every value is range-checked; the error names ``option``.

    Parameters
    ----------
    text : str
        The option's value.
    option : str
        Option name that starts the error message, e.g. ``"--freq"``.
    lo, hi : float
        Allowed range of every value (``hi`` inclusive).
    lo_open : bool
        Exclude ``lo`` itself.
    unit : str
        Unit shown in the message.

    Examples
    --------
    >>> parse_spec("1:3:1", "--freq").tolist()
    [1.0, 2.0, 3.0]
    """
    text = str(text).strip()
    u = f" {unit}" if unit else ""
    if not text:
        raise ValueError(f"{option}: empty value; expected N, N,N,... or start:stop:step")
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not all(math.isfinite(v) for v in parts):
                raise ValueError
            if step <= 0:
                raise ValueError(f"{option}: step {step:g} must be > 0 in start:stop:step")
            if stop < start:
                raise ValueError(f"{option}: range {_short(text)} is inverted (stop < start); expected start <= stop")
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n > 10 * MAX_POINTS:
                raise ValueError(f"{option}: range {_short(text)} has {n} points; allowed at most {10 * MAX_POINTS}")
            values = start + step * np.arange(n)
        else:
            values = np.array([float(x) for x in text.split(",")])
    except ValueError as exc:
        if str(exc).startswith(option):
            raise
        raise ValueError(f"{option}: cannot parse {_short(text)}; expected N, N,N,... or start:stop:step") from None
    values = np.round(values, 12)
    for v in values:
        bad = (not math.isfinite(v)) or (v <= lo if lo_open else v < lo) or v > hi
        if bad:
            left = "(" if lo_open else "["
            raise ValueError(f"{option}: {v:g}{u} is out of range; allowed {left}{lo:g}, {hi:g}]{u}")
    return values


def _parser_returns(kind: str) -> str:
    """The Returns section of the docstring of :func:`integer` and :func:`number`."""
    return f"Returns\n-------\ncallable\n    ``parse(text) -> {kind}``, raising :class:`argparse.ArgumentTypeError`."


@_fill_doc(returns=_parser_returns("int"))
def integer(lo: int | None = None, hi: int | None = None, *, allowed: str | None = None,
            unit: str = "") -> Callable[[str], int]:
    """An argparse ``type`` for an integer option: decimal ASCII digits with an optional sign,
    in ``[lo, hi]``; anything else (``1e3``, ``2.0``, ``0x10``, ``1_000``, other scripts'
    digits) is refused with a message that states the allowed range (the CLI names the option).

    Parameters
    ----------
    lo, hi : int, optional
        Inclusive bounds (None: unbounded on that side).
    allowed : str, optional
        The range as the message states it, e.g. ``"an integer in [0, 2**32)"``; default from
        ``lo`` and ``hi``.
    unit : str
        Unit shown after the value.

    %(returns)s

    Examples
    --------
    >>> integer(0, 2**32 - 1)("7")
    7
    """
    if allowed is None:
        if lo is not None and hi is not None:
            allowed = f"an integer in [{lo}, {hi}]"
        elif lo is not None:
            allowed = f"an integer >= {lo}"
        elif hi is not None:
            allowed = f"an integer <= {hi}"
        else:
            allowed = "an integer"
    u = f" {unit}" if unit else ""

    def parse(text: str) -> int:
        t = str(text).strip()
        if not re.fullmatch(r"[+-]?[0-9]+", t, flags=re.ASCII):
            raise argparse.ArgumentTypeError(f"{_short(str(text))} is not an integer; allowed {allowed}{u}")
        if len(t.lstrip("+-")) > 30:  # beyond any bound here (and int() of 4301+ digits raises)
            raise argparse.ArgumentTypeError(f"{_short(t)} is out of range; allowed {allowed}{u}")
        v = int(t)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"{v}{u} is out of range; allowed {allowed}{u}")
        return v

    parse.__name__ = "integer"
    parse.integer_range = (lo, hi)  # type: ignore[attr-defined]
    return parse


_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:nan|inf|infinity)",
                     re.ASCII | re.IGNORECASE)


@_fill_doc(returns=_parser_returns("float"))
def number(allowed: str = "a number") -> Callable[[str], float]:
    """An argparse ``type`` for a real option: a decimal number in ASCII (``nan`` and ``inf``
    pass, for the command's range check to name); ``0x10``, ``1_000``, other scripts' digits
    or a word are refused with a message that states ``allowed``.

    Parameters
    ----------
    allowed : str
        The allowed values as the message states them, e.g. ``"(0, 1e5] N"``.

    %(returns)s

    Examples
    --------
    >>> number("(0, 1)")("0.95")
    0.95
    """
    def parse(text: str) -> float:
        t = str(text).strip()
        if not _NUMBER.fullmatch(t):
            raise argparse.ArgumentTypeError(f"{_short(str(text))} is not a number; allowed {allowed}")
        return float(t)

    parse.__name__ = "number"
    return parse


#: The allowed range an option's ``--help`` states, e.g. ``in (0, 1e5]`` or ``>= 1``.
_HELP_RANGE = re.compile(r"[\[(]\s*-?[\w.*+-]+\s*,\s*[\w.*+-]+\s*[\])](?:\s*[a-zA-Z/%]+\b)?|[<>]=\s*[\w.]+")


def strict_types(parser: argparse.ArgumentParser) -> None:
    """Give every option of ``parser`` declared with ``type=int`` or ``type=float`` the strict
    parsers :func:`integer` and :func:`number`, whose messages state the range its ``--help``
    gives (the command still checks the range itself).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        A command's sub-parser.
    """
    for action in parser._actions:
        if action.type not in (int, float):
            continue
        m = _HELP_RANGE.search(action.help or "")
        shown = m.group(0).strip() if m else None
        if action.type is int:
            action.type = integer(allowed=f"an integer {shown}" if shown else None)
        else:
            action.type = number(shown or "a number")


_seed = integer(0, 2**32 - 1, allowed="an integer in [0, 2**32)")


def seed(text: str) -> int:
    """The argparse ``type`` of ``--seed``: a NumPy seed, an integer in ``[0, 2**32)``.

    Parameters
    ----------
    text : str
        The option's value.

    Returns
    -------
    int
        The seed; :class:`argparse.ArgumentTypeError` for anything else (``1e23``, ``2**32``, ``-1``).

    Examples
    --------
    >>> seed("7")
    7
    """
    return _seed(text)
