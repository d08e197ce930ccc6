"""Helpers shared by the study modules: row keys, paper-vs-ours comparison rows, timing, the ``python -m`` entry; private."""

from __future__ import annotations

import argparse
import math
import time
from typing import Any, Callable

import pandas as pd

from ..params import ParameterSet


def run_keys(p: ParameterSet, model: str, excitation: str) -> dict[str, Any]:
    """The key columns of a study row: payload, pressure, eps2, model, excitation.

    Parameters
    ----------
    p : ParameterSet
        Operating point.
    model : str
        Model name.
    excitation : str
        Excitation name.

    Returns
    -------
    dict
    """
    return {"mass_kg": p.rig.payload, "pressure_bar": p.gas.pressure_abs / 1e5, "eps2": p.geometry.eps2,
            "model": model, "excitation": excitation}


def comparison_row(key: str, quantity: str, unit: str, paper: float, ours: float, model: str, note: str = "") -> dict:
    """One row of a paper-vs-ours comparison table.

    Parameters
    ----------
    key, quantity, unit : str
        Identifier, description and unit of the quantity.
    paper, ours : float
        The paper's value and ours.
    model : str
        Model that gave ``ours``.
    note : str
        Free text.

    Returns
    -------
    dict
    """
    return {"key": key, "quantity": quantity, "unit": unit, "paper": float(paper), "ours": float(ours),
            "difference": float(ours) - float(paper),
            "ratio": float(ours) / float(paper) if paper else math.nan, "model": model, "note": note}


def comparison_frame(rows: list[dict]) -> pd.DataFrame:
    """The comparison rows (:func:`comparison_row`) as a DataFrame with fixed columns.

    Parameters
    ----------
    rows : list of dict

    Returns
    -------
    pandas.DataFrame
    """
    return pd.DataFrame(rows, columns=["key", "quantity", "unit", "paper", "ours", "difference", "ratio",
                                       "model", "note"])


class Timer:
    """Accumulated wall time per named step: ``timer("grid", fn)`` runs ``fn`` and adds its time.

    Attributes
    ----------
    t : dict
        Seconds by step name.
    """

    def __init__(self) -> None:
        self._time = time.perf_counter
        self.t = {}

    def __call__(self, name: str, fn: Callable[[], Any]) -> Any:
        t0 = self._time()
        out = fn()
        self.t[name] = self.t.get(name, 0.0) + self._time() - t0
        return out


def study_main(module: str, usage: str) -> Callable[[Callable], Callable]:
    """Decorator of a study module's ``main(argv)``: its docstring, from the module's command line.

    Parameters
    ----------
    module : str
        Dotted name of the module (``python -m`` runs it as ``__main__``).
    usage : str
        The options, as the docstring shows them after the module's name.

    Returns
    -------
    callable
        The decorator; it returns ``main`` itself.
    """
    def document(main: Callable) -> Callable:
        main.__doc__ = (f"Command line: ``python -m {module} {usage}``.\n\n"
                        "    Parameters\n    ----------\n    argv : sequence of str, optional\n"
                        "        Arguments (default ``sys.argv[1:]``).\n    ")
        return main
    return document


def study_parser(module: str, module_doc: str | None) -> argparse.ArgumentParser:
    """The argument parser of ``python -m module``: the module docstring's first line describes it.

    Parameters
    ----------
    module : str
        Dotted name of the module.
    module_doc : str or None
        The module's docstring.

    Returns
    -------
    argparse.ArgumentParser
    """
    return argparse.ArgumentParser(prog=f"python -m {module}", description=(module_doc or "").split("\n")[0])
