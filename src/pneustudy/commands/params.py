"""``pneustudy params show --set NAME``: a parameter set with units and provenance."""

from __future__ import annotations

import argparse

from ._common import arguments, load_params, prepare_out, refuse_unused

NAME = "params"
HELP = "show a parameter set: value, unit, provenance and note of every parameter"
TABULAR = True


def _action(p: argparse.ArgumentParser) -> None:
    """``show|list``."""
    p.add_argument("action", choices=["show", "list"], help="show: one set; list: available sets")


add_arguments = arguments(_action, "source", "output")


def run(args: argparse.Namespace):
    """The chosen set's table (``show``) or the names of the stored sets (``list``).

    Parameters
    ----------
    args : argparse.Namespace
        ``show`` or ``list``, the set (``show`` only) and the output options.

    Returns
    -------
    pandas.DataFrame
        ``show``: :meth:`pneustudy.params.ParameterSet.table`; ``list``: one column ``set``.
    """
    from .. import params

    prepare_out(args)
    if args.action == "list":
        import pandas as pd

        refuse_unused(args, "params show", "--set", "--params")
        return pd.DataFrame({"set": params.available()})
    return load_params(args).table()
