"""The NMPC/RTI problem on the exact rig step, ``model="rig"`` (private module).

The prediction model is :func:`pneustudy.casadi_rig.step_function`: the compiled plant step
of :func:`pneustudy.active.closed_loop` as a casadi expression (same trapezoidal mechanics,
set-valued Coulomb friction, fractional history with its exponential tail, actuator add-on),
equal to it step for step (``tests/test_crosscheck.py``). Its state (about 60-70 numbers:
the mechanics, the history window and sums) is not observable from the four measurements,
so the controller reads it from the plant it is bound to (exact state feedback, no
observer; :meth:`NMPC.bind_plant`, called by the closed loop) and predicts the bogie from
its present displacement and velocity with the measured acceleration decaying as
``ai ai_decay^j`` per sample.

The problem is condensed (single shooting): unknowns ``(U, slack)``, the states a rollout
of the rig step from the present state, the commands already on their way through the
input delay applied first. Cost ``sum_j q_v v0_j^2 + r U_j^2`` over ``j = 1..N`` plus the
slack price; the stroke and (valve) pressure floor are soft, the force rate hard, as in the
design model's problem. No terminal Riccati cost (it belongs to the linear design states).
"""

from __future__ import annotations

import math

import numpy as np

from ...casadi_rig import state_from_kernel, state_names, step_function


def rig_problem(ctl, arrays: dict, ca) -> dict:
    """The condensed NLP of the rig-model NMPC for the plant behind ``arrays``.

    Parameters
    ----------
    ctl : NMPC
        The controller (horizon, weights, limits, ``ai_decay``, ``stroke_frac``, ``slack_weight``).
    arrays : dict
        ``prm, act, w, r, d, h, nsub`` of the plant's step.
    ca : module
        ``casadi``.

    Returns
    -------
    dict
        ``nlp`` (``x = [U, slack]``, ``p = [x_rig, queue, u_last, ai, xi, vi]``: the rig state, the
        commands on their way through the delay, the last command, the bogie's measured
        acceleration, displacement and velocity), ``hess`` (the
        Gauss-Newton Hessian Function for ``sqpmethod``; ``hess_triu`` its upper half for IPOPT), ``names``, ``np``, bounds ``lbv,
        ubv, lbg, ubg``, ``F`` (the step Function).
    """
    plant = ctl.plant
    N = ctl.horizon
    h, nsub = float(arrays["h"]), int(arrays["nsub"])
    F = step_function(arrays["prm"], arrays["act"], arrays["w"], arrays["r"], arrays["d"], h, nsub)
    names = state_names(arrays["prm"], arrays["act"], arrays["w"].size - 1, arrays["r"].size)
    nr = len(names)
    dly = int(plant.sensors.delay_steps)
    npar = nr + dly + 4
    P = ca.SX.sym("p", npar)
    x = P[:nr]
    queue = [P[nr + i] for i in range(dly)]
    u_last, ai, xi, vi = (P[nr + dly + i] for i in range(4))
    su = plant.limit
    v = ca.SX.sym("w", 2 * N)
    U, Ez = v[:N], v[N:]
    wts = ctl.weights
    iv, iz = names.index("v"), names.index("W0")
    floor = not plant.actuator.sealed  # the actuator drives the pressure: keep it above ambient
    iP = names.index("P")
    zmax = ctl.stroke_frac * plant.stroke
    p_margin = 5.0e3
    res = []
    stroke_rows = []
    for j in range(N):
        a = ai * ctl.ai_decay ** j
        tt = h * np.arange(1, nsub + 1)
        xs = xi + vi * tt + 0.5 * a * tt * tt
        vs = vi + a * tt
        applied = queue[0] if queue else U[j] * su
        queue = queue[1:] + [U[j] * su] if queue else queue
        x, _ = F(x, applied, xs, vs)
        xi, vi = xs[-1], vs[-1]
        res.append(math.sqrt(wts["q_v"]) * x[iv])
        res.append(math.sqrt(wts["r"]) * U[j] * su)
        stroke_rows += [x[iz] / zmax - Ez[j], x[iz] / zmax + Ez[j]]
        if floor:
            stroke_rows.append((x[iP] - plant.p_atm) / p_margin + Ez[j])
    price = ctl.slack_weight * wts["q_v"]
    res.append(math.sqrt(price) * Ez)
    R = ca.vertcat(*res)
    J = ca.sumsqr(R) + price * ca.sum1(Ez)
    rate_rows = []
    if math.isfinite(plant.actuator.slew_limit):
        rate_rows.append(U[0] - u_last / su)
        for j in range(1, N):
            rate_rows.append(U[j] - U[j - 1])
    g = ca.vertcat(*stroke_rows, *rate_rows)
    JR = ca.jacobian(R, v)
    lam_f = ca.SX.sym("lam_f")
    lam_g = ca.SX.sym("lam_g", g.shape[0])
    Hgn = 2.0 * ca.mtimes(JR.T, JR)
    hess = ca.Function("nlp_hess_l", [v, P, lam_f, lam_g], [lam_f * Hgn],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
    hess_triu = ca.Function("nlp_hess_l", [v, P, lam_f, lam_g], [ca.triu(lam_f * Hgn)],
                            ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])  # IPOPT takes the upper half
    lbv = np.concatenate([-np.ones(N), np.zeros(N)])
    ubv = np.concatenate([np.ones(N), np.inf * np.ones(N)])
    lbs = np.tile([-np.inf, -1.0] + ([1.0] if floor else []), N)
    ubs = np.tile([1.0, np.inf] + ([np.inf] if floor else []), N)
    du = plant.actuator.slew_limit * plant.Ts / su
    nrate = len(rate_rows)
    return {"nlp": {"x": v, "p": P, "f": J, "g": g}, "hess": hess, "hess_triu": hess_triu, "names": names, "np": npar, "F": F,
            "lbv": lbv, "ubv": ubv, "lbg": np.concatenate([lbs, -du * np.ones(nrate)]),
            "ubg": np.concatenate([ubs, du * np.ones(nrate)]), "delay": dly}


def rig_state(names, arrays: dict, xa: np.ndarray) -> np.ndarray:
    """The rig-model state from the plant's live step arrays (``st, zz, y, out``) and add-on ``xa``.

    Parameters
    ----------
    names : sequence of str
    arrays : dict
    xa : numpy.ndarray
    """
    return state_from_kernel(names, arrays["st"], arrays["zz"], arrays["y"], arrays["out"], xa)
