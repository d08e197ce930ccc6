"""``pneustudy design``: the spring that minimises the band-averaged transmissibility, per payload.

One row per payload: the band-averaged T of the paper's spring, whether it meets the
constraints and which it breaks by how much (``paper_feasible``, ``paper_breaks``), the
band-averaged T of the optimum (exact linear model, mean of T on a log-spaced grid over
``--band``) and from the nonlinear simulator on the same grid, the optimum's resonance peak
``T_peak_pct``, its geometry, pressure and supports (spring rate and damper), and whether
every constraint holds (:mod:`pneustudy.design`; constraints from
``data/design/constraints.toml`` or ``--constraints FILE``). ``--family NAME`` (a family of ``params.families()``) or ``--family A,B`` (sets) designs one
spring for several sets (every member's constraints, the worst member's band average).
Constraints that no design can meet: exit status 1 and one line naming the constraint and by
how much it must be relaxed.
"""

from __future__ import annotations

import argparse
import math

from ._common import arguments, integer, load_params, masses, prepare_out

NAME = "design"
HELP = "optimal spring geometry and pressure per payload (casadi/IPOPT), checked by the nonlinear simulator"
TABULAR = True


def _own(p: argparse.ArgumentParser) -> None:
    """``--band``, ``--constraints``, ``--stroke``, ``--peak``, ``--family``, ``--starts``, ``--no-check``, ``--details``."""
    p.add_argument("--band", default="5:100", metavar="LO:HI",
                   help="frequency band in Hz over which T is averaged (default 5:100; within 0.5-200)")
    p.add_argument("--constraints", default=None, metavar="FILE",
                   help="constraints TOML (default data/design/constraints.toml)")
    p.add_argument("--stroke", default=None, type=float, metavar="MM",
                   help="override the static-stroke limit (mm) for the payload change, in (0, inf) mm")
    p.add_argument("--peak", default=None, type=float, metavar="PCT",
                   help="override the constraints file's resonance-peak bound (largest T, %%), in (100, 1e8] %%")
    p.add_argument("--family", default=None, metavar="SETS",
                   help="a family name (params list) or comma-separated set names or files: one design for all "
                        "of them (every member's "
                        "constraints, the worst member's band average); replaces --set/--params")
    p.add_argument("--starts", default=6, type=integer(1, 100), metavar="N", help="IPOPT starts per payload, in [1, 100] (default 6)")
    p.add_argument("--no-check", action="store_true",
                   help="skip the nonlinear check (band_T_opt_nonlinear_pct is NaN)")
    p.add_argument("--details", action="store_true",
                   help="add the columns improvement, T_peak_paper_pct, sag_paper_mm, f_peak_hz, support_share, sag_mm "
                        "and binding (the active constraints)")


add_arguments = arguments("masses", _own, "source", "output")


def parse_band(text: str) -> tuple[float, float]:
    """Parse ``LO:HI`` (Hz) and check ``0.5 <= LO < HI <= 200``.

    Parameters
    ----------
    text : str
        The option's value.
    """
    parts = str(text).strip().split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = (float(x) for x in parts)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError
    except ValueError:
        raise ValueError(f"--band: cannot parse {text!r}; expected LO:HI in Hz, e.g. 5:100") from None
    for v in (lo, hi):
        if not 0.5 <= v <= 200.0:
            raise ValueError(f"--band: {v:g} Hz is out of range; allowed [0.5, 200] Hz")
    if not hi > lo:
        raise ValueError(f"--band: {text!r} is empty; need LO < HI within [0.5, 200] Hz")
    return lo, hi


def run(args: argparse.Namespace):
    """Optimise the spring for every payload and check each optimum with the simulator.

    Parameters
    ----------
    args : argparse.Namespace
        ``--mass``, ``--band``, ``--constraints``, ``--stroke``, ``--peak``, ``--family``,
        ``--starts``, ``--no-check``, ``--details``, the set and the output options.

    Returns
    -------
    pandas.DataFrame
        One row per payload (:func:`pneustudy.design.results_frame`).
    """
    prepare_out(args)
    band = parse_band(args.band)
    ms = masses(args)
    if len(ms) > 50:
        raise ValueError(f"--mass: {len(ms)} payloads; allowed at most 50")
    if args.starts < 1 or args.starts > 100:
        raise ValueError(f"--starts: {args.starts} is out of range; allowed [1, 100]")
    from .. import design, params

    if args.family is not None:
        names = [n.strip() for n in str(args.family).split(",")]
        if not all(names):
            raise ValueError(f"--family: {args.family!r} has an empty name; expected NAME,NAME,... "
                             f"(sets: {', '.join(params.available())})")
        if len(names) == 1 and names[0] in params.families():
            base = list(params.load_family(names[0]).values())  # a named family: every member
        else:
            base = [params.load(n) for n in names]
    else:
        base = load_params(args)

    over = {}
    if args.stroke is not None:
        if not (math.isfinite(args.stroke) and args.stroke > 0):
            raise ValueError(f"--stroke: {args.stroke:g} mm is out of range; allowed (0, inf) mm")
        over["stroke"] = args.stroke * 1e-3
    if args.peak is not None:
        if not (math.isfinite(args.peak) and 100.0 < args.peak <= 1e8):
            raise ValueError(f"--peak: {args.peak:g} % is out of range; allowed (100, 1e8] %")
        over["peak_max"] = args.peak * 1e-2
    cons = design.load_constraints(args.constraints, **over)
    results = [design.optimise(float(m), band, base=base, cons=cons, starts=args.starts) for m in ms]
    check = None if args.no_check else design.confirm(results, progress=True)
    return design.results_frame(results, check, details=args.details)
