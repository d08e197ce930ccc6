"""Per-step cost of the linear MPC (three casadi conic plugins), the NMPC (IPOPT), the
real-time-iteration NMPC (one sqpmethod step) and the same NMPC in do-mpc (the peer).

Runs each controller in the closed loop on the nonlinear force-actuated rig (10 kg, 1.2 bar,
3 Hz, 5 mm, 1 kHz) and reports, per control step, the median and 95th percentile of

* the solver call alone (``controller.solve_times``), and
* the whole Python step (Kalman update + QP data + solver call + bookkeeping), measured
  around ``controller(t, meas)`` by the loop,

against a plain baseline: the LQR with the same Kalman filter (one matrix product per
step), which is what the MPC reduces to when no constraint is active. The horizon is stated
in each row. The targets at 1 kHz are a median step <= 0.5 ms (linear MPC) and, for the
real-time iteration, a median <= 1 ms and a 99th percentile <= 2 ms.

The peer: the NMPC's problem (same design plant step :func:`pneustudy.active._controllers._nmpc.nmpc_step`,
horizon, weights, terminal Riccati cost, command and rate bounds, soft stroke bound, IPOPT
with the same options, the same Kalman estimate) set up in do-mpc (``do_mpc.controller.MPC``
on a discrete model, the predicted bogie acceleration as a time-varying parameter) and run in
the same closed loop. do-mpc prices the stroke slack linearly (ours: linear + quadratic); the
bound is not reached at 3 Hz. Printed: both per-step times, both T and the ratios.

Besides wall-clock times (which the shared machine inflates: preemption), the CPU time of
the controller's thread per step is printed: its 99th percentile is what a dedicated
real-time core would see.

Run: ``.venv/bin/python benchmarks/bench_mpc.py`` (a few minutes under load).
"""

from __future__ import annotations

import time
import warnings

import casadi as ca
import numpy as np

from pneustudy import active
from pneustudy.active import ObserverController, lqr_gain


class DoMPC(ObserverController):
    """The NMPC of :class:`pneustudy.active._controllers._nmpc.NMPC` set up in do-mpc (the peer).

    Parameters
    ----------
    plant : Plant
    ref : NMPC
        Our NMPC: its design model, plant step ``F``, horizon, weights, bounds and IPOPT
        options are used.
    ai_decay, stroke_frac, slack_weight : float
        The values ``ref`` was built with.
    """

    name = "do-mpc"

    def __init__(self, plant, ref, *, ai_decay, stroke_frac, slack_weight):
        import do_mpc

        super().__init__(plant, ref.model)
        model = ref.model
        nx, N = model.nx, ref.horizon
        self.horizon = N
        w = ref.weights
        _, S, _ = lqr_gain(model, **w)
        ivi = model.index("vi")
        S = S.copy()
        S[ivi, :] = 0.0
        S[:, ivi] = 0.0
        m = do_mpc.model.Model("discrete", "SX")
        x = m.set_variable("_x", "x", shape=(nx, 1))
        u = m.set_variable("_u", "u")
        ai = m.set_variable("_tvp", "ai")
        m.set_rhs("x", ref.F(x, u, ai))
        m.setup()
        mpc = do_mpc.controller.MPC(m)
        opts = {k: v for k, v in ref.solver_options.items()}
        mpc.settings.n_horizon = N
        mpc.settings.t_step = plant.Ts
        mpc.settings.store_full_solution = False
        mpc.settings.nlpsol_opts = opts
        iv = model.index("v0")
        lim = plant.limit
        mpc.set_objective(lterm=w["q_v"] * x[iv] ** 2 + w["r"] * u ** 2,
                          mterm=x.T @ S @ x)
        mpc.bounds["lower", "_u", "u"] = -lim
        mpc.bounds["upper", "_u", "u"] = lim
        zmax = stroke_frac * plant.stroke
        pen = slack_weight * w["q_v"] / zmax
        mpc.set_nl_cons("z_hi", x[0], ub=zmax, soft_constraint=True, penalty_term_cons=pen)
        mpc.set_nl_cons("z_lo", -x[0], ub=zmax, soft_constraint=True, penalty_term_cons=pen)
        if "uprev" in model.names:
            iu = model.index("uprev")
            du = plant.rate_max * plant.Ts
            mpc.set_nl_cons("du_hi", u - x[iu], ub=du)
            mpc.set_nl_cons("du_lo", x[iu] - u, ub=du)
        mpc.scaling["_x", "x"] = ref._sc
        mpc.scaling["_u", "u"] = lim
        self._ai = 0.0
        tvp = mpc.get_tvp_template()
        decay = ai_decay

        def tvp_fun(t_now):
            for k in range(N + 1):
                tvp["_tvp", k, "ai"] = self._ai * decay**k
            return tvp

        mpc.set_tvp_fun(tvp_fun)
        mpc.setup()
        self.mpc = mpc
        self.reset()

    def reset(self):
        super().reset()
        self.suboptimal = 0
        if hasattr(self, "mpc"):
            self.mpc.reset_history()
            self.mpc.x0 = np.zeros(self.model.nx)
            self.mpc.set_initial_guess()

    def __call__(self, t, meas):
        self._ai = meas.ai
        return super().__call__(t, meas)

    def law(self, x):
        t0 = time.perf_counter()
        u = float(np.asarray(self.mpc.make_step(x.reshape(-1, 1))).ravel()[0])
        self.solve_times.append(time.perf_counter() - t0)
        st = self.mpc.solver_stats
        if not st.get("success", False) and st.get("return_status") != "Solved_To_Acceptable_Level":
            self.suboptimal += 1
        return u


def _row(label, horizon, timed, T):
    own = timed.ctl.solve_times  # the solver calls alone (empty for the LQR baseline)
    st = np.array(own) * 1e3 if own else np.array([np.nan])
    loop = np.array(timed.wall) * 1e3
    cpu = np.array(timed.cpu) * 1e3
    return (f"{label:<16s} {horizon:>4d} {np.median(st):9.3f} {np.percentile(st, 95):9.3f} "
            f"{np.median(loop):9.3f} {np.percentile(loop, 99):9.3f} {np.percentile(cpu, 99):9.3f} "
            f"{timed.failures:6d} {T:8.2f}")


def main() -> None:
    warnings.simplefilter("ignore")
    plant = active.force_plant(10.0, 1.2)
    exc = active.Sine(3.0)
    print("per control step at 1 kHz, 10 kg / 1.2 bar, 3 Hz; times in ms")
    print(f"{'controller':<16s} {'N':>4s} {'solve_med':>9s} {'solve_p95':>9s} {'step_med':>9s} "
          f"{'step_p99':>9s} {'cpu_p99':>9s} {'fails':>6s} {'T_pct':>8s}")
    base = active.Timed(active.make_controller("lqr", plant))
    T = active.closed_loop(plant, base, exc, duration=1.5, settle=0.6).attrs["summary"]["T_pct"]
    base_med = float(np.median(base.wall)) * 1e3
    print(_row("lqr (baseline)", 0, base, T))
    for plugin in ("daqp", "osqp", "qpoases"):
        timed = active.Timed(active.make_controller("mpc", plant, horizon=30, plugin=plugin))
        T = active.closed_loop(plant, timed, exc, duration=1.5, settle=0.6).attrs["summary"]["T_pct"]
        line = _row(f"mpc/{plugin}", 30, timed, T)
        print(line + f"   step/baseline = {np.median(timed.wall) * 1e3 / base_med:6.1f}x")
    shared = dict(ai_decay=0.9, stroke_frac=0.9, slack_weight=1e3)
    nmpc = active.make_controller("nmpc", plant, horizon=12, **shared)
    rti = active.make_controller("rti", plant, horizon=12, **shared)
    peer = DoMPC(plant, nmpc, **shared)
    steps = {}
    for label, ctl in (("nmpc/ipopt", nmpc), ("rti/sqp+daqp", rti), ("do-mpc/ipopt", peer)):
        steps[label] = _run(label, ctl, plant, exc, base_med)
    t0 = time.perf_counter()
    rti_jit = active.make_controller("rti", plant, horizon=12, jit=True, **shared)
    print(f"(rti jit: derivatives compiled with the system compiler in {time.perf_counter() - t0:.1f} s)")
    _run("rti/jit", rti_jit, plant, exc, base_med)
    _peer_lines(steps, ("nmpc/ipopt", "rti/sqp+daqp"))
    # the same two NLPs solved to a tight tolerance: the same solution (equal T), both slower
    print("IPOPT tol 1e-10 (acceptable 1e-10, max_iter 200) in both: the two NLPs are the same problem")
    tight = dict(nmpc.solver_options)
    tight.update({"ipopt.tol": 1e-10, "ipopt.acceptable_tol": 1e-10, "ipopt.max_iter": 200})
    nmpc.solver = ca.nlpsol("nmpc_tight", "ipopt", nmpc.nlp, tight)
    nmpc.solver_options = tight
    peer = DoMPC(plant, nmpc, **shared)
    steps = {}
    for label, ctl in (("nmpc/ipopt-tight", nmpc), ("do-mpc/ipopt-tight", peer)):
        steps[label] = _run(label, ctl, plant, exc, base_med)
    steps["rti/sqp+daqp"] = _run("rti/sqp+daqp", rti, plant, exc, base_med)
    _peer_lines(steps, ("nmpc/ipopt-tight", "rti/sqp+daqp"), peer="do-mpc/ipopt-tight")


def _run(label, ctl, plant, exc, base_med):
    timed = active.Timed(ctl)
    T = active.closed_loop(plant, timed, exc, duration=1.0, settle=0.4).attrs["summary"]["T_pct"]
    med = float(np.median(timed.wall)) * 1e3
    extra = f"; suboptimal (iteration limit) = {ctl.suboptimal}" if hasattr(ctl, "suboptimal") else ""
    print(_row(label, ctl.horizon, timed, T) + f"   step/baseline = {med / base_med:6.1f}x{extra}")
    return med, T


def _peer_lines(steps, ours, peer="do-mpc/ipopt"):
    d_med, d_T = steps[peer]
    for label in ours:
        med, T = steps[label]
        print(f"peer: {peer} step {d_med:.3f} ms / {label} step {med:.3f} ms = {d_med / med:.1f}x "
              f"(goal >= 3x); T {T:.2f} % (ours) vs {d_T:.2f} % (do-mpc), difference {T - d_T:+.2f} points")


if __name__ == "__main__":
    main()
