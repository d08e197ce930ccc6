"""Nonlinear MPC: casadi ``nlpsol`` with IPOPT, multiple shooting, warm start (private module)."""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np

from ... import laws
from . import ObserverController, lqr_gain, state_scaling, with_settings
from .._design_model import design_model
from .._plants import Plant

NMPC_BAND = (1.0, 2000.0)
#: Prediction models of ``NMPC`` and :class:`~pneustudy.active.RTI`: ``"design"`` (the
#: reduced design plant of :func:`nmpc_step`, observer-based, real time) and ``"rig"`` (the
#: exact plant step, :mod:`pneustudy.casadi_rig`, exact state feedback; far from real time).
NMPC_MODELS = ("design", "rig")
NMPC_WEIGHTS = {
    "force": dict(q_v=1.0, q_a=0.0, q_z=0.0, r=1e-8),
    "valve": dict(q_v=1.0, q_a=0.0, q_z=0.0, r=1e-2),
}


def nmpc_step(plant: Plant, model, ca):
    """casadi Function ``F(x, u, ai) -> x+``: one sample of the nonlinear design plant.

    States as in ``model`` (:func:`pneustudy.active.design_model` with ``order = 1``: a
    reduced, 3-state Oustaloup filter of the rubber over ``NMPC_BAND``; the compliant mount's
    two states are kept in full). The spring forces are the nonlinear ones of Eq 2, 10, 17,
    21 (sealed polytropic chamber for the force plant; the pressure state with the polytropic
    energy balance for the valve); the fractional damping and the mount are linear; friction
    and the valve capacity are left out (nonsmooth). One RK4 step of ``Ts``; the
    fast current loop of the force actuator is integrated exactly.

    Parameters
    ----------
    plant : Plant
    model : DesignModel
    ca : module
        ``casadi``.
    """
    nx = model.nx
    names = model.names
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u")
    ai = ca.SX.sym("ai")
    iv, ivi = names.index("v0"), names.index("vi")
    Ac, _, Gc = model.cont
    nc = Ac.shape[0]
    act, rig = plant.actuator, plant.rig
    idx = {nm: i for i, nm in enumerate(names)}
    Ts = plant.Ts
    m = plant.m
    # the linear platform row without its elastic spring and actuator terms: the fractional
    # damping (filter states, z' or z) and the mount force, which stay linear
    k_lin = rig.k_rubber + rig.k_support + (rig.k_gas if act.sealed else 0.0)
    a0_rest = np.array(Ac[iv], float)
    a0_rest[0] += k_lin / m
    a0_rest[idx[act.force_state]] = 0.0
    lin_rows = [i for i in range(nc) if i != iv and names[i] not in act.states]

    def f_sym(xc, drive):
        z = xc[0]
        w = xc[iv] - xc[ivi]
        V = rig.V_con + rig.V_slope * (rig.L2 + z)
        Fr = rig.n * (laws.rubber_elastic_force(rig.L2 + z, rig.C_rub, rig.c2_rub, rig.h0)
                      - float(laws.rubber_elastic_force(rig.L2, rig.C_rub, rig.c2_rub, rig.h0)))
        xs = xc[:nc]
        F_act, d_act = act.casadi_rhs(rig, xc, idx, w, V, drive)
        d = [None] * nx
        for i in lin_rows:  # z, mount, filter states, bogie velocity: linear
            d[i] = ca.dot(ca.DM(Ac[i]), xs) + (ai if Gc[i] else 0.0)
        d[iv] = (Fr - rig.k_support * z + F_act) / m + ca.dot(ca.DM(a0_rest), xs)
        for i, di in d_act.items():
            d[i] = di
        if "uprev" in names:
            d[names.index("uprev")] = 0.0
        return ca.vertcat(*d)

    def f(xc, drive):
        # pneustudy.laws are numpy expressions; on casadi symbols numpy dispatches to casadi
        # (casadi's legacy numpy mode, which it announces once with a FutureWarning)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="(?s).*numpy function was called on a casadi value",
                                    category=FutureWarning)
            return f_sym(xc, drive)

    up = x[names.index("uprev")] if "uprev" in names else u
    xn = act.casadi_step(f, x, up, Ts, idx)
    if "uprev" in names:
        xn[names.index("uprev")] = u
    return ca.Function("F", [x, u, ai], [xn])


def _rollout_function(F, nx: int, N: int, su: float, ai_decay: float, ca):
    """Forward simulation of a command sequence (the warm start's states made to satisfy the
    dynamics from the new estimate: a shifted plan alone does not)."""
    xr = ca.SX.sym("xr", nx)
    Ur = ca.SX.sym("Ur", N)
    ar = ca.SX.sym("ar")
    cols = [xr]
    for j in range(N):
        cols.append(F(cols[-1], Ur[j] * su, ar * ai_decay**j))
    return ca.Function("rollout", [xr, Ur, ar], [ca.horzcat(*cols)])


@dataclass(frozen=True)
class NMPCSettings:
    """Settings of ``NMPC`` (``NMPC(plant, NMPCSettings(horizon=8))`` or ``horizon=8``).

    Attributes
    ----------
    horizon : int
        ``N >= 1`` samples.
    weights : dict, optional
        ``q_v, q_a, q_z, r``; default ``NMPC_WEIGHTS`` of the actuator's family.
    ai_decay : float
        Predicted bogie acceleration ``ai rho^j``, ``rho`` in ``[0, 1]``.
    stroke_frac : float
        Fraction of the stroke used as the bound, in ``(0, 1]``.
    max_iter : int
        IPOPT iteration limit per solve.
    kf : dict, optional
        Keyword arguments of :func:`pneustudy.active.kalman_filter`.
    slack_weight : float
        Price of the stroke/pressure slack, relative to ``q_v`` (> 0).
    model : {'design', 'rig'}
        Prediction model.
    """

    horizon: int = 12
    weights: dict | None = None
    ai_decay: float = 0.9
    stroke_frac: float = 0.9
    max_iter: int = 15
    kf: dict | None = None
    slack_weight: float = 1e3
    model: str = "design"

    def __post_init__(self) -> None:
        if self.model not in NMPC_MODELS:
            raise ValueError(f"model: {self.model!r} is not allowed; allowed: {', '.join(NMPC_MODELS)}")
        h = self.horizon
        if isinstance(h, bool) or not isinstance(h, (int, np.integer)) or h < 1:
            raise ValueError(f"horizon: {h!r} is out of range; allowed an integer >= 1")
        object.__setattr__(self, "horizon", int(h))
        if not 0 <= self.ai_decay <= 1:
            raise ValueError(f"ai_decay: {self.ai_decay!r} is out of range; allowed [0, 1]")
        if not self.slack_weight > 0:
            raise ValueError(f"slack_weight: {self.slack_weight!r} is out of range; allowed > 0")
        if not 0 < self.stroke_frac <= 1:
            raise ValueError(f"stroke_frac: {self.stroke_frac!r} is out of range; allowed (0, 1]")


class NMPC(ObserverController):
    """Nonlinear MPC on the nonlinear design plant, IPOPT, multiple shooting, warm-started.

    Variables ``X_0..X_N`` and ``U_0..U_{N-1}``; ``X_0`` fixed to the Kalman estimate,
    ``X_{j+1} = F(X_j, U_j, ai rho^j)`` (:func:`nmpc_step`), ``|U_j| <= limit``,
    ``|U_j - U_{j-1}| <= rate_max Ts`` (force), ``|z_j| <= stroke_frac stroke`` and (valve)
    ``p_j >= p_atm + 5 kPa``, the last two soft (a slack priced by ``slack_weight``). Cost
    ``sum q_v v0_j^2 + r U_j^2 + X_N' S X_N`` with ``S`` the LQR Riccati matrix of the
    linearisation (bogie rows removed). Each solve starts from the previous solution shifted
    by one sample (primal and dual). A failed solve keeps the previous command and is
    counted in ``failures``.

    Parameters
    ----------
    plant : Plant
    settings : NMPCSettings, optional
        Default ``NMPCSettings()``.
    **overrides
        Fields of :class:`NMPCSettings` (``horizon``, ``weights``, ``ai_decay``,
        ``stroke_frac``, ``max_iter``, ``kf``, ``slack_weight``, ``model``), e.g. ``horizon=8``.

    Notes
    -----
    ``max_iter``: an iterate that reaches it but satisfies the dynamics is used and counted
    in ``suboptimal`` (a real-time compromise).
    ``model``: the prediction model. ``"design"`` (default): the reduced design plant above, on the
        Kalman estimate. ``"rig"``: the exact plant step as a casadi expression
        (:mod:`pneustudy.casadi_rig`, equal to the closed loop's compiled step to 1e-9),
        condensed to single shooting, on the plant's own state read at each sample
        (exact state feedback: the controller must be run by
        :func:`~pneustudy.active.closed_loop`, which binds it to the plant). Its problem is
        built when bound: single shooting over the horizon, the Gauss-Newton Hessian, no
        terminal Riccati cost. Far from real time (see ``benchmarks/bench_nmpc_models.py``).
    """

    name = "nmpc"

    Settings = NMPCSettings

    def __init__(self, plant: Plant, settings: NMPCSettings | None = None, **overrides) -> None:
        import casadi as ca

        self.settings = st = with_settings(self.Settings, settings, overrides)
        self.prediction_model = kind = st.model
        model = design_model(plant, order=1, band=NMPC_BAND)
        super().__init__(plant, model, st.kf)
        self.horizon = st.horizon
        self.weights = dict(NMPC_WEIGHTS[plant.actuator.family], **(st.weights or {}))
        self.ai_decay, self.stroke_frac = float(st.ai_decay), float(st.stroke_frac)
        self.slack_weight, self.max_iter = float(st.slack_weight), int(st.max_iter)
        if kind == "rig":
            self._rig = None
            self._bound = None
            self.reset()
            return
        K, S, Q = lqr_gain(model, **self.weights)
        ivi = model.index("vi")
        S = S.copy()
        S[ivi, :] = 0.0
        S[:, ivi] = 0.0
        self.K_lqr = K[0]
        self.F = nmpc_step(plant, model, ca)
        self._build_nlp(S, ca)
        self._ai_now = 0.0
        self.reset()

    def _build_nlp(self, S: np.ndarray, ca) -> None:
        """The multiple-shooting NLP, its IPOPT solver, the bounds and the rollout Function."""
        plant, model, N, F = self.plant, self.model, self.horizon, self.F
        ai_decay, slack_weight = self.ai_decay, self.slack_weight
        nx = model.nx
        su = plant.limit
        # decision variables scaled to order one (states by their typical magnitudes, the
        # command by the limit, the dynamics residuals by the state scale): the raw problem
        # mixes 1e-3 m with 1e4 Pa and took IPOPT past its iteration limit
        sc = state_scaling(model)
        self._sc = sc
        scd = ca.DM(sc)
        Xs = ca.SX.sym("X", nx, N + 1)
        X = ca.diag(scd) @ Xs
        U = ca.SX.sym("U", N)  # scaled by the limit
        Ez = ca.SX.sym("Ez", N)  # stroke slack (fraction of the stroke), penalised
        P = ca.SX.sym("P", nx + 1)
        x0, ai = P[:nx], P[nx]
        iv = model.index("v0")
        r = self.weights["r"]
        J = 0
        g = [(X[:, 0] - x0) / scd]
        zmax = self.stroke_frac * plant.stroke
        floor = not plant.actuator.sealed  # the actuator drives the pressure: keep it above ambient
        idp = model.index(plant.actuator.force_state)
        p_margin = 5.0e3  # Pa above ambient
        stroke_rows = []
        for j in range(N):
            g.append((X[:, j + 1] - F(X[:, j], U[j] * su, ai * ai_decay**j)) / scd)
            J += r * (U[j] * su) ** 2
            if j >= 1:
                J += self.weights["q_v"] * X[iv, j] ** 2
            # soft stroke bound: |z| <= zmax (1 + slack), slack >= 0 at a steep price
            stroke_rows.append(X[0, j + 1] / zmax - Ez[j])
            stroke_rows.append(X[0, j + 1] / zmax + Ez[j])
            if floor:  # soft floor on the chamber pressure: p >= p_atm + p_margin (same slack)
                stroke_rows.append((plant.P_eq + X[idp, j + 1] - plant.p_atm) / p_margin + Ez[j])
        J += ca.mtimes([X[:, N].T, ca.DM(S), X[:, N]])
        # price of the slack: a unit of slack costs 1e3 times the q_v cost of 1 m/s
        J += slack_weight * self.weights["q_v"] * (ca.sumsqr(Ez) + ca.sum1(Ez))
        rate_rows = []
        if math.isfinite(plant.actuator.slew_limit):
            up = X[model.index("uprev"), 0] / su if "uprev" in model.names else 0
            rate_rows.append(U[0] - up)
            for j in range(1, N):
                rate_rows.append(U[j] - U[j - 1])
        gg = ca.vertcat(*g, *stroke_rows, *rate_rows)
        self._ng_eq = nx * (N + 1)
        self._n_stroke = len(stroke_rows)
        self._n_rate = len(rate_rows)
        w = ca.vertcat(ca.reshape(Xs, -1, 1), U, Ez)
        self._rollout = _rollout_function(F, nx, N, su, ai_decay, ca)
        nlp = {"x": w, "f": J, "g": gg, "p": P}
        self.nlp = nlp  # the NLP itself (the real-time iteration in _rti solves it too)
        opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes",
                "ipopt.max_iter": self.max_iter, "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e-4,
                "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-4,
                "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6,
                "ipopt.nlp_scaling_method": "gradient-based", "error_on_fail": False}
        self.solver_options = opts  # (also used by the do-mpc peer in benchmarks/bench_mpc.py)
        self.solver = ca.nlpsol("nmpc", "ipopt", nlp, opts)
        nw = nx * (N + 1) + 2 * N
        lbw = -np.inf * np.ones(nw)
        ubw = np.inf * np.ones(nw)
        iu = nx * (N + 1)
        lbw[iu:iu + N] = -1.0
        ubw[iu:iu + N] = 1.0
        lbw[iu + N:] = 0.0
        self._lbw, self._ubw = lbw, ubw
        du = plant.actuator.slew_limit * plant.Ts / su
        lbs = np.tile([-np.inf, -1.0] + ([1.0] if floor else []), N)
        ubs = np.tile([1.0, np.inf] + ([np.inf] if floor else []), N)
        self._lbg = np.concatenate([np.zeros(self._ng_eq), lbs, -du * np.ones(self._n_rate)])
        self._ubg = np.concatenate([np.zeros(self._ng_eq), ubs, du * np.ones(self._n_rate)])
        self._nx, self._nw = nx, nw

    def reset(self) -> None:
        """Zero the estimate, the warm start and the statistics."""
        super().reset()
        self._w0 = None
        self._lam_x = None
        self._lam_g = None
        self._plan = []
        self.suboptimal = 0
        self._queue = [0.0] * int(self.plant.sensors.delay_steps)

    def __call__(self, t: float, meas) -> float:
        self._ai_now = meas.ai
        if self.prediction_model == "rig":
            return self._call_rig(meas)
        return super().__call__(t, meas)

    # -- model="rig": the exact plant step, exact state feedback (see _nmpc_rig) -------------

    def bind_plant(self, plant_arrays: dict) -> None:
        """Bind a ``model="rig"`` controller to the plant it controls (the closed loop calls this).

        Builds the problem on the plant's step (its exponential tail depends on the run's
        length; rebuilt only when the step changes). A ``model="design"`` controller ignores it.

        Parameters
        ----------
        plant_arrays : dict
            ``arrays`` (:meth:`pneustudy.simulate.RigStepper.kernel_arrays`), ``act``
            (packed add-on), ``xa`` (add-on state), ``xi``, ``vi`` (bogie at every step),
            ``h``, ``nsub``.
        """
        if self.prediction_model != "rig":
            return
        import casadi as ca

        from ._nmpc_rig import rig_problem

        arr = plant_arrays["arrays"]
        step = {"prm": np.array(arr["prm"]), "act": np.asarray(plant_arrays["act"], float), "w": arr["w"],
                "r": arr["r"], "d": arr["d"], "h": float(plant_arrays["h"]), "nsub": int(plant_arrays["nsub"])}
        key = tuple(np.asarray(step[k], float).tobytes() for k in ("prm", "act", "w", "r", "d")) + (
            step["h"], step["nsub"])
        if self._rig is None or self._rig["key"] != key:
            t0 = time.perf_counter()
            prob = rig_problem(self, step, ca)
            prob["key"] = key
            prob["solver"] = self._rig_solver(prob, ca)
            prob["build_s"] = time.perf_counter() - t0
            self._rig = prob
        self._bound = plant_arrays

    def _rig_solver(self, prob: dict, ca):
        """IPOPT on the condensed problem, the Gauss-Newton Hessian (RTI overrides)."""
        opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": self.max_iter,
                "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e-4, "hess_lag": prob["hess_triu"],
                "ipopt.nlp_scaling_method": "gradient-based", "error_on_fail": False}
        return ca.nlpsol("nmpc_rig", "ipopt", prob["nlp"], opts)

    def _call_rig(self, meas) -> float:
        from ._nmpc_rig import rig_state

        b = self._bound
        if b is None:
            raise RuntimeError("model='rig': the controller reads the plant's state; run it with "
                               "active.closed_loop, which binds it to the plant")
        prob = self._rig
        arr = b["arrays"]
        x = rig_state(prob["names"], arr, b["xa"])
        k = int(round(arr["st"][4]))
        p = np.concatenate([x, self._queue, [self.u_prev, meas.ai, b["xi"][k], b["vi"][k]]])
        self._bounds = lo, hi = self.command_bounds(meas)
        u = self._law_rig(p, lo, hi)
        u = lo if u < lo else (hi if u > hi else u)
        self.u_prev = u
        if self._queue:
            self._queue = self._queue[1:] + [u]
        return u

    def _law_rig(self, p: np.ndarray, lo: float, hi: float) -> float:
        prob = self._rig
        N, lim = self.horizon, self.plant.limit
        lbv, ubv = prob["lbv"].copy(), prob["ubv"].copy()
        lbv[:N] = lo / lim
        ubv[:N] = hi / lim
        w0 = (np.concatenate([np.full(N, self.u_prev / lim), np.zeros(N)]) if self._w0 is None else self._w0)
        w0 = np.clip(w0, lbv, ubv)
        t0 = time.perf_counter()
        try:
            sol = prob["solver"](x0=w0, p=p, lbx=lbv, ubx=ubv, lbg=prob["lbg"], ubg=prob["ubg"])
        except RuntimeError:
            self.solve_times.append(time.perf_counter() - t0)
            return self._fallback()
        self.solve_times.append(time.perf_counter() - t0)
        st = prob["solver"].stats()
        status = st.get("return_status", "")
        wv = np.asarray(sol["x"]).ravel()
        ok = bool(st.get("success", False)) or status in ("Solved_To_Acceptable_Level",
                                                          "Maximum_Iterations_Exceeded")
        if not ok or not np.all(np.isfinite(wv)):
            return self._fallback()
        if status == "Maximum_Iterations_Exceeded" and self.max_iter > 1:
            self.suboptimal += 1
        Us = np.clip(wv[:N], lbv[:N], ubv[:N])
        self._plan = list(Us[1:] * lim)
        self._w0 = np.concatenate([wv[1:N], wv[N - 1:N], wv[N + 1:], wv[2 * N - 1:]])
        return float(Us[0] * lim)

    def law(self, x: np.ndarray) -> float:
        """Solve the NLP from the estimate ``x``; return the first command.

        A failed solve (counted in ``failures``) falls back to the next command of the last
        successful plan, shifted by one sample per failure (the previous input once the plan
        is used up); the warm start is shifted along with it instead of being dropped.

        Parameters
        ----------
        x : numpy.ndarray
        """
        nx, N = self._nx, self.horizon
        iu = nx * (N + 1)
        p = np.concatenate([x, [self._ai_now]])
        if self._w0 is None:
            w0 = np.concatenate([np.tile(x / self._sc, N + 1),
                                 np.full(N, self.u_prev / self.plant.limit), np.zeros(N)])
            args = dict(x0=w0)
        else:
            w0 = self._w0.copy()
            # states of the warm start: the shifted plan simulated from the new estimate
            Xr = np.asarray(self._rollout(x, w0[iu:iu + N], self._ai_now))
            if np.all(np.isfinite(Xr)):
                w0[:iu] = (Xr / self._sc[:, None]).T.ravel()
            else:
                w0[:nx] = x / self._sc
            args = dict(x0=w0, lam_x0=self._lam_x, lam_g0=self._lam_g)
        lbw, ubw = self._lbw, self._ubw
        b = getattr(self, "_bounds", None)
        if b is not None:  # the bounds at the measured pressure (fixed for a force: +-1)
            lbw, ubw = lbw.copy(), ubw.copy()
            lbw[iu:iu + N] = b[0] / self.plant.limit
            ubw[iu:iu + N] = b[1] / self.plant.limit
        t0 = time.perf_counter()
        try:
            sol = self.solver(p=p, lbx=lbw, ubx=ubw, lbg=self._lbg, ubg=self._ubg, **args)
        except RuntimeError:  # casadi rejects an ill-posed NLP
            self.solve_times.append(time.perf_counter() - t0)
            return self._fallback()
        self.solve_times.append(time.perf_counter() - t0)
        st = self.solver.stats()
        status = st.get("return_status", "")
        ok = bool(st.get("success", False)) or status == "Solved_To_Acceptable_Level"
        wv = np.asarray(sol["x"]).ravel()
        if not ok and status == "Maximum_Iterations_Exceeded":
            # real-time use: keep the last iterate if it satisfies the (scaled) dynamics
            gv = np.asarray(sol["g"]).ravel()
            if np.all(np.isfinite(gv)) and float(np.max(np.abs(gv[: self._ng_eq]))) < 1e-3:
                ok = True
                self.suboptimal += 1
        if not ok or not np.all(np.isfinite(wv)):
            return self._fallback()
        lo, hi = lbw[iu:iu + N], ubw[iu:iu + N]
        Us = np.clip(wv[iu:iu + N], lo, hi)
        self._plan = list(Us[1:] * self.plant.limit)
        self._w0 = self._shift(wv)
        self._lam_x = np.asarray(sol["lam_x"]).ravel()
        self._lam_g = np.asarray(sol["lam_g"]).ravel()
        return float(Us[0] * self.plant.limit)

    def _shift(self, wv: np.ndarray) -> np.ndarray:
        """The primal vector shifted by one sample (last node and command repeated).

        Parameters
        ----------
        wv : numpy.ndarray
            Scaled primal vector ``[X, U, slack]``.
        """
        nx, N = self._nx, self.horizon
        iu = nx * (N + 1)
        Xs = wv[:iu].reshape(N + 1, nx)
        Us = wv[iu:iu + N]
        Es = wv[iu + N:]
        return np.concatenate([np.vstack([Xs[1:], Xs[-1:]]).ravel(),
                               np.concatenate([Us[1:], Us[-1:]]),
                               np.concatenate([Es[1:], Es[-1:]])])

    def _fallback(self) -> float:
        """Count a failure; the next command of the last plan (else the previous input)."""
        self.failures += 1
        if self._w0 is not None:
            N = self.horizon
            w = self._w0
            self._w0 = (np.concatenate([w[1:N], w[N - 1:N], w[N + 1:], w[2 * N - 1:]])
                        if self.prediction_model == "rig" else self._shift(w))
        if self._plan:
            return float(self._plan.pop(0))
        self._w0 = None
        return self.u_prev

    def linear_system(self, eps: float | None = None):
        """Finite-difference linearisation of the NMPC law at rest, with the Kalman filter.

        The law ``u0(x_hat, ai)`` is differentiated by central differences around
        ``x_hat = 0`` (no constraint active), giving ``u = -K x_hat - k_ai ai``.

        Parameters
        ----------
        eps : float, optional
            Relative step (default 1e-3 of each state's typical magnitude).
        """
        if self.prediction_model == "rig":
            raise ValueError("model: 'rig' has no linearisation on the design states; use model='design'")
        nx = self._nx
        h = (1e-3 if eps is None else eps) * self._sc
        K = np.zeros(nx)
        saved = (self._w0, self._lam_x, self._lam_g, self._ai_now, self.u_prev, list(self.solve_times),
                 self.failures, list(self._plan))

        def u_of(xv, ai):
            self._w0 = None
            self._plan = []
            self._ai_now = ai
            self.u_prev = 0.0
            return self.law(xv)

        for i in range(nx):
            e = np.zeros(nx)
            e[i] = h[i]
            K[i] = -(u_of(e, 0.0) - u_of(-e, 0.0)) / (2 * h[i])
        ha = 1e-3
        k_ai = -(u_of(np.zeros(nx), ha) - u_of(np.zeros(nx), -ha)) / (2 * ha)
        (self._w0, self._lam_x, self._lam_g, self._ai_now, self.u_prev, self.solve_times,
         self.failures, self._plan) = saved
        A, B, C, D = self.observer_system(K)
        D = D.copy()
        D[0, 1] += -k_ai
        return A, B, C, D
