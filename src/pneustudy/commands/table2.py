"""``pneustudy table2 [--set NAME]``: Table 2 regenerated beside the paper's two columns."""

from __future__ import annotations

import argparse

from ._common import add_output, add_param_source, prepare_out

NAME = "table2"
HELP = "Table 2 regenerated: paper simulated/experimental T (%) beside the model, with errors"
DESCRIPTION = ("Table 2 of the paper (11 rows) with columns freq_hz, mass_kg, pressure_bar (absolute), "
               "paper_sim_pct, paper_exp_pct (read from data/paper/table2.csv), model_pct and the "
               "relative errors err_vs_sim_pct, err_vs_exp_pct = (model - paper)/paper in %. A saved set "
               "brings its model (recorded in its [meta]); default: the adopted set.")
TABULAR = True


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add this command's options to its sub-parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    """
    add_param_source(p)
    p.add_argument("--model", default=None, choices=("linear", "nonlinear"),
                   help="override the set's model: linear frequency response, or the nonlinear rig simulated "
                        "in time (40/100 Hz rows at the measured source velocity, 3/7/10 Hz at 5 mm; about 1 s)")
    add_output(p)


def run(args: argparse.Namespace):
    """Run the command; returns the regenerated Table 2 for :func:`pneustudy.io.emit`.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.

    Returns
    -------
    pandas.DataFrame
        :data:`pneustudy.studies.table2.TABLE2_COLUMNS`, 11 rows.
    """
    from ..studies import table2

    prepare_out(args)
    source = args.params if getattr(args, "params", None) else args.set
    return table2.table2_frame(source, model=getattr(args, "model", None))
