"""A command's options declared by name (:func:`arguments`) and read back in one call (:func:`inputs`)."""

from __future__ import annotations

import argparse
import sys
from typing import Callable, NamedTuple

from ._options import (add_actuator, add_family, add_freq, add_operating_point, add_output, add_param_source,
                       add_protocol,
                       check_grid_size, freqs_hz, load_params, masses, prepare_out, pressures)
from . import MAX_POINTS



SHARED: dict[str, Callable[[argparse.ArgumentParser], None]] = {
    "point": add_operating_point,                               # one --mass, one --pressure
    "grid": lambda p: add_operating_point(p, spec=True),        # --mass SPEC, --pressure SPEC
    "masses": lambda p: add_operating_point(p, spec=True, pressure=False),  # --mass SPEC alone
    "freq": add_freq,                                           # --freq, --freq-unit, --yes
    "actuator": add_actuator,                                   # --actuator force|valve
    "protocol": add_protocol,                                   # --protocol steady|paper
    "source": add_param_source,                                 # --set NAME | --params FILE
    "family": add_family,                                       # --family NAME (family_or_set)
    "output": add_output,                                       # --format, --out FILE
}


def arguments(*parts: str | Callable[[argparse.ArgumentParser], None]) -> Callable[[argparse.ArgumentParser], None]:
    """A command's ``add_arguments(p)``: shared groups and its own adders, in ``--help`` order.

    Parameters
    ----------
    *parts : str or callable
        Names of :data:`SHARED` groups, or functions ``f(p)`` that add the command's own
        options; ``--help`` lists the options in this order.

    Returns
    -------
    callable
        ``add_arguments(p)`` for :func:`pneustudy.cli.build_parser`.

    Examples
    --------
    >>> add = arguments("point", "freq", "source", "output")
    >>> p = argparse.ArgumentParser()
    >>> add(p)
    >>> sorted(a.dest for a in p._actions if a.dest in ("mass", "freq", "set", "out"))
    ['freq', 'mass', 'out', 'set']
    """
    adders = []
    for part in parts:
        if isinstance(part, str):
            if part not in SHARED:
                raise ValueError(f"parts: unknown option group {part!r}; allowed: {', '.join(SHARED)}")
            adders.append(SHARED[part])
        elif callable(part):
            adders.append(part)
        else:
            raise ValueError(f"parts: expected a group name or a function, got {type(part).__name__}")

    def add_arguments(p: argparse.ArgumentParser) -> None:
        for add in adders:
            add(p)

    probe = argparse.ArgumentParser(add_help=False)
    add_arguments(probe)
    listed = ", ".join(f"``{a.option_strings[0] if a.option_strings else a.metavar or a.dest}``"
                       for a in probe._actions)
    add_arguments.__doc__ = (f"Add this command's options to its sub-parser: {listed}.\n\n"
                             "Parameters\n----------\np : argparse.ArgumentParser\n    The command's sub-parser.\n")
    # documented (API reference, docstring test) as the declaring command's own function
    add_arguments.__module__ = sys._getframe(1).f_globals.get("__name__", __name__)
    return add_arguments


class Inputs(NamedTuple):
    """The shared inputs of a command, parsed and range-checked by :func:`inputs`.

    Attributes
    ----------
    params : pneustudy.params.ParameterSet
        The set chosen by ``--set`` / ``--params``.
    mass : float or numpy.ndarray or None
        ``--mass`` in kg: one value (``point="one"``), an array (``"grid"``), or None.
    pressure : float or numpy.ndarray or None
        ``--pressure`` in bar, absolute, likewise.
    freq : numpy.ndarray or None
        ``--freq`` in Hz, or None without ``freq``.
    """

    params: object
    mass: object
    pressure: object
    freq: object


def inputs(args: argparse.Namespace, *, point: str | None = "one", freq: bool = True, limit: int | None = MAX_POINTS,
           hint: str = "") -> Inputs:
    """Check ``--out``, load the parameter set and parse the operating point and ``--freq``.

    In this order, so a command with several bad options names the same one first:
    ``--out``, ``--set``/``--params``, ``--mass``, ``--pressure``, ``--freq``, the grid size.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    point : {"one", "grid", None}
        ``"one"``: exactly one ``--mass`` and one ``--pressure``; ``"grid"``: value specs;
        None: the command has neither.
    freq : bool
        Parse ``--freq`` (with ``--freq-unit``).
    limit : int or None
        Most frequencies accepted without ``--yes`` (:func:`check_grid_size`); None: no check
        here (the command checks its whole grid itself).
    hint : str
        Appended to the "give one ..." messages of ``point="one"``, e.g. where grids go.

    Returns
    -------
    Inputs
        ``(params, mass, pressure, freq)``.
    """
    if point not in ("one", "grid", None):
        raise ValueError(f"point: {point!r} is not allowed; allowed 'one', 'grid' or None")
    prepare_out(args)
    base = load_params(args)
    m = p = f = None
    if point is not None:
        m = masses(args)
        p = pressures(args, base.gas.p_atm / 1e5)
        if point == "one":
            if len(m) != 1:
                raise ValueError("--mass: give one payload in kg" + hint)
            if len(p) != 1:
                raise ValueError("--pressure: give one absolute pressure in bar" + hint)
            m, p = float(m[0]), float(p[0])
    if freq:
        f = freqs_hz(args)
        if limit is not None:
            check_grid_size(len(f), args, limit=limit)
    return Inputs(base, m, p, f)
