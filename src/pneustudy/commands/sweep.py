"""``pneustudy sweep``: transmissibility over a grid of frequency, payload, pressure and eps2.

One row per run with the columns of ``transmissibility`` plus ``eps2`` and the simulation
summary (:data:`pneustudy.simulate.SWEEP_COLUMNS`). ``--model nonlinear`` (default) runs the
time-domain simulator of Eq 18-25; ``--model linear`` the linearised rig's exact frequency
response. ``--timing`` prints ``sweep: N runs in X.XXX s`` (compute time only) as the last
line on stderr. python-control is imported only for ``--model linear``.
"""

from __future__ import annotations

import argparse
import sys
import time

from ._common import MAX_POINTS, arguments, check_grid_size, family_or_set, inputs, parse_spec, with_member
from ._status import add_strict, check_status

#: Largest nonlinear sweep accepted without ``--yes``.
MAX_NONLINEAR_RUNS = 5000

NAME = "sweep"
HELP = "transmissibility T in % over a grid of frequency x payload x absolute pressure x eps2"
TABULAR = True


def _own(p: argparse.ArgumentParser) -> None:
    """``--eps2``, ``--model``, ``--timing``."""
    p.add_argument("--eps2", default=None, metavar="SPEC",
                   help="d_m/D1 ratio(s) in (0, 1) (default: the parameter set's value)")
    p.add_argument("--model", default="nonlinear", choices=["linear", "nonlinear"],
                   help="nonlinear: time-domain simulation (default); linear: exact frequency "
                        "response of the linearised rig")
    p.add_argument("--timing", action="store_true",
                   help="print 'sweep: N runs in X.XXX s' (compute time) as the last line on stderr")
    add_strict(p)


add_arguments = arguments("grid", "freq", _own, "protocol", "source", "family", "output")


def run(args: argparse.Namespace):
    """Run the sweep and return its table.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of this command.

    Returns
    -------
    pandas.DataFrame
        One row per run, columns of :data:`pneustudy.simulate.SWEEP_COLUMNS`; a run that
        reaches an end stop or does not settle has ``T_pct`` empty and its ``status`` (counted
        on stderr; an error with ``--strict``); with ``--family``,
        a ``member`` column first and the grid once per member.
    """
    base, m, ps, f = inputs(args, point="grid", limit=None)
    e = None if args.eps2 is None else parse_spec(args.eps2, "--eps2", lo=0.0, lo_open=True, hi=0.999999)
    sets = family_or_set(args, base)
    n = len(sets) * len(f) * len(m) * len(ps) * (1 if e is None else len(e))
    # a nonlinear run costs about 1-10 ms of compute; 5000 of them is already a minute
    check_grid_size(n, args, limit=MAX_POINTS if args.model == "linear" else MAX_NONLINEAR_RUNS)
    from .. import simulate

    if args.model == "nonlinear":
        simulate.warm_up()  # start-up (loading the compiled kernel) is not compute time
    t0 = time.perf_counter()
    df = with_member([(member, simulate.sweep(f, m, ps, e, params=b, model=args.model, progress=True,
                                              protocol=getattr(args, "protocol", "steady"))) for member, b in sets])
    elapsed = time.perf_counter() - t0
    df = check_status(df.drop(columns=["error"], errors="ignore"), args)
    if args.timing:  # the table goes to stdout (or --out); nothing follows this on stderr
        print(f"sweep: {len(df)} runs in {elapsed:.3f} s", file=sys.stderr)
    return df
