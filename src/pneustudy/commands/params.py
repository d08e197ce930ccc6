"""``pneustudy params show --set NAME``: a parameter set with units and provenance."""

from __future__ import annotations

import argparse

from ._common import add_output, add_param_source, load_params, prepare_out, refuse_unused

NAME = "params"
HELP = "show a parameter set: value, unit, provenance and note of every parameter"
TABULAR = True


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add this command's options to its sub-parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    """
    p.add_argument("action", choices=["show", "list"], help="show: one set; list: available sets")
    add_param_source(p)
    add_output(p)


def run(args: argparse.Namespace):
    """Run the command; returns a :class:`pandas.DataFrame` for :func:`pneustudy.io.emit`.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    """
    from .. import params

    prepare_out(args)
    if args.action == "list":
        import pandas as pd

        refuse_unused(args, "params show", "--set", "--params")
        return pd.DataFrame({"set": params.available()})
    return load_params(args).table()
