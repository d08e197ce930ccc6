"""Real-time-iteration NMPC: one Gauss-Newton SQP iteration per sample (private module).

The NLP is the one :class:`~pneustudy.active._controllers._nmpc.NMPC` solves with IPOPT (same plant
step :func:`~pneustudy.active._controllers._nmpc.nmpc_step`, horizon, weights, bounds, soft stroke and
pressure limits, terminal Riccati cost), condensed to single shooting: the states are
eliminated by the rollout ``X(U)`` from the current estimate, which leaves the ``2 N``
unknowns ``(U, slack)``. Each sample, casadi's ``sqpmethod`` takes exactly one full step
(``max_iter = 1``, no line search) from the previous plan shifted by one sample, with the
Gauss-Newton Hessian ``J_w' H_w J_w`` (``H_w`` the constant Hessian of the NMPC's quadratic
cost in its variables, ``J_w`` the Jacobian of the rollout), so the QP is convex and its
solution does not depend on multipliers. The small dense QP goes to a casadi ``conic``
plugin: daqp (default, fastest here) or qrqp (the one casadi can generate C code for; see
:func:`pneustudy.active.export_controller`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from . import with_settings
from ._nmpc import NMPC, NMPCSettings
from .._plants import Plant

#: QP plugins the RTI accepts (qrqp is the one casadi generates self-contained C code for).
RTI_QP = ("daqp", "qrqp")

_QP_OPTS = {
    "daqp": {},
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False, "constr_viol_tol": 1e-12,
             "dual_inf_tol": 1e-12},
}


def rti_nlp(ctl: NMPC, ca):
    """The NMPC's NLP condensed to single shooting, with its Gauss-Newton Hessian.

    Parameters
    ----------
    ctl : NMPC
        A constructed NMPC (its ``nlp``, rollout, scaling and bounds are used).
    ca : module
        ``casadi``.

    Returns
    -------
    nlp : dict
        ``x`` (``[U, slack]``, ``2 N``), ``p`` (``[x_hat, ai]``), ``f``, ``g`` (stroke,
        pressure and rate rows of the NMPC, the dynamics eliminated).
    hess : casadi.Function
        ``nlp_hess_l(x, p, lam_f, lam_g)``: ``lam_f`` times the Gauss-Newton Hessian.
    """
    nlp = ctl.nlp
    nx, N = ctl._nx, ctl.horizon
    JG = ca.Function("jg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    Hw = ca.hessian(nlp["f"], nlp["x"])[0]
    if ca.depends_on(Hw, ca.vertcat(nlp["x"], nlp["p"])):
        raise RuntimeError("rti: the NMPC cost is not quadratic in its variables")
    Hw = ca.DM(ca.evalf(Hw))
    v = ca.SX.sym("w", 2 * N)
    P = ca.SX.sym("p", nx + 1)
    Xc = ctl._rollout(P[:nx], v[:N], P[nx])
    Xs = Xc / ca.repmat(ca.DM(ctl._sc), 1, N + 1)
    wss = ca.vertcat(ca.reshape(Xs, -1, 1), v)
    J, g = JG(wss, P)
    g = g[ctl._ng_eq:]
    Jw = ca.jacobian(wss, v)
    lam_f = ca.SX.sym("lam_f")
    lam_g = ca.SX.sym("lam_g", g.shape[0])
    Hgn = ca.mtimes([Jw.T, Hw, Jw])
    Hgn = 0.5 * (Hgn + Hgn.T)
    hess = ca.Function("nlp_hess_l", [v, P, lam_f, lam_g], [lam_f * Hgn],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
    return {"x": v, "p": P, "f": J, "g": g}, hess


def rti_solver(nlp: dict, hess, qp: str, ca, name: str = "rti", jit: bool = False):
    """casadi ``sqpmethod`` taking one full Gauss-Newton step per call.

    Parameters
    ----------
    nlp : dict
    hess : casadi.Function
    qp : {'daqp', 'qrqp'}
    ca : module
    name : str
    jit : bool
        Generate C for the derivative functions and compile it with the system compiler
        (``gcc -O1``) at construction.
    """
    opts = {"qpsol": qp, "qpsol_options": dict(_QP_OPTS[qp], error_on_fail=False), "max_iter": 1,
            "max_iter_ls": 0, "hess_lag": hess, "print_header": False, "print_iteration": False,
            "print_status": False, "print_time": False, "error_on_fail": False}
    if jit:
        import shutil

        cc = shutil.which("gcc") or shutil.which("cc")
        if cc is None:
            raise RuntimeError("rti: jit needs a C compiler (gcc or cc) on the PATH")
        opts.update({"jit": True, "compiler": "shell",
                     "jit_options": {"compiler": cc, "flags": ["-O1"], "verbose": False}})
    return ca.nlpsol(name, "sqpmethod", nlp, opts)


@dataclass(frozen=True)
class RTISettings(NMPCSettings):
    """Settings of ``RTI``: the NMPC's (:class:`~pneustudy.active.NMPCSettings`) and these.

    Attributes
    ----------
    qp : {'daqp', 'qrqp'}
        casadi ``conic`` plugin of the SQP step.
    jit : bool
        Compile the derivative functions with the system C compiler (casadi code generation)
        at construction. Measured under load: the iteration's CPU time drops from about 0.27
        to 0.17 ms for about 7 s of compilation per design; off by default (the step already
        meets 1 ms without it).
    max_iter : int
        1 (one SQP iteration per sample); no other value is allowed.
    """

    max_iter: int = 1
    qp: str = "daqp"
    jit: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.max_iter != 1:
            raise ValueError(f"max_iter: {self.max_iter!r} is not allowed for the RTI; allowed 1")
        if self.qp not in RTI_QP:
            raise ValueError(f"qp: {self.qp!r} is not allowed; allowed: {', '.join(RTI_QP)}")


class RTI(NMPC):
    """Real-time-iteration NMPC: the NMPC's problem, one SQP iteration per sample, warm-started.

    See the module docstring. A sample: Kalman estimate (as the NMPC), one ``sqpmethod``
    iteration from the previous plan shifted by one sample (the first sample starts from the
    previous command held), the first command clipped to what the actuator can deliver.
    A non-finite or failed step falls back as the NMPC does (the next command of the last
    plan) and is counted in ``failures``. ``solve_times`` holds the wall time of the whole
    controller step (estimate, iteration, bookkeeping), not only the QP.

    Parameters
    ----------
    plant : Plant
    settings : RTISettings, optional
        Default ``RTISettings()``.
    **overrides
        Fields of :class:`RTISettings`: those of :class:`~pneustudy.active.NMPCSettings`
        (``max_iter`` is 1: one iteration per sample) and ``qp``, ``jit``.
    """

    name = "rti"

    Settings = RTISettings

    def __init__(self, plant: Plant, settings: RTISettings | None = None, **overrides) -> None:
        import casadi as ca

        st = with_settings(RTISettings, settings, overrides)
        self.qp = st.qp
        self._jit = bool(st.jit)
        super().__init__(plant, st)
        qp, jit = st.qp, st.jit
        if self.prediction_model == "rig":
            return
        self.rti_nlp, self.rti_hess = rti_nlp(self, ca)
        self.solver = rti_solver(self.rti_nlp, self.rti_hess, qp, ca, jit=bool(jit))
        nx, N = self._nx, self.horizon
        iu = nx * (N + 1)
        self._lbv, self._ubv = self._lbw[iu:].copy(), self._ubw[iu:].copy()
        self._lbg_r, self._ubg_r = self._lbg[self._ng_eq:].copy(), self._ubg[self._ng_eq:].copy()
        self.reset()

    def __call__(self, t: float, meas) -> float:
        t0 = time.perf_counter()
        n0 = len(self.solve_times)
        u = super().__call__(t, meas)
        del self.solve_times[n0:]
        self.solve_times.append(time.perf_counter() - t0)
        return u

    def _rig_solver(self, prob: dict, ca):
        """One Gauss-Newton SQP iteration on the condensed rig problem."""
        return rti_solver(prob["nlp"], prob["hess"], self.qp, ca, name="rti_rig", jit=self._jit)

    def initial_guess(self) -> np.ndarray:
        """The first iterate: the previous command held over the horizon, no slack."""
        N = self.horizon
        return np.concatenate([np.full(N, self.u_prev / self.plant.limit), np.zeros(N)])

    def law(self, x: np.ndarray) -> float:
        """One SQP iteration from the shifted plan at the estimate ``x``; the first command.

        Parameters
        ----------
        x : numpy.ndarray
        """
        N = self.horizon
        p = np.concatenate([x, [self._ai_now]])
        w0 = self.initial_guess() if self._w0 is None else self._w0
        lbv, ubv = self._lbv, self._ubv
        b = getattr(self, "_bounds", None)
        if b is not None:  # the bounds at the measured pressure (fixed for a force: +-1)
            lbv, ubv = lbv.copy(), ubv.copy()
            lbv[:N] = b[0] / self.plant.limit
            ubv[:N] = b[1] / self.plant.limit
        try:
            sol = self.solver(x0=w0, p=p, lbx=lbv, ubx=ubv, lbg=self._lbg_r, ubg=self._ubg_r)
        except RuntimeError:  # casadi rejects an ill-posed problem
            return self._fallback()
        st = self.solver.stats()
        wv = np.asarray(sol["x"]).ravel()
        ok = bool(st.get("success", False)) or st.get("return_status", "") == "Maximum_Iterations_Exceeded"
        if not ok or not np.all(np.isfinite(wv)):
            return self._fallback()
        Us = np.clip(wv[:N], lbv[:N], ubv[:N])
        self._plan = list(Us[1:] * self.plant.limit)
        self._w0 = self._shift(wv)
        return float(Us[0] * self.plant.limit)

    def _shift(self, wv: np.ndarray) -> np.ndarray:
        """``[U, slack]`` shifted by one sample (last entries repeated).

        Parameters
        ----------
        wv : numpy.ndarray
        """
        N = self.horizon
        return np.concatenate([wv[1:N], wv[N - 1:N], wv[N + 1:], wv[2 * N - 1:]])
