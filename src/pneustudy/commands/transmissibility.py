"""``pneustudy transmissibility``: T(f) at an operating point from the linear or nonlinear model."""

from __future__ import annotations

import argparse

from ._common import arguments, family_or_set, inputs, with_member
from ._status import add_strict, check_status

NAME = "transmissibility"
HELP = "vibration transmissibility T in % at one payload and absolute pressure"
TABULAR = True
COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "model", "T_pct"]


def _own(p: argparse.ArgumentParser) -> None:
    """``--model``, ``--uncertainty``."""
    p.add_argument("--model", default="linear", choices=["linear", "nonlinear"],
                   help="linear: exact fractional frequency response of the linearised rig; "
                        "nonlinear: time-domain simulation of Eq 18-25 (pneustudy.simulate)")
    p.add_argument("--uncertainty", default=None, type=float, metavar="LEVEL",
                   help="add T_lo_pct, T_hi_pct: the two-sided LEVEL band, LEVEL in (0, 1) (e.g. 0.95), propagated from the "
                        "set's calibration covariance (pneustudy.uncertainty, delta method on the linear model; "
                        "with --model nonlinear its relative band around the nonlinear T)")
    add_strict(p)


add_arguments = arguments("point", "freq", _own, "protocol", "source", "family", "output")


def run(args: argparse.Namespace):
    """T at every frequency from the linear or the nonlinear model, with the band if asked.

    Parameters
    ----------
    args : argparse.Namespace
        The operating point, ``--freq``, ``--model``, ``--uncertainty``, ``--protocol``, the set
        and the output options.

    Returns
    -------
    pandas.DataFrame
        ``COLUMNS``, one row per frequency (+ ``status`` with ``--model nonlinear``, + ``T_lo_pct``,
        ``T_hi_pct`` with ``--uncertainty``); a nonlinear run that reaches an end stop or does
        not settle has ``T_pct`` empty and its ``status`` (counted on stderr; an error with
        ``--strict``);
        with ``--family``, a ``member`` column first and one row per member per frequency.
    """
    level = args.uncertainty
    if level is not None and not 0.0 < level < 1.0:
        raise ValueError(f"--uncertainty: {level:g} is out of range; allowed (0, 1), e.g. 0.95")
    base, m, pressure, f = inputs(args, hint=" (use `pneustudy sweep` for grids)")
    proto = getattr(args, "protocol", "steady")
    if level is not None and proto != "steady":
        raise ValueError("--uncertainty: the calibration band is a steady-state band; allowed only with "
                         "--protocol steady")
    return with_member([(member, _one(args, b, m, pressure, f, proto, level))
                        for member, b in family_or_set(args, base)])


def _one(args, base, m, pressure, f, proto, level):
    """The table of one set (see :func:`run`)."""
    import pandas as pd

    p = base.operating_point(mass_kg=m, pressure_bar=pressure)
    if args.model == "nonlinear":
        from .. import simulate

        runs = simulate.sweep(f, params=p, progress=True, protocol=proto)
        T, status = runs["T_pct"].to_numpy() / 100.0, runs["status"].to_numpy()
    else:
        from .. import protocol

        T, status = protocol.transmissibility(p, f, protocol=proto), "ok"
    df = pd.DataFrame({"freq_hz": f, "mass_kg": m, "pressure_bar": pressure,
                       "model": args.model, "T_pct": 100.0 * T, "status": status})
    check_status(df, args)
    # the linear model's exact response has no failing point: its table has no status column
    df = df[COLUMNS + (["status"] if args.model == "nonlinear" else [])]
    if level is not None:
        from .. import uncertainty

        lo, _, hi = uncertainty.band(p, f, level, cal=uncertainty.calibration(base), T=T)
        df["T_lo_pct"] = 100.0 * lo
        df["T_hi_pct"] = 100.0 * hi
    return df
