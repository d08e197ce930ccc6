"""``pneustudy active``: transmissibility of the actively controlled spring (pneustudy.active).

Runs the chosen controller on the nonlinear rig with a force actuator or a proportional
valve, with sensor noise and a one-sample delay at 1 kHz, and reports T at each frequency
with the actuator effort and the stroke; ``--timing`` adds the median and 99th percentile of
the controller's computation time per step (wall clock, so these two columns differ from
run to run; without them the CSV/JSON output is byte-identical for the same command). On a
shared machine the wall-clock tail is preemption: run under ``chrt -f 10`` (real-time
priority, as a real-time target runs its loop) to see the controller's own.

Ctrl-C stops the run (also inside an IPOPT solve, which would otherwise swallow it) with
exit status 130 and no output file.
"""

from __future__ import annotations

import argparse
import math
import signal

import numpy as np

from ._common import MAX_HORIZON, add_freq, arguments, horizon_options, inputs, integer, seed

NAME = "active"
HELP = "closed-loop transmissibility of an active spring (force actuator or valve)"
TABULAR = True
COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "controller", "actuator", "T_pct", "peak_force_n",
           "peak_stroke_mm"]
#: Columns added by ``--timing`` (ms per control step; wall clock, not reproducible).
TIMING_COLUMNS = ["solve_ms_median", "solve_ms_p99"]
CONTROLLERS = ("passive", "skyhook", "pid", "lqr", "hinf", "ff", "mpc", "nmpc", "rti", "ocp")
#: Controllers that take ``--horizon``.
HORIZON_CONTROLLERS = ("mpc", "nmpc", "rti")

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
        ``COLUMNS`` (+ ``TIMING_COLUMNS`` with ``--timing``), one row per frequency.
    """
    import pandas as pd

    base, m, pressure, f = inputs(args, limit=MAX_FREQS)
    limits = {}
    if args.f_max is not None:
        if args.actuator != "force":
            raise ValueError(f"--f-max: only for --actuator force, not {args.actuator}")
        if not (args.f_max > 0 and args.f_max <= 1e5):
            raise ValueError(f"--f-max: {args.f_max:g} N is out of range; allowed (0, 1e5] N")
        limits["f_max"] = args.f_max
    if args.mdot_max is not None:
        if args.actuator != "valve":
            raise ValueError(f"--mdot-max: only for --actuator valve, not {args.actuator}")
        if not (args.mdot_max > 0 and args.mdot_max <= 1000):
            raise ValueError(f"--mdot-max: {args.mdot_max:g} g/s is out of range; allowed (0, 1000] g/s")
        limits["mdot_max"] = args.mdot_max * 1e-3
    opts = horizon_options(args, HORIZON_CONTROLLERS)
    from .. import active

    plant = active.make_plant(args.actuator, m, pressure, params=base, **limits)
    check_freqs(f, plant.Ts)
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
            trace = active.closed_loop(plant, timed, active.Sine(float(fi)), seed=args.seed)
            row = dict(trace.attrs["summary"])
            if not math.isfinite(row["T_pct"]):
                raise RuntimeError(f"controller {args.controller!r}: T is not finite at {fi:g} Hz")
            st = np.asarray(timed.solve_times, float) * 1e3
            row["solve_ms_median"] = float(np.median(st))
            row["solve_ms_p99"] = float(np.percentile(st, 99))
            rows.append(row)
    cols = COLUMNS + (TIMING_COLUMNS if args.timing else [])
    return pd.DataFrame(rows)[cols]
