"""Linear MPC as a condensed QP solved by a casadi ``conic`` plugin (private module)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from . import ObserverController, lqr_gain, with_settings
from .._design_model import design_model
from .._plants import Plant

#: casadi ``conic`` plugins that solve this QP (measured: see benchmarks/bench_mpc.py).
QP_PLUGINS = ("daqp", "osqp", "qpoases")

_PLUGIN_OPTS = {
    "daqp": {},
    "qpoases": {"printLevel": "none", "sparse": False},
    "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-6, "eps_rel": 1e-6, "polish": True,
                      "max_iter": 20000}, "warm_start_primal": True, "warm_start_dual": True},
}

#: MPC weights by actuator (same meaning as :func:`pneustudy.active.lqr_gain`).
MPC_WEIGHTS = {
    "force": dict(q_v=1.0, q_a=0.0, q_z=0.0, r=1e-9),
    "valve": dict(q_v=1.0, q_a=0.0, q_z=0.0, r=1e-2),
}


def _prediction(model, N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``X_j = Phi_j x0 + Gam_j U + Lseq_j a`` (j = 1..N) of the design model, ``a`` the bogie accelerations."""
    A, B, G = model.A, model.B[:, 0], model.G[:, 0]
    n = model.nx
    Phi = np.zeros((N, n, n))
    Gam = np.zeros((N, n, N))
    Lseq = np.zeros((N, n, N))
    Aj = np.eye(n)
    for j in range(N):
        Aj = A @ Aj
        Phi[j] = Aj
    for j in range(N):
        prev_G = Gam[j - 1] if j else np.zeros((n, N))
        prev_L = Lseq[j - 1] if j else np.zeros((n, N))
        Gam[j] = A @ prev_G
        Gam[j][:, j] += B
        Lseq[j] = A @ prev_L
        Lseq[j][:, j] += G
    return Phi, Gam, Lseq


def _condensed_cost(Phi, Gam, Lseq, Q, S, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``H, Fx, Fd`` of the condensed cost ``U' H U + 2 U' (Fx x0 + Fd a)`` (stage ``Q``, terminal ``S``)."""
    N = Phi.shape[0]
    n = Phi.shape[1]
    W = [Q] * (N - 1) + [S]
    H = r * np.eye(N)
    Fx = np.zeros((N, n))
    Fd = np.zeros((N, N))
    for j in range(N):
        H += Gam[j].T @ W[j] @ Gam[j]
        Fx += Gam[j].T @ W[j] @ Phi[j]
        Fd += Gam[j].T @ W[j] @ Lseq[j]
    return 0.5 * (H + H.T), Fx, Fd


@dataclass(frozen=True)
class MPCSettings:
    """Settings of ``LinearMPC`` (``LinearMPC(plant, MPCSettings(horizon=20))`` or ``horizon=20``).

    Attributes
    ----------
    horizon : int
        ``N`` steps of ``Ts``, 1..400.
    plugin : {'daqp', 'osqp', 'qpoases'}
        casadi ``conic`` plugin.
    weights : dict, optional
        ``q_v, q_a, q_z, r``; default ``MPC_WEIGHTS`` of the actuator's family.
    stroke_frac : float
        Fraction of the stroke used as the soft bound, in ``(0, 1]``.
    order : int
        Oustaloup order of the design model.
    kf : dict, optional
        Keyword arguments of :func:`pneustudy.active.kalman_filter`.
    feedforward : bool
        Use the measured bogie acceleration over the horizon.
    ai_decay : float
        ``rho`` of the decaying prediction ``ai rho^j``, in ``[0, 1]``.
    disturbance : {'harmonic', 'decay'}, optional
        Default: ``'harmonic'`` for a force actuator (``sealed``), ``'decay'`` for one that
        drives the pressure.
    """

    horizon: int = 30
    plugin: str = "daqp"
    weights: dict | None = None
    stroke_frac: float = 0.9
    order: int = 2
    kf: dict | None = None
    feedforward: bool = True
    ai_decay: float = 0.9
    disturbance: str | None = None

    def __post_init__(self) -> None:
        h = self.horizon
        if isinstance(h, bool) or not isinstance(h, (int, np.integer)) or h < 1:
            raise ValueError(f"horizon: {h!r} is out of range; allowed an integer >= 1")
        if h > 400:
            raise ValueError(f"horizon: {h} is out of range; allowed 1..400")
        object.__setattr__(self, "horizon", int(h))
        if self.plugin not in QP_PLUGINS:
            raise ValueError(f"plugin: {self.plugin!r} is not allowed; allowed: {', '.join(QP_PLUGINS)}")
        if not 0 < self.stroke_frac <= 1:
            raise ValueError(f"stroke_frac: {self.stroke_frac!r} is out of range; allowed (0, 1]")
        if not 0 <= self.ai_decay <= 1:
            raise ValueError(f"ai_decay: {self.ai_decay!r} is out of range; allowed [0, 1]")
        if self.disturbance not in (None, "harmonic", "decay"):
            raise ValueError(f"disturbance: {self.disturbance!r} is not allowed; allowed 'harmonic', 'decay'")


class LinearMPC(ObserverController):
    """Receding-horizon control of the linear design model: one QP per sample.

    At each sample, from the Kalman estimate ``x0`` (which includes the bogie velocity and
    the command already in the pipe) and the measured bogie acceleration ``ai`` (held over
    the horizon: the feed-forward of the base motion), solve

    ``min_U  sum_{j=1}^{N-1} x_j' Q x_j + x_N' S x_N + r sum u_j^2 + rho e^2 + rho1 e``

    subject to ``x_{j+1} = A x_j + B u_j + G ai``, ``|u_j| <= limit`` (for the valve: within
    what it can deliver at the measured pressure),
    ``|u_j - u_{j-1}| <= rate_max Ts`` (force actuator), ``|z_j| <= stroke_frac stroke + e``
    (soft, ``e >= 0``) at each of the first 10 steps and every 5th beyond, condensed to the ``N + 1`` unknowns ``(U, e)``.
    ``S`` is the LQR Riccati solution, so without active constraints the MPC is the LQR with
    the base-motion feed-forward. A failed solve keeps the previous command and is counted
    in ``failures``.

    Parameters
    ----------
    plant : Plant
    settings : MPCSettings, optional
        Default ``MPCSettings()``.
    **overrides
        Fields of :class:`MPCSettings` (``horizon``, ``plugin``, ``weights``, ``stroke_frac``,
        ``order``, ``kf``, ``feedforward``, ``ai_decay``, ``disturbance``), e.g. ``horizon=20``.

    Notes
    -----
    ``ai_decay``: the predicted bogie acceleration ``ai rho^j`` over the horizon, ``rho`` in
    ``[0, 1]`` (1: held; the default 0.9 trusts it for about 10 ms); with
    ``disturbance='harmonic'`` only until the frequency is known.

    ``disturbance``: the prediction of the bogie acceleration over the horizon; default
    ``'harmonic'`` for the force actuator, ``'decay'`` for the valve (with the harmonic prediction the valve
        MPC crossed its limits at 40 Hz: 111 samples). ``'decay'``: ``ai rho^j``.
        A held or decaying acceleration integrates, in the model's bogie-velocity state, to
        a bogie that leaves at constant velocity: the relative displacement and the spring
        force then grow without bound over the horizon, so that a longer horizon plans
        against a disturbance that does not exist (T at 10 Hz: 2.75 % at N = 30, 16 % at 60,
        55 % at 150). ``'harmonic'``: the sinusoid through the current
        acceleration and bogie velocity at the frequency of a :class:`HarmonicTracker`,
        ``a_j = Re(c e^{jw (j + 1/2) Ts})``, a zero-mean, bounded prediction, used up to
        ``1 / (20 Ts)`` (50 Hz at 1 kHz); above, and until the frequency is known, the decay.
    """

    name = "mpc"

    Settings = MPCSettings

    def __init__(self, plant: Plant, settings: MPCSettings | None = None, **overrides) -> None:
        self.settings = st = with_settings(MPCSettings, settings, overrides)
        self.disturbance = st.disturbance or ("harmonic" if plant.actuator.sealed else "decay")
        model = design_model(plant, order=st.order)
        super().__init__(plant, model, st.kf)
        self.horizon = N = st.horizon
        self.plugin = st.plugin
        self.feedforward = st.feedforward
        self.weights = dict(MPC_WEIGHTS[plant.actuator.family], **(st.weights or {}))
        K, S, Q = lqr_gain(model, **self.weights)
        # terminal cost on the plant states only: the Riccati cost of the bogie velocity
        # assumes a velocity that only leaks away, not a vibration
        ivi = model.index("vi")
        S = S.copy()
        S[ivi, :] = 0.0
        S[:, ivi] = 0.0
        self.ai_decay = st.ai_decay
        Phi, Gam, Lseq = _prediction(model, N)
        H, Fx, Fd = _condensed_cost(Phi, Gam, Lseq, Q, S, self.weights["r"])
        self._decay = st.ai_decay ** np.arange(N)
        Fa = Fd @ self._decay
        self._Fx, self._Fd, self._Fa = Fx, Fd, Fa
        from . import HarmonicTracker

        # up to 50 Hz (20 samples per period): at 100 Hz the harmonic prediction drove the
        # platform 0.2 mm past the end stop in the start-up transient (the decaying one: no)
        self.tracker = HarmonicTracker(plant.Ts, f_range=(0.3, 0.05 / plant.Ts))
        self._tj = (np.arange(N) + 0.5) * plant.Ts
        # unconstrained law (for the linear analysis): u0 = -kx x0 - ka ai
        Hinv = np.linalg.inv(H)
        self.K = (Hinv @ Fx)[0]
        self.k_ai = float((Hinv @ Fa)[0]) if st.feedforward else 0.0
        self._build_qp(H, Phi, Gam, Lseq)
        self.reset()

    def _build_qp(self, H: np.ndarray, Phi: np.ndarray, Gam: np.ndarray, Lseq: np.ndarray) -> None:
        """The QP in ``[U, e]`` (command scaled by the limit): its Hessian, constraint rows and solver."""
        plant, model, N = self.plant, self.model, self.horizon
        # decision [U, e]; scale u by the limit for conditioning
        lim = plant.limit
        self._su = su = lim
        nv = N + 1
        rho = 1e3 * float(np.max(np.abs(np.diag(H)))) * su * su / (plant.stroke**2)
        Hq = np.zeros((nv, nv))
        Hq[:N, :N] = 2.0 * H * su * su
        Hq[N, N] = 2.0 * rho * plant.stroke**2
        self._g_lin_e = rho * plant.stroke  # linear penalty on e (scaled e = e_m / stroke)
        rows, lo, hi = [], [], []
        self._rate = math.isfinite(plant.actuator.slew_limit)
        du = plant.actuator.slew_limit * plant.Ts / su
        if self._rate:
            for j in range(N):
                a = np.zeros(nv)
                a[j] = 1.0
                if j:
                    a[j - 1] = -1.0
                rows.append(a)
                lo.append(-du)
                hi.append(du)
        self._n_rate = len(rows)
        iz = model.index("z")
        # every step over the first 10 (a 100 Hz period), every 5th beyond: checking every
        # 5th step only let a 100 Hz motion peak between the checks (16.9 mm > 15 mm)
        zc = sorted(set(range(min(N, 10))) | set(range(4, N, 5)) | {N - 1})
        self._zc = zc
        self._zmax = self.settings.stroke_frac * plant.stroke
        for j in zc:  # z_j - e <= zmax, z_j + e >= -zmax (e scaled by stroke)
            gz = Gam[j][iz] * su
            rows.append(np.concatenate([gz, [-plant.stroke]]))
            rows.append(np.concatenate([gz, [plant.stroke]]))
        self._Az = np.array([Phi[j][iz] for j in zc])
        self._Lzd = np.array([Lseq[j][iz] for j in zc])
        self._Lz = self._Lzd @ self._decay  # the decaying prediction's (what the C export uses)
        self._Aq = np.array(rows)
        self._lo_rate = np.array(lo)
        self._hi_rate = np.array(hi)
        import casadi as ca

        self._ca = ca
        Hs = ca.DM(Hq)
        As = ca.DM(self._Aq)
        self._H = Hs
        self._A = As
        opts = dict(_PLUGIN_OPTS[self.plugin])
        opts["error_on_fail"] = False
        self.solver = ca.conic("mpc", self.plugin, {"h": Hs.sparsity(), "a": As.sparsity()}, opts)
        self._lbx = np.concatenate([-np.ones(N), [0.0]])
        self._ubx = np.concatenate([np.ones(N), [np.inf]])

    def reset(self) -> None:
        """Zero the estimate, the warm start and the statistics."""
        super().reset()
        self._x0 = None
        self._lam_x = None
        self._lam_a = None
        self.qp_times: list[float] = []
        if hasattr(self, "tracker"):
            self.tracker.reset()

    def predicted_ai(self, ai: float) -> np.ndarray:
        """Bogie acceleration (m/s^2) over the horizon from the current sample ``ai``.

        Parameters
        ----------
        ai : float
        """
        tr = self.tracker
        if self.disturbance == "harmonic" and math.isfinite(tr.omega):
            c = tr.analytic(ai)
            return np.real(c * np.exp(1j * tr.omega * self._tj))
        return ai * self._decay

    def qp_data(self, x: np.ndarray, ai: float) -> dict:
        """The QP's changing data at estimate ``x`` and bogie acceleration ``ai``.

        Parameters
        ----------
        x : numpy.ndarray
            State estimate.
        ai : float
            Measured bogie acceleration (m/s^2).
        """
        a = self.predicted_ai(ai) if self.feedforward else np.zeros(self.horizon)
        N = self.horizon
        g = np.empty(N + 1)
        g[:N] = 2.0 * (self._Fx @ x + self._Fd @ a) * self._su
        g[N] = self._g_lin_e
        zfree = self._Az @ x + self._Lzd @ a
        lba, uba = [], []
        if self._rate:
            lo = self._lo_rate.copy()
            hi = self._hi_rate.copy()
            up = x[self.model.index("uprev")] / self._su if self.model.delay else 0.0
            lo[0] += up
            hi[0] += up
            lba.append(lo)
            uba.append(hi)
        zl = np.empty(2 * len(zfree))
        zu = np.empty(2 * len(zfree))
        zl[0::2], zu[0::2] = -np.inf, self._zmax - zfree
        zl[1::2], zu[1::2] = -self._zmax - zfree, np.inf
        lba.append(zl)
        uba.append(zu)
        return {"g": g, "lba": np.concatenate(lba), "uba": np.concatenate(uba)}

    def law(self, x: np.ndarray) -> float:
        """Solve the QP from the estimate ``x``; return the first command (or the previous one).

        Parameters
        ----------
        x : numpy.ndarray
        """
        d = self.qp_data(x, self._ai_now)
        lbx, ubx = self._lbx, self._ubx
        b = getattr(self, "_bounds", None)
        if b is not None:  # the bounds at the measured pressure (fixed for a force: +-1)
            lbx, ubx = lbx.copy(), ubx.copy()
            lbx[: self.horizon] = b[0] / self._su
            ubx[: self.horizon] = b[1] / self._su
        args = dict(h=self._H, a=self._A, g=d["g"], lba=d["lba"], uba=d["uba"], lbx=lbx, ubx=ubx)
        if self._x0 is not None:
            args["x0"] = self._x0
            args["lam_x0"] = self._lam_x
            args["lam_a0"] = self._lam_a
        t0 = time.perf_counter()
        try:
            sol = self.solver(**args)
        except RuntimeError:  # casadi rejects an ill-posed QP (e.g. crossed bounds)
            self.solve_times.append(time.perf_counter() - t0)
            self.failures += 1
            self._x0 = None
            return self.u_prev
        dt = time.perf_counter() - t0
        self.solve_times.append(dt)
        ok = bool(self.solver.stats().get("success", False))
        xs = np.asarray(sol["x"]).ravel()
        if not ok or not np.all(np.isfinite(xs)):
            self.failures += 1
            self._x0 = None
            return self.u_prev
        N = self.horizon
        # shift the warm start
        self._x0 = np.concatenate([xs[1:N], [xs[N - 1]], [xs[N]]])
        self._lam_x = np.asarray(sol["lam_x"]).ravel()
        self._lam_a = np.asarray(sol["lam_a"]).ravel()
        return float(xs[0] * self._su)

    def __call__(self, t: float, meas) -> float:
        self._ai_now = meas.ai
        self.tracker.update(t, meas.ai)
        return super().__call__(t, meas)

    def linear_system(self):
        """The unconstrained MPC law with the Kalman filter, as one discrete system.

        The feed-forward is the ``'decay'`` prediction's (the harmonic one is time-varying;
        the feedback gain, and so the closed-loop poles, are the same for both).
        """
        A, B, C, D = self.observer_system(self.K)
        D = D.copy()
        D[0, 1] += -self.k_ai
        return A, B, C, D
