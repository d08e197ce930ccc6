"""Kalman filter and LQR gain on the design model (Riccati equations by ``solve_dare``)."""

from __future__ import annotations


import numpy as np

from .._design_model import DesignModel
from .._plants import Plant
from .._riccati import solve_dare

def meas_rows(model: DesignModel, actuator) -> tuple[np.ndarray, list[int]]:
    """Observer output matrix for ``[a0, z, (p)]`` and the indices into ``y = [a0, ai, z, dp]``.

    The pressure is a measurement of its own when the actuator drives it (not ``sealed``); a
    sealed chamber's pressure is a function of ``z``.
    """
    rows = [model.out["a0"], model.out["z"]]
    idx = [0, 2]
    if not actuator.sealed:
        rows.append(model.out["p"])
        idx.append(3)
    return np.vstack(rows), idx


def kalman_filter(plant: Plant, model: DesignModel, *, q_v: float = 1.0, q_frac: float = 1e-10,
                  q_p: float = 1e4) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Stationary Kalman gain (current-estimate form) for the design model.

    The filter's Riccati equation is solved by ``pneustudy.active._riccati.solve_dare``
    (the first accurate of scipy's balanced solver, slycot and scipy's plain one, judged by
    the residual and the estimator's spectral radius), so the gain does not depend on the
    BLAS kernel.

    The measured bogie acceleration is an input of the model; its sensor noise becomes
    process noise on ``vi``. Other process noise: ``q_v`` on the platform acceleration (model
    error, friction; (m/s^2)^2 per sample), ``q_frac`` on the filter states, ``q_p`` on the
    chamber pressure (Pa^2 per sample, valve). Measurement noise from ``plant.sensors``.

    Parameters
    ----------
    plant : Plant
    model : DesignModel
    q_v, q_frac, q_p : float
        Process noise intensities.

    Returns
    -------
    M : numpy.ndarray
        Correction gain: ``x_hat = x_pred + M (y - C x_pred)``.
    C : numpy.ndarray
        Observer output matrix (rows ``a0, z`` and, for the valve, ``p``).
    idx : list of int
        Which entries of ``y = [a0, ai, z, dp]`` these rows are.
    """
    C, idx = meas_rows(model, plant.actuator)
    s = plant.sensors
    rn = [s.acc_noise**2, s.z_noise**2] + ([s.p_noise**2] if len(idx) > 2 else [])
    nx = model.nx
    Ts = model.Ts
    qn = np.full(nx, 1e-16)
    qn[model.index("v0")] = q_v * Ts**2
    if "vp" in model.names:  # the payload on its mount: the same model error
        qn[model.index("vp")] = q_v * Ts**2
    qn[model.index("vi")] = (s.acc_noise * Ts) ** 2 + 1e-12
    for i, nm in enumerate(model.names):
        if nm.startswith("xf"):
            qn[i] = q_frac
        if nm == "dP":
            qn[i] = q_p
    S = state_scaling(model)
    Si = 1.0 / S
    As = model.A * Si[:, None] * S[None, :]
    Cs = C * S[None, :]
    sol = solve_dare(As.T, Cs.T, np.diag(qn * Si**2), np.diag(rn),
                     design=f"Kalman filter of the {plant.actuator} plant")
    P = sol.X * S[:, None] * S[None, :]
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + np.diag(rn))
    return M, C, idx


def lqr_gain(model: DesignModel, *, q_v: float, r: float, q_a: float = 0.0, q_z: float = 0.0,
             q_extra: dict | None = None, r_du: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LQR gain ``u = -K x`` on the design model (Riccati equation by ``solve_dare``, as the filter).

    Cost per sample: ``q_v v0^2 + q_a a0^2 + q_z z^2 + r u^2 + r_du (u - u_prev)^2``
    (+ ``q_extra`` on named rows of ``model.out``); ``v0`` is the absolute platform velocity.
    The rate term (a cross weight ``N`` in ``dlqr``) needs the delay state ``uprev``; it
    detunes the law at high frequency, where a saturated command only does harm.

    Parameters
    ----------
    model : DesignModel
    q_v, r : float
        Weights on the platform velocity ((m/s)^-2) and the command (N^-2 or (kg/s)^-2).
    q_a, q_z : float
        Weights on the platform acceleration and the relative displacement.
    q_extra : dict, optional
        ``{output name: weight}``.
    r_du : float
        Weight on the command change per sample (same units as ``r``).

    Returns
    -------
    K : numpy.ndarray
        Gain, shape ``(1, nx)``.
    S : numpy.ndarray
        Riccati solution (the terminal cost of the MPC).
    Q : numpy.ndarray
        State weight used.
    """
    o = model.out
    Q = q_v * np.outer(o["v0"], o["v0"]) + q_a * np.outer(o["a0"], o["a0"]) + q_z * np.outer(o["z"], o["z"])
    for k, wgt in (q_extra or {}).items():
        Q += wgt * np.outer(o[k], o[k])
    Sc = state_scaling(model)
    su = _INPUT_SCALE.get(model.names[model.npx - 1], 1.0)
    As = model.A / Sc[:, None] * Sc[None, :]
    Bs = model.B / Sc[:, None] * su
    Qs = Q * Sc[:, None] * Sc[None, :]
    Qs += 1e-9 * np.eye(model.nx) * np.trace(Qs) / model.nx
    Rs = np.array([[r * su * su]])
    Ns = np.zeros((model.nx, 1))
    if r_du > 0:
        if "uprev" not in model.names:
            raise ValueError("r_du: the design model has no 'uprev' state (delay 0)")
        iu = model.index("uprev")
        wd = r_du * su * su
        Qs[iu, iu] += wd
        Rs[0, 0] += wd
        Ns[iu, 0] = -wd
    sol = solve_dare(As, Bs, Qs, Rs, Ns, design=f"LQR on the design model ({model.names[model.npx - 1]} input)")
    Ks, Ss = sol.K, sol.X
    K = np.asarray(Ks) * su / Sc[None, :]
    S = np.asarray(Ss) / Sc[:, None] / Sc[None, :]
    return K, S, Q


#: Typical magnitudes of the design states (scaling of the Riccati equations only).
_SCALE = {"z": 1e-3, "v0": 0.05, "vi": 0.05, "ua": 100.0, "dP": 1e4, "md": 1e-3, "xf": 1e-3,
          "q": 1e-4, "vp": 0.05}
#: Command scale by the name of the last physical state (``ua``: N, ``md``: kg/s).
_INPUT_SCALE = {"ua": 100.0, "md": 1e-3}


def state_scaling(model: DesignModel) -> np.ndarray:
    """Diagonal scaling ``x = S x_s`` that brings the design states to order one."""
    su = _INPUT_SCALE.get(model.names[model.npx - 1], 1.0)
    out = []
    for nm in model.names:
        if nm == "uprev":
            out.append(su)
        else:
            out.append(_SCALE["xf"] if nm.startswith("xf") else _SCALE[nm])
    return np.array(out)
