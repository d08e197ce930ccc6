"""``pneustudy active``: transmissibility of the actively controlled spring (pneustudy.active).

Runs the chosen controller on the nonlinear rig with a force actuator or a proportional
valve, with sensor noise and a one-sample delay at 1 kHz, and reports T at each frequency
with the actuator effort and the stroke; ``--timing`` adds the median and 99th percentile of
the controller's computation time per step (wall clock, so these two columns differ from
run to run; without them the CSV/JSON output is byte-identical for the same command). On a
shared machine the wall-clock tail is preemption: run under ``chrt -f 10`` (real-time
priority, as a real-time target runs its loop) to see the controller's own.

With ``--family NAME`` and/or ``--mismatch FRAC`` the controller is designed once on the
nominal member and run on every member of the family and on the nominal set with the
rubber's stiffness, damping coefficient and order each moved by ``+-FRAC`` (the 8 corners),
with the passive spring beside it at every point, in ``--jobs`` worker processes: one row per
point and frequency (``member``, ``mismatch`` columns; ``--worst``: the worst point per
frequency instead). A run with a limit violation, a controller fallback or an end stop is
marked ``failed`` (``violations``, ``fallbacks``, ``limit_hit`` say which).

Ctrl-C stops the run (also inside an IPOPT solve, which would otherwise swallow it) with
exit status 130 and no output file.
"""

from __future__ import annotations

import argparse
import math
import signal

import numpy as np

from ._common import MAX_HORIZON, add_freq, arguments, horizon_options, inputs, integer, seed
from ._status import add_strict, check_status

NAME = "active"
HELP = "closed-loop transmissibility of an active spring (force actuator or valve)"
TABULAR = True
COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "controller", "actuator", "T_pct", "peak_force_n",
           "peak_stroke_mm", "status", "T_payload_pct", "violations", "fallbacks", "limit_hit", "failed"]
#: Columns added by ``--timing`` (ms per control step; wall clock, not reproducible).
TIMING_COLUMNS = ["solve_ms_median", "solve_ms_p99"]


class _Registry:
    """The controller names of ``pneustudy.active.CONTROLLERS``, read when first needed
    (``--help`` or a parsed ``--controller``), so that building the parser does not import
    the controllers."""

    def _names(self) -> tuple[str, ...]:
        from ..active import controller_names

        return controller_names()

    def __contains__(self, name: object) -> bool:
        return name in self._names()

    def __iter__(self):
        return iter(self._names())


#: ``--controller`` choices: the one registry (``pneustudy.active.CONTROLLERS``).
CONTROLLERS = _Registry()
#: Controllers that take ``--horizon``.
HORIZON_CONTROLLERS = ("mpc", "nmpc", "rti")

#: Largest ``--mismatch`` fraction.
MAX_MISMATCH = 0.9

#: Most frequencies one call accepts (each is a closed-loop simulation of about 1-10 s).
MAX_FREQS = 200
#: Lowest excitation frequency (Hz): a run lasts about 5 periods (10 s at 0.5 Hz, about
#: 10^4 control steps; an NMPC step costs milliseconds), lower ones would take minutes.
F_MIN_HZ = 0.5
#: Fewest control samples per excitation period: the highest frequency is ``fs / 5`` (200 Hz
#: at 1 kHz); closer to Nyquist the one-sample delay alone is more than 70 degrees.
MIN_SAMPLES_PER_PERIOD = 5


def _controller(p: argparse.ArgumentParser) -> None:
    """``--controller``."""
    p.add_argument("--controller", required=True, choices=CONTROLLERS,
                   help="controller (ocp: the open-loop optimum with the disturbance known, a lower bound)")


def _own(p: argparse.ArgumentParser) -> None:
    """``--freq`` (at most :data:`MAX_FREQS` without ``--yes``), ``--horizon``, the limits, ``--seed``, ``--timing``."""
    add_freq(p, limit=MAX_FREQS)
    p.add_argument("--horizon", type=integer(1, MAX_HORIZON), default=None,
                   help=f"MPC/NMPC/RTI horizon in samples, in [1, {MAX_HORIZON}]")
    p.add_argument("--f-max", type=float, default=None, metavar="N",
                   help="force actuator limit in N, in (0, 1e5] (default 100; --actuator force only)")
    p.add_argument("--mdot-max", type=float, default=None, metavar="G_PER_S",
                   help="valve flow limit in g/s, in (0, 1000] (default 3; --actuator valve only)")
    p.add_argument("--seed", type=seed, default=0, help="sensor noise seed, an integer in [0, 2**32) (default 0)")
    p.add_argument("--timing", action="store_true",
                   help="add solve_ms_median and solve_ms_p99 (controller time per step, ms; wall "
                        "clock, so these columns differ from run to run)")
    add_strict(p)
    p.add_argument("--family", default=None, metavar="NAME",
                   help="run on every member of this family of parameter sets (designed on its nominal member; "
                        "default: the one set of --set/--params)")
    p.add_argument("--mismatch", type=float, default=None, metavar="FRAC",
                   help=f"also run on the nominal set with rubber E, b and alpha each moved by +-FRAC "
                        f"(the 8 corners), FRAC in (0, {MAX_MISMATCH:g}] (default: none)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="worker processes for --family/--mismatch, an integer >= 1 (default: the usable CPUs)")
    p.add_argument("--worst", action="store_true",
                   help="with --family/--mismatch: the worst point per frequency instead of every point (default: every point)")


add_arguments = arguments(_controller, "actuator", "point", _own, "source", "output")


class _Interrupt:
    """SIGINT during the run: remember it, raise KeyboardInterrupt at the next control step.

    IPOPT checks for interrupts itself and ends its solve with ``User_Requested_Stop``; the
    NMPC takes that for a failed solve and carries on, so the signal would be lost. The
    handler records it and the timed controller of :func:`run` raises after the call returns.
    """

    def __init__(self) -> None:
        self.hit = False
        self._old = None

    def _handler(self, signum, frame) -> None:
        self.hit = True
        raise KeyboardInterrupt

    def __enter__(self) -> "_Interrupt":
        try:
            self._old = signal.signal(signal.SIGINT, self._handler)
        except ValueError:  # not the main thread: leave the handler alone
            self._old = None
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        if self.hit and exc_type is not None and not issubclass(exc_type, KeyboardInterrupt):
            # the KeyboardInterrupt raised by the handler inside a C callback (casadi's
            # DM.__array__, IPOPT) surfaces as SystemError or RuntimeError: it is still Ctrl-C
            raise KeyboardInterrupt from None


def check_freqs(f: np.ndarray, Ts: float) -> None:
    """Refuse frequencies the 1 kHz loop cannot represent or that would take minutes.

    Parameters
    ----------
    f : numpy.ndarray
        Frequencies (Hz).
    Ts : float
        Control period (s).
    """
    hi = 1.0 / (MIN_SAMPLES_PER_PERIOD * Ts)
    for v in f:
        if not F_MIN_HZ <= v <= hi:
            raise ValueError(
                f"--freq: {v:g} Hz is out of range; allowed [{F_MIN_HZ:g}, {hi:g}] Hz (at least "
                f"{MIN_SAMPLES_PER_PERIOD} samples per period of the {1 / Ts:g} Hz loop; below "
                f"{F_MIN_HZ:g} Hz a run would take minutes)")


def run(args: argparse.Namespace):
    """Design the controller at the operating point and evaluate it at every frequency.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options.

    Returns
    -------
    pandas.DataFrame
        ``COLUMNS`` (+ ``TIMING_COLUMNS`` with ``--timing``), one row per frequency; with
        ``--family``/``--mismatch`` ``pneustudy.active.FAMILY_COLUMNS`` (one row per point
        and frequency) or, with ``--worst``, ``pneustudy.active.WORST_COLUMNS``.
    """
    import pandas as pd

    base, m, pressure, f = inputs(args, limit=MAX_FREQS)
    limits = {}
    from .. import actuators

    options = actuators.get(args.actuator).options
    if args.f_max is not None:
        if "f_max" not in options:
            raise ValueError(f"--f-max: only for an actuator with f_max (force), not {args.actuator}")
        if not (args.f_max > 0 and args.f_max <= 1e5):
            raise ValueError(f"--f-max: {args.f_max:g} N is out of range; allowed (0, 1e5] N")
        limits["f_max"] = args.f_max
    if args.mdot_max is not None:
        if "mdot_max" not in options:
            raise ValueError(f"--mdot-max: only for an actuator with mdot_max (valve), not {args.actuator}")
        if not (args.mdot_max > 0 and args.mdot_max <= 1000):
            raise ValueError(f"--mdot-max: {args.mdot_max:g} g/s is out of range; allowed (0, 1000] g/s")
        limits["mdot_max"] = args.mdot_max * 1e-3
    opts = horizon_options(args, HORIZON_CONTROLLERS)
    across = args.family is not None or args.mismatch is not None
    if args.mismatch is not None and not (0 < args.mismatch <= MAX_MISMATCH):
        raise ValueError(f"--mismatch: {args.mismatch:g} is out of range; allowed (0, {MAX_MISMATCH:g}]")
    if args.jobs is not None and not across:
        raise ValueError("--jobs: only with --family or --mismatch")
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs: {args.jobs} is out of range; allowed an integer >= 1")
    if args.worst and not across:
        raise ValueError("--worst: only with --family or --mismatch")
    if args.family is not None and ({"set", "params"} & set(getattr(args, "_given", set()))):
        raise ValueError("--family: not with --set/--params (the family's nominal member is the design set)")
    if across and args.timing:
        raise ValueError("--timing: not with --family/--mismatch (solve_ms_median is in the table)")
    from .. import active

    if args.family is not None:
        active.family_sets(args.family)  # an unknown family: one line before any run
    plant = active.make_plant(args.actuator, m, pressure, params=base, **limits)
    check_freqs(f, plant.Ts)
    if across:
        table = active.evaluate_family(plant, args.controller, f, family=args.family, mismatch=args.mismatch,
                                       seed=args.seed, options=opts, n_jobs=args.jobs)
        return active.worst_case(table) if args.worst else table
    ctl = active.make_controller(args.controller, plant, **opts)

    class _Guarded(active.Timed):
        """Timed, and a Ctrl-C noticed during the call raises when the call returns."""

        def __call__(self, t, meas):
            u = super().__call__(t, meas)
            if intr.hit:
                raise KeyboardInterrupt
            return u

    rows = []
    with _Interrupt() as intr:
        timed = _Guarded(ctl)
        for fi in f:
            row, trace = active.scan_row(plant, timed, active.Sine(float(fi)), seed=args.seed, with_result=True)
            if row["status"] == "ok" and not math.isfinite(row["T_pct"]):
                raise RuntimeError(f"controller {args.controller!r}: T is not finite at {fi:g} Hz")
            st = np.asarray(timed.solve_times, float) * 1e3
            row["solve_ms_median"] = float(np.median(st)) if st.size else math.nan
            row["solve_ms_p99"] = float(np.percentile(st, 99)) if st.size else math.nan
            if trace is None:  # stopped by a guard of the rig: the status says which
                row.update(T_payload_pct=math.nan, violations=0, fallbacks=0, limit_hit="", failed=True)
            else:
                viol, which = active.limit_report(plant, trace.timeseries)
                row.update(T_payload_pct=active.payload_T(trace) if row["status"] == "ok" else math.nan,
                           violations=viol, fallbacks=int(row["failures"]), limit_hit=which,
                           failed=bool(viol or row["failures"]))
            rows.append(row)
    cols = COLUMNS + (TIMING_COLUMNS if args.timing else [])
    return check_status(pd.DataFrame(rows)[cols], args)
