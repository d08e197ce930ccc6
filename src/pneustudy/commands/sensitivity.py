"""``pneustudy sensitivity``: Sobol indices of T to the unreported parameters, at chosen frequencies.

One row per frequency and parameter: :data:`pneustudy.sensitivity.COLUMNS` (``freq_hz,
parameter, S1, S1_conf, ST, ST_conf`` and the counts of end-stop and unsettled runs;
:func:`pneustudy.sensitivity.sobol`). Ranges from ``data/sensitivity/ranges.toml`` (the ranges
of parts the set does not have left out) or ``--ranges FILE`` (a range for an absent part is
refused). ``--family A,B`` runs the analysis on each member set, with a ``member`` column
first. ``N (k + 2)`` nonlinear runs per frequency for ``k`` parameters and
``--samples N`` (a power of two; above :data:`pneustudy.sensitivity.MAX_SAMPLES` only with
``--yes``). ``--executor dask`` starts a local cluster of ``--workers`` processes, or uses the
scheduler at ``--scheduler tcp://host:port`` (exit status 1, one line, when it cannot be
reached within 5 s). ``--timing`` prints ``sensitivity: N runs in X.XXX s`` on stderr.
"""

from __future__ import annotations

import argparse
import sys
import time

from ._common import arguments, given, inputs, integer, seed

NAME = "sensitivity"
HELP = "Sobol first-order and total indices of T (%) to the unreported parameters (nonlinear simulator)"
TABULAR = True


def _own(p: argparse.ArgumentParser) -> None:
    """``--samples``, ``--ranges``, ``--model``, the executor options, ``--seed``, ``--timing``."""
    p.add_argument("--samples", required=True, type=integer(2, allowed="a power of two >= 2 (e.g. 64, 1024)"), metavar="N",
                   help="Sobol base samples N, a power of two (N (k+2) runs per frequency)")
    p.add_argument("--ranges", default=None, metavar="FILE",
                   help="ranges TOML (default data/sensitivity/ranges.toml)")
    p.add_argument("--model", default="nonlinear", choices=["nonlinear", "linear"],
                   help="nonlinear simulator (default) or the exact linear response")
    p.add_argument("--executor", default=None, choices=["serial", "process", "dask"],
                   help="where the runs go (default serial; dask with --scheduler)")
    p.add_argument("--workers", default=2, type=integer(1, 256), metavar="K", help="worker processes of --executor process or a local dask cluster, in [1, 256] (default 2)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running dask scheduler, tcp://host:8786 (implies --executor dask)")
    p.add_argument("--family", default=None, metavar="NAMES",
                   help="run on each member: set names separated by commas (a 'member' column first; "
                        "instead of --set/--params)")
    p.add_argument("--settle", default="decay", choices=["decay", "flag"],
                   help="a sample not settled after the auto-extension: run again until the rig's slowest mode has "
                        "decayed (decay, default, as the simulator does) or kept with the T of its last periods and "
                        "counted in n_unsettled (flag: faster)")
    p.add_argument("--seed", default=0, type=seed, help="seed of the sampling and the bootstrap, an integer in [0, 2**32) (default 0)")
    p.add_argument("--timing", action="store_true",
                   help="print 'sensitivity: N runs in X.XXX s' (compute time) as the last line on stderr")


add_arguments = arguments("point", "freq", _own, "source", "output")


def run(args: argparse.Namespace):
    """Sample the ranges, run the model at every sample and frequency, and compute the indices.

    Parameters
    ----------
    args : argparse.Namespace
        The operating point, ``--freq``, ``--samples``, ``--ranges``, ``--model``, the executor
        options, ``--seed``, ``--timing``, the set and the output options.

    Returns
    -------
    pandas.DataFrame
        :attr:`pneustudy.sensitivity.SobolResult.indices`, one row per frequency and parameter
        (and member, with ``--family``).
    """
    from .. import sensitivity

    import pandas as pd

    base, m, pressure, f = inputs(args)
    if args.family is not None and (given(args, "set") or given(args, "params")):
        raise ValueError("--family: give either --family or --set/--params, not both")
    members = sensitivity.family_members(args.family) if args.family is not None else [(None, base)]
    ranges = sensitivity.load_ranges(args.ranges) if args.ranges is not None else None
    # structure first, for every member: a range for a part a member lacks fails before any run
    for _, mb in members:
        if ranges is not None:
            sensitivity.resolve(ranges, mb.operating_point(mass_kg=m, pressure_bar=pressure), strict=True)
    sensitivity.check_samples(args.samples, args.yes)
    kind = args.executor or ("dask" if args.scheduler else "serial")
    if args.scheduler is not None and kind != "dask":
        raise ValueError(f"--scheduler: needs --executor dask, not {kind!r}")
    if not 1 <= args.workers <= 256:
        raise ValueError(f"--workers: {args.workers} is out of range; allowed [1, 256]")
    if given(args, "workers") and (kind == "serial" or args.scheduler is not None):
        raise ValueError("--workers: only with --executor process or dask without --scheduler (a local cluster); "
                         f"{'--scheduler uses its own workers' if args.scheduler is not None else '--executor serial runs in this process'}")
    if args.scheduler is not None:
        sensitivity.check_address(args.scheduler)
    if args.model == "nonlinear":
        from .. import simulate

        simulate.warm_up()
    frames, runs = [], 0
    with sensitivity.executor(kind, args.workers, args.scheduler) as ex:
        t0 = time.perf_counter()
        for name, mb in members:
            res = sensitivity.sobol(f, m, pressure, args.samples, params=mb, ranges=ranges,
                                    model=args.model, executor=ex, seed=args.seed, progress=True, settle=args.settle,
                                    allow_large=args.yes)
            runs += res.T_pct.size
            frames.append(res.indices if name is None else res.indices.assign(member=name))
        elapsed = time.perf_counter() - t0
    if args.timing:
        print(f"sensitivity: {runs} runs in {elapsed:.3f} s", file=sys.stderr)
    if args.family is None:
        return frames[0]
    out = pd.concat(frames, ignore_index=True)
    return out[["member"] + [c for c in out.columns if c != "member"]]
