"""``pneustudy table2``: Table 2 regenerated beside the paper's columns, or the candidates table.

``pneustudy table2 [--set NAME] [--model linear|nonlinear] [--protocol steady|paper]``
regenerates the 11 rows; ``pneustudy table2 --candidates [--recompute]`` prints one row per
candidate model of the selection (:mod:`pneustudy.studies.selection`) and says on stderr
whether it read the stored result or recomputed it.
"""

from __future__ import annotations

import argparse
import sys

from ._common import arguments, family_or_set, given, prepare_out, source_name, with_member

NAME = "table2"
HELP = "Table 2 regenerated: paper simulated/experimental T (%) beside the model, with errors"
DESCRIPTION = ("Table 2 of the paper (11 rows) with columns freq_hz, mass_kg, pressure_bar (absolute), "
               "paper_sim_pct, paper_exp_pct (read from data/paper/table2.csv), model_pct and the "
               "relative errors err_vs_sim_pct, err_vs_exp_pct = (model - paper)/paper in %. A saved set "
               "brings its model (recorded in its [meta]); default: the adopted set. --protocol paper "
               "computes T as the paper states it (from rest, 1 s, Eq 28 over the whole record, 5 mm source). "
               "--candidates prints the model-selection table instead (candidate, n_params, n_starts, "
               "loo_lofo_starts, rss, aicc, bic, "
               "in_sample_within20, loo_within20, loo_max_err_pct, lofo_within20, lofo_max_err_pct, at_bound, "
               "profile_ok, gates_ok, adopted), read from "
               "data/candidates/ unless --recompute is given (minutes). --family NAME gives the 11 rows once per "
               "member of the family, with a member column first.")
TABULAR = True


def _own(p: argparse.ArgumentParser) -> None:
    """``--model``, ``--protocol``, ``--candidates``, ``--recompute``."""
    p.add_argument("--model", default=None, choices=("linear", "nonlinear"),
                   help="override the set's model: linear frequency response, or the nonlinear rig simulated "
                        "in time (steady: 40/100 Hz rows at the measured source velocity, 3/7/10 Hz at 5 mm)")
    p.add_argument("--protocol", default="steady", choices=("steady", "paper"),
                   help="steady: transient discarded (default); paper: from rest, 1 s, Eq 28 over the whole "
                        "record, 5 mm source, as Section 5.1 states")
    p.add_argument("--candidates", action="store_true",
                   help="print the candidates table of the model selection instead of Table 2")
    p.add_argument("--recompute", action="store_true",
                   help="with --candidates: refit every candidate (LOO, LOFO, bootstrap; minutes) and store "
                        "the result in data/candidates/, instead of reading it")
    p.add_argument("--only", default=None, metavar="KEYS",
                   help="with --recompute: recompute only these candidates (comma-separated keys) and merge them "
                        "into the stored table; the stored provenance lists the rows left stale")


add_arguments = arguments("source", "family", _own, "output")


def run(args: argparse.Namespace):
    """Table 2 of the chosen set, or with ``--candidates`` the model-selection table.

    Parameters
    ----------
    args : argparse.Namespace
        The set, ``--model``, ``--protocol``, ``--candidates``, ``--recompute`` and the output options.

    Returns
    -------
    pandas.DataFrame
        Table 2 (:data:`pneustudy.studies.table2.TABLE2_COLUMNS`, 11 rows) or, with
        ``--candidates``, :data:`pneustudy.studies.selection.CLI_COLUMNS`, one row per candidate;
        with ``--family``, a ``member`` column first and the 11 rows once per member (each
        member's set brings its own model).
    """
    prepare_out(args)
    if getattr(args, "recompute", False) and not getattr(args, "candidates", False):
        raise ValueError("--recompute: only with --candidates")
    if getattr(args, "only", None) is not None and not getattr(args, "recompute", False):
        raise ValueError("--only: only with --candidates --recompute")
    if getattr(args, "candidates", False):
        from ..studies import selection

        if getattr(args, "family", None) is not None:
            raise ValueError("--family: the candidates table covers every candidate; drop --family with --candidates")
        if getattr(args, "protocol", "steady") != "steady" or getattr(args, "model", None) is not None:
            raise ValueError("--candidates: the candidates carry their own model and protocol; "
                             "drop --model/--protocol")
        for opt in ("--set", "--params"):
            if given(args, opt.lstrip("-")):
                raise ValueError(f"{opt}: not used with --candidates (one table of the study's candidate "
                                 "models, whatever the set); remove it")
        kw = {}
        if getattr(args, "only", None) is not None:
            allowed = list(selection.all_candidates())
            keys = [k.strip() for k in args.only.split(",") if k.strip()]
            bad = [k for k in keys if k not in allowed]
            if not keys or bad:
                raise ValueError(f"--only: {(bad or [args.only])[0][:40]!r} is not a candidate; allowed: "
                                 + ", ".join(allowed))
            kw["keys"] = keys
        df, status = selection.candidates_table(recompute=bool(getattr(args, "recompute", False)), **kw)
        print(status, file=sys.stderr)
        return df[selection.CLI_COLUMNS]
    from .. import params
    from ..studies import table2

    kw = dict(model=getattr(args, "model", None), protocol=getattr(args, "protocol", "steady"))
    if getattr(args, "family", None) is None:
        return table2.table2_frame(source_name(args), **kw)
    family_or_set(args)  # refuses --set/--params beside --family
    fam = params.load_family(args.family)
    return with_member([(member, table2.table2_frame(set_name, **kw)) for member, set_name in fam.set_names().items()])
