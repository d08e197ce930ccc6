"""``pneustudy active``: transmissibility of the actively controlled spring (pneustudy.active).

Runs the chosen controller on the nonlinear rig with a force actuator or a proportional
valve, with sensor noise and a one-sample delay at 1 kHz, and reports T at each frequency
with the actuator effort, the stroke and the median computation time per step.
"""

from __future__ import annotations

import argparse

from ._common import (add_freq, add_operating_point, add_output, add_param_source, check_grid_size,
                      freqs_hz, load_params, masses, prepare_out, pressures)

NAME = "active"
HELP = "closed-loop transmissibility of an active spring (force actuator or valve)"
TABULAR = True
COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "controller", "actuator", "T_pct", "peak_force_n",
           "peak_stroke_mm", "solve_ms_median"]
CONTROLLERS = ("passive", "skyhook", "pid", "lqr", "hinf", "mpc", "nmpc", "ocp")

#: Most frequencies one call accepts (each is a closed-loop simulation of about 1-4 s).
MAX_FREQS = 200


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add this command's options to its sub-parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    """
    p.add_argument("--controller", required=True, choices=CONTROLLERS,
                   help="controller (ocp: the open-loop optimum with the disturbance known, a lower bound)")
    p.add_argument("--actuator", default="force", choices=("force", "valve"),
                   help="force: 100 N voice coil in parallel; valve: +-3 g/s proportional flow valve")
    add_operating_point(p)
    add_freq(p)
    p.add_argument("--horizon", type=int, default=None, help="MPC/NMPC horizon in samples (>= 1)")
    p.add_argument("--f-max", type=float, default=None, metavar="N",
                   help="force actuator limit in N (default 100)")
    p.add_argument("--mdot-max", type=float, default=None, metavar="G_PER_S",
                   help="valve flow limit in g/s (default 3)")
    p.add_argument("--seed", type=int, default=0, help="sensor noise seed (default 0)")
    add_param_source(p)
    for action in p._actions:  # the active plants start from the study's adopted set
        if action.dest == "set":
            action.default = "adopted"
            action.help = "named parameter set in data/params (default: adopted)"
    add_output(p)


def run(args: argparse.Namespace):
    """Design the controller at the operating point and evaluate it at every frequency.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options.

    Returns
    -------
    pandas.DataFrame
        ``COLUMNS``, one row per frequency.
    """
    prepare_out(args)
    base = load_params(args)
    if "," in args.mass or ":" in args.mass:
        raise ValueError("--mass: give one payload in kg")
    (m,) = masses(args)
    ps = pressures(args, base.gas.p_atm / 1e5)
    if len(ps) != 1:
        raise ValueError("--pressure: give one absolute pressure in bar")
    f = freqs_hz(args)
    check_grid_size(len(f), args, limit=MAX_FREQS)
    limits = {}
    if args.f_max is not None:
        if not args.f_max > 0:
            raise ValueError(f"--f-max: {args.f_max:g} N is out of range; allowed (0, 1e5] N")
        limits["f_max"] = args.f_max
    if args.mdot_max is not None:
        if not args.mdot_max > 0:
            raise ValueError(f"--mdot-max: {args.mdot_max:g} g/s is out of range; allowed (0, 1000] g/s")
        limits["mdot_max"] = args.mdot_max * 1e-3
    opts = {}
    if args.horizon is not None:
        if args.controller not in ("mpc", "nmpc"):
            raise ValueError(f"--horizon: only for --controller mpc or nmpc, not {args.controller}")
        if args.horizon < 1:
            raise ValueError(f"--horizon: {args.horizon} is out of range; allowed an integer >= 1")
        opts["horizon"] = args.horizon
    from .. import active

    plant = active.make_plant(args.actuator, float(m), float(ps[0]), params=base, **limits)
    ctl = active.make_controller(args.controller, plant, **opts)
    df = active.evaluate(plant, ctl, f, seed=args.seed)
    return df[COLUMNS]
