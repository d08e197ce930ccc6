"""``pneustudy reproduce [--out DIR]``: every figure (PNG, SVG) and table (CSV) of the study, with an index."""

from __future__ import annotations

import argparse

from ._common import arguments, load_params

NAME = "reproduce"
HELP = "write every figure (PNG+SVG) and table (CSV) of the study into a folder, with an index"
DESCRIPTION = (HELP + ". The index (index.csv, index.md) maps each file to the paper's numbering "
               "(Fig 9-15, Tables 1-2). The folder is written beside DIR first and moved into place whole "
               "once every file is written, so an interrupted or failed run leaves DIR as it was; a progress "
               "bar shows on a terminal.")
TABULAR = False


def _own(p: argparse.ArgumentParser) -> None:
    """``--out DIR``, ``--quick``, ``--no-progress``."""
    p.add_argument("--out", dest="out_dir", default="reproduced", metavar="DIR",
                   help="output folder, replaced whole: absent, empty or an earlier output of reproduce; its "
                        "parent must exist (default: ./reproduced)")
    p.add_argument("--quick", action="store_true",
                   help="fast mode: linear model only, fewer eps2 values and trace frequencies, 5 Hz scan steps, "
                        "72 dpi PNG (same files)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar even on a terminal")


add_arguments = arguments(_own, "source")


def run(args: argparse.Namespace) -> str:
    """Validate ``--out`` first, then write the files; return a one-paragraph summary.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options (``out_dir``, ``quick``, ``no_progress``, ``set``/``params``).
    """
    from ..io import check_out_dir, staged_dir
    from ..studies import reproduce as rep

    out = check_out_dir(args.out_dir, ours=("index.csv",))
    pset = load_params(args)
    with staged_dir(out, ours=("index.csv",), marker=False) as stage:
        index = rep.reproduce(stage, pset, quick=args.quick, progress=False if args.no_progress else None)
    n_fig = int(index["kind"].str.startswith("figure").sum())
    n_tab = len(index) - n_fig
    refs = "; ".join(dict.fromkeys(index["paper_ref"]))
    return (f"wrote {len(index)} files to {out} ({n_fig} figure files, {n_tab} CSV tables) and "
            f"index.csv, index.md\ncovering: {refs}\n")
