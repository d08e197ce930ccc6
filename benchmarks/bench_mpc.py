"""Per-step cost of the linear MPC (three casadi conic plugins) and of the NMPC (IPOPT).

Runs each controller in the closed loop on the nonlinear force-actuated rig (10 kg, 1.2 bar,
3 Hz, 5 mm, 1 kHz) and reports, per control step, the median and 95th percentile of

* the solver call alone (``controller.solve_times``), and
* the whole Python step (Kalman update + QP data + solver call + bookkeeping), measured
  around ``controller(t, meas)`` by the loop,

against a plain baseline: the LQR with the same Kalman filter (one matrix product per
step), which is what the MPC reduces to when no constraint is active. The horizon is stated
in each row. The targets at 1 kHz are a median step <= 0.5 ms (linear MPC) and <= 5 ms
(NMPC); a real-time 1 kHz loop would need the NMPC's p95 below 1 ms.

Run: ``.venv/bin/python benchmarks/bench_mpc.py`` (about a minute).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from pneustudy import active


class _Timed:
    """Wrap a controller and time each call."""

    def __init__(self, ctl):
        self.ctl = ctl
        self.name = ctl.name
        self.times = []

    def reset(self):
        self.ctl.reset()
        self.times = []

    def __call__(self, t, meas):
        t0 = time.perf_counter()
        u = self.ctl(t, meas)
        self.times.append(time.perf_counter() - t0)
        return u

    @property
    def failures(self):
        return self.ctl.failures

    @property
    def solve_times(self):
        return self.ctl.solve_times


def _row(label, horizon, timed, T):
    st = np.array(timed.solve_times) * 1e3 if timed.solve_times else np.array([np.nan])
    loop = np.array(timed.times) * 1e3
    return (f"{label:<16s} {horizon:>4d} {np.median(st):9.3f} {np.percentile(st, 95):9.3f} "
            f"{np.median(loop):9.3f} {np.percentile(loop, 95):9.3f} {timed.failures:6d} {T:8.2f}")


def main() -> None:
    warnings.simplefilter("ignore")
    plant = active.force_plant(10.0, 1.2)
    exc = active.Sine(3.0)
    print("per control step at 1 kHz, 10 kg / 1.2 bar, 3 Hz; times in ms")
    print(f"{'controller':<16s} {'N':>4s} {'solve_med':>9s} {'solve_p95':>9s} {'step_med':>9s} "
          f"{'step_p95':>9s} {'fails':>6s} {'T_pct':>8s}")
    base = _Timed(active.make_controller("lqr", plant))
    T = active.closed_loop(plant, base, exc, duration=1.5, settle=0.6).attrs["summary"]["T_pct"]
    base_med = float(np.median(base.times)) * 1e3
    print(_row("lqr (baseline)", 0, base, T))
    for plugin in ("daqp", "osqp", "qpoases"):
        timed = _Timed(active.make_controller("mpc", plant, horizon=30, plugin=plugin))
        T = active.closed_loop(plant, timed, exc, duration=1.5, settle=0.6).attrs["summary"]["T_pct"]
        line = _row(f"mpc/{plugin}", 30, timed, T)
        print(line + f"   step/baseline = {np.median(timed.times) * 1e3 / base_med:6.1f}x")
    timed = _Timed(active.make_controller("nmpc", plant, horizon=12))
    T = active.closed_loop(plant, timed, exc, duration=1.0, settle=0.4).attrs["summary"]["T_pct"]
    print(_row("nmpc/ipopt", 12, timed, T)
          + f"   step/baseline = {np.median(timed.times) * 1e3 / base_med:6.1f}x; "
          f"suboptimal (iteration limit) = {timed.ctl.suboptimal}")


if __name__ == "__main__":
    main()
