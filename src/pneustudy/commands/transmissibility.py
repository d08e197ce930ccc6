"""``pneustudy transmissibility``: T(f) at an operating point from the linear or nonlinear model."""

from __future__ import annotations

import argparse

from ._common import (add_freq, add_operating_point, add_output, add_param_source, check_grid_size,
                      freqs_hz, load_params, masses, prepare_out, pressures)

NAME = "transmissibility"
HELP = "vibration transmissibility T in % at one payload and absolute pressure"
TABULAR = True
COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "model", "T_pct"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add this command's options to its sub-parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    """
    add_operating_point(p)
    add_freq(p)
    p.add_argument("--model", default="linear", choices=["linear", "nonlinear"],
                   help="linear: exact fractional frequency response of the linearised rig; "
                        "nonlinear: time-domain simulation of Eq 18-25 (pneustudy.simulate)")
    p.add_argument("--uncertainty", default=None, type=float, metavar="LEVEL",
                   help="add T_lo_pct, T_hi_pct: the two-sided LEVEL band, LEVEL in (0, 1) (e.g. 0.95), propagated from the "
                        "set's calibration covariance (pneustudy.uncertainty, delta method on the linear model; "
                        "with --model nonlinear its relative band around the nonlinear T)")
    p.add_argument("--protocol", default="steady", choices=["steady", "paper"],
                   help="steady: transient discarded (default); paper: from rest, 1 s, Eq 28 over the whole "
                        "record, 5 mm source (Section 5.1)")
    add_param_source(p)
    add_output(p)


def run(args: argparse.Namespace):
    """Run the command; returns a :class:`pandas.DataFrame` for :func:`pneustudy.io.emit`.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    """
    import pandas as pd

    prepare_out(args)
    level = args.uncertainty
    if level is not None and not 0.0 < level < 1.0:
        raise ValueError(f"--uncertainty: {level:g} is out of range; allowed (0, 1), e.g. 0.95")
    base = load_params(args)
    (m,) = masses(args)[:1] if "," not in args.mass and ":" not in args.mass else (None,)
    if m is None:
        raise ValueError("--mass: give one payload in kg (use `pneustudy sweep` for grids)")
    ps = pressures(args, base.gas.p_atm / 1e5)
    if len(ps) != 1:
        raise ValueError("--pressure: give one absolute pressure in bar (use `pneustudy sweep` for grids)")
    f = freqs_hz(args)
    check_grid_size(len(f), args)
    p = base.operating_point(mass_kg=float(m), pressure_bar=float(ps[0]))
    proto = getattr(args, "protocol", "steady")
    if level is not None and proto != "steady":
        raise ValueError("--uncertainty: the calibration band is a steady-state band; allowed only with "
                         "--protocol steady")
    if args.model == "nonlinear":
        from .. import simulate

        T = simulate.sweep(f, params=p, progress=True, protocol=proto)["T_pct"].to_numpy() / 100.0
    else:
        from .. import protocol

        T = protocol.transmissibility(p, f, protocol=proto)
    df = pd.DataFrame({"freq_hz": f, "mass_kg": float(m), "pressure_bar": float(ps[0]),
                       "model": args.model, "T_pct": 100.0 * T})[COLUMNS]
    if level is not None:
        from .. import uncertainty

        lo, _, hi = uncertainty.band(p, f, level, cal=uncertainty.calibration(base), T=T)
        df["T_lo_pct"] = 100.0 * lo
        df["T_hi_pct"] = 100.0 * hi
    return df
