"""``pneustudy params show --set NAME``: a parameter set with units and provenance;
``params show --family NAME``: the members of a family; ``params list``: the sets and the families."""

from __future__ import annotations

import argparse

from ._common import arguments, family_or_set, load_params, prepare_out, refuse_unused

NAME = "params"
HELP = "show a parameter set (value, unit, provenance and note of every parameter) or a family's members"
TABULAR = True


def _action(p: argparse.ArgumentParser) -> None:
    """``show|list``."""
    p.add_argument("action", choices=["show", "list"],
                   help="show: one set, or with --family the members of a family; list: available sets and families")


add_arguments = arguments(_action, "source", "family", "output")


def run(args: argparse.Namespace):
    """The chosen set's table or family's members (``show``), or the stored sets and families (``list``).

    Parameters
    ----------
    args : argparse.Namespace
        ``show`` or ``list``, the set or family (``show`` only) and the output options.

    Returns
    -------
    pandas.DataFrame
        ``show``: :meth:`pneustudy.params.ParameterSet.table`, or with ``--family``
        :meth:`pneustudy.params.Family.table`; ``list``: columns ``kind`` (``set`` or
        ``family``), ``name``, ``members`` (a family's ``member=set`` pairs) and ``nominal``.
    """
    from .. import params

    prepare_out(args)
    if args.action == "list":
        import pandas as pd

        refuse_unused(args, "params show", "--set", "--params", "--family")
        rows = [{"kind": "set", "name": n, "members": "", "nominal": ""} for n in params.available()]
        for n in params.families():
            fam = params.load_family(n)
            rows.append({"kind": "family", "name": n,
                         "members": ", ".join(f"{k}={v}" for k, v in fam.set_names().items()),
                         "nominal": fam.nominal})
        return pd.DataFrame(rows, columns=["kind", "name", "members", "nominal"])
    if getattr(args, "family", None) is not None:
        family_or_set(args)  # refuses --set/--params beside --family
        return params.load_family(args.family).table()
    return load_params(args).table()
