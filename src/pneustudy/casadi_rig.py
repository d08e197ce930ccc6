"""The compiled rig step written as a casadi expression: the same discrete map, symbol by symbol.

:func:`step_function` builds a casadi ``Function`` that advances the rig of
:mod:`pneustudy.rig` (with its actuator add-on) over one control period of ``nsub`` steps of
``h``, exactly as the compiled step does (:func:`pneustudy._kernel.step` inside
``pneustudy.active._kernel.advance``, the plant of :func:`pneustudy.active.closed_loop`):

* the mechanics: the trapezoidal (Moreau-Jean, theta = 1/2) step of the platform with the
  carried smooth force ``F_n`` of the last step, and, with a compliant mount, the payload's
  trapezoidal step eliminated into the affine impulse ``c1 - dm v``;
* the friction: set-valued Coulomb, decided as the compiled step decides it: the platform
  sticks (``v = v_ref``, ``v_ref = 0`` or the bogie's velocity with relative friction) when
  the residual ``G(v_ref)`` of the step is within ``h F``, else it slips with the friction
  ``-F sign(G(v_ref))`` (a ``casadi.if_else``); the smooth equation is solved by Newton's
  method, as the compiled step does (which stops within 1e-9 of the root, by its error
  bound; here a fixed number of corrections, :data:`NEWTON_STEPS`, to machine precision);
* the fractional history as explicit state: the ``K`` exact terms (the last ``K`` values of
  ``z``, newest first) and the ``L`` exponential sums of the tail, updated as the compiled
  step's ring and sums are;
* the add-ons between steps: the force actuator's current loop (exact exponential, rate
  limit) or the valve (spool flow, ISO 6358 capacity, moving reference pressure, the carried
  force corrected for the new pressure).

Every force is a :mod:`pneustudy.laws` function applied to casadi symbols. Only Coulomb
friction (the rig's default) is written; ``friction_model="tanh"`` is refused.

The state vector (names by :func:`state_names`): ``X, v, Fn, P`` (platform displacement and
velocity, carried smooth force, chamber pressure), then ``ua`` (force actuator) or
``md, Pref`` (valve), then ``q, vp, Fm`` (compliant mount: deflection from the unloaded
mount, payload velocity, mount force), then ``W0..W{K-1}`` (the window of ``z``) and
``Y0..Y{L-1}`` (the exponential sums). :func:`state_from_kernel` reads it from the compiled
step's arrays.

Examples
--------
>>> from pneustudy import active, casadi_rig
>>> plant = active.make_plant("force", mass_kg=10, pressure_bar=1.2)
>>> F, names = casadi_rig.plant_step_function(plant)
>>> names[:5], F.name_in()
(('X', 'v', 'Fn', 'P', 'ua'), ['x', 'cmd', 'xi', 'vi'])
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Sequence

import numpy as np

from . import laws
from ._packing import ACT_LAYOUT, RIG_LAYOUT

__all__ = ["NEWTON_STEPS", "OUTPUTS", "state_names", "step_function", "plant_step_function",
           "state_from_kernel", "kernel_inputs"]

#: Newton corrections of the slip velocity per step (after the first, from the stick
#: velocity): quadratic convergence from an error of ~1e-9 makes two enough; three for margin.
NEWTON_STEPS = 3

#: Outputs of the step function's second result, after the last step of the period.
OUTPUTS = ("X0", "v0", "z", "F_gas", "F_rubber", "F_friction", "pressure_abs", "q", "vp", "a0", "ap")


def _kind(act: np.ndarray) -> int:
    return int(round(float(act[ACT_LAYOUT.index("kind")])))


def state_names(prm: np.ndarray, act: np.ndarray, K: int, L: int) -> tuple[str, ...]:
    """Names of the state vector of :func:`step_function` for this rig and add-on.

    Parameters
    ----------
    prm : numpy.ndarray
        Packed rig (:func:`pneustudy._packing.pack_rig`).
    act : numpy.ndarray
        Packed add-on (:func:`pneustudy._packing.pack_actuator`).
    K, L : int
        Exact history terms and exponentials of the tail.

    Returns
    -------
    tuple of str
    """
    kind = _kind(act)
    names = ["X", "v", "Fn", "P"]
    if kind == 1:
        names.append("ua")
    elif kind == 2:
        names += ["md", "Pref"]
    if prm[RIG_LAYOUT.index("k_mount")] > 0.0:
        names += ["q", "vp", "Fm"]
    names += [f"W{k}" for k in range(K)] + [f"Y{l}" for l in range(L)]
    return tuple(names)


def step_function(prm: np.ndarray, act: np.ndarray, w: np.ndarray, r: np.ndarray, d: np.ndarray,
                  h: float, nsub: int, *, name: str = "rig_step"):
    """casadi ``F(x, cmd, xi, vi) -> (x+, y)``: ``nsub`` compiled steps with ``cmd`` held.

    ``xi, vi`` (length ``nsub``) are the bogie displacement and velocity at the end of each
    step; ``y`` is :data:`OUTPUTS` after the last step (``q, vp`` are 0 and ``v0`` for a rigid
    mount; ``a0, ap`` the platform and payload accelerations over the last step).

    Parameters
    ----------
    prm, act : numpy.ndarray
        Packed rig and add-on, as the compiled step takes them.
    w : numpy.ndarray
        The ``K + 1`` exact weights (:func:`pneustudy.fractional.exact_weights`).
    r, d : numpy.ndarray
        Rates and coefficients of the exponential tail (:func:`pneustudy.fractional.soe_tail`).
    h : float
        Step (s).
    nsub : int
        Steps per call.
    name : str
        Name of the casadi Function.

    Returns
    -------
    casadi.Function
    """
    import casadi as ca

    prm = np.asarray(prm, float)
    act = np.asarray(act, float)
    g = {k: float(prm[i]) for i, k in enumerate(RIG_LAYOUT)}
    a = {k: float(act[i]) for i, k in enumerate(ACT_LAYOUT)}
    if g["tanh_friction"] > 0.5:
        raise ValueError("friction_model: 'tanh' is not written in the casadi step; allowed 'coulomb'")
    w = np.asarray(w, float)
    r = np.asarray(r, float)
    d = np.asarray(d, float)
    K, L = w.size - 1, r.size
    if K < 1:
        raise ValueError(f"w: {w.size} weights; allowed at least 2")
    nsub = int(nsub)
    if nsub < 1:
        raise ValueError(f"nsub: {nsub} is out of range; allowed an integer >= 1")
    h = float(h)
    names = state_names(prm, act, K, L)
    ix = {k: i for i, k in enumerate(names)}
    kind = _kind(act)
    mount = g["k_mount"] > 0.0
    x = ca.SX.sym("x", len(names))
    cmd = ca.SX.sym("cmd")
    xi_s = ca.SX.sym("xi", nsub)
    vi_s = ca.SX.sym("vi", nsub)

    one_step = _implicit_step(g, h, w, r, d)
    from ._kernel import mount_pre  # its Python source on casadi symbols (numba is not called)

    prm_list = [float(v_) for v_ in prm]
    hh = 0.5 * h
    rr = ca.DM(r)

    X, v, Fn, P = x[ix["X"]], x[ix["v"]], x[ix["Fn"]], x[ix["P"]]
    W = x[ix["W0"]:ix["W0"] + K]
    Y = x[ix["Y0"]:ix["Y0"] + L] if L else ca.SX(0, 1)
    ua = x[ix["ua"]] if kind == 1 else None
    md = x[ix["md"]] if kind == 2 else None
    Pref = x[ix["Pref"]] if kind == 2 else g["P_eq"]
    if mount:
        q, vp, Fm = x[ix["q"]], x[ix["vp"]], x[ix["Fm"]]
    else:
        q = vp = Fm = 0.0
    m0 = g["m0"]
    out = None
    a0 = ap = 0.0
    with warnings.catch_warnings():
        # pneustudy.laws are numpy expressions; on casadi symbols numpy dispatches to casadi
        # (casadi's legacy numpy mode, which it announces once with a FutureWarning)
        warnings.filterwarnings("ignore", message="(?s).*numpy function was called on a casadi value",
                                category=FutureWarning)
        for j in range(nsub):
            u, ua, md, Pref, Fn, P = _actuator(kind, a, g, h, cmd, ua, md, Pref, Fn, P, W[0])
            v_prev = v
            vp_prev = vp if mount else v
            if mount:   # the payload's trapezoidal step, eliminated: the compiled step's own arithmetic
                c1, dm, A0, Cm, Mr, R0, rn = mount_pre.py_func(prm_list, h, v, q, vp, Fm)
            else:
                c1 = dm = 0.0
            X, v, z1, Fn, Fc, Fg, Frub, P = one_step(X, v, Fn, W, Y, Pref, xi_s[j], vi_s[j], u, c1, dm)
            if mount:
                r1 = (R0 - m0 * v) / Mr
                q = q + hh * (rn + r1)
                vp = v + r1
                Fm = A0 - Cm * r1
            old = W[K - 1]
            W = ca.vertcat(z1, W[:K - 1]) if K > 1 else z1
            if L:
                Y = rr * Y + old
            a0 = (v - v_prev) / h
            ap = ((vp if mount else v) - vp_prev) / h
            out = (X, v, z1, Fg, Frub, Fc, P)
    parts = [X, v, Fn, P]
    if kind == 1:
        parts.append(ua)
    elif kind == 2:
        parts += [md, Pref]
    if mount:
        parts += [q, vp, Fm]
    parts += [W] + ([Y] if L else [])
    xn = ca.vertcat(*parts)
    y = ca.vertcat(*out, q if mount else 0.0, vp if mount else out[1], a0, ap)
    return ca.Function(name, [x, cmd, xi_s, vi_s], [xn, y], ["x", "cmd", "xi", "vi"], ["x_next", "y"])


def _implicit_step(g: dict, h: float, w: np.ndarray, r: np.ndarray, d: np.ndarray):
    """The compiled step's implicit solve on casadi symbols: ``one_step(X, v, Fn, W, Y, Pref, xi1,
    vi1, u, c1, dm) -> (X1, v1, z1, Fs1, Fc, Fg, Frub, P)`` for the packed rig ``g`` (by name)."""
    import casadi as ca

    L = r.size
    hh = 0.5 * h
    m = g["m_plat"]
    Bh = g["nb"] * h ** (-g["alpha"])
    w0 = float(w[0])
    w0B = Bh * w0
    ks, cin = g["k_support"], g["c_inlet"]
    kstat = ks + w0B
    n = g["n"]
    Ff = g["F_fric"]
    lim = h * Ff
    relative = g["relative_friction"] > 0.5
    wh = ca.DM(w[1:])
    dd = ca.DM(d)

    def spring(z, Pref):
        """(Fg, Fr, dS, P) at z: the laws of pneustudy.laws, n springs."""
        H = g["L2"] + z
        V = g["V_con"] + g["V_slope"] * H
        P = laws.polytropic_pressure(Pref, g["V_eq"], V, g["lam"])
        Fg = n * laws.gas_force(P, g["p_atm"], g["A_ef"])
        dFg = n * laws.gas_force_dz(P, V, g["lam"], g["V_slope"], g["A_ef"])
        Fr = n * laws.rubber_elastic_force(H, g["C_rub"], g["c2_rub"], g["h0"])
        dFr = n * laws.rubber_elastic_dz(H, g["C_rub"], g["c2_rub"], g["h0"])
        return Fg, Fr, dFg + dFr, P

    def one_step(X, v, Fn, W, Y, Pref, xi1, vi1, u, c1, dm):
        hist = ca.dot(wh, W) + (ca.dot(dd, Y) if L else 0.0)
        base = X + hh * v - xi1
        vref = vi1 if relative else 0.0

        def smooth(vv):
            z = base + hh * vv
            Fg, Fr, dS, P = spring(z, Pref)
            Fv = Bh * (w0 * z + hist)
            Fs = Fg + Fr - Fv - ks * z - cin * (vv - vi1) + g["F_pre"] - m * g["g"]
            return Fs, Fg, Fr - Fv, dS, P, z

        def resid(vv):
            Fs, Fg, Frub, dS, P, z = smooth(vv)
            G = m * (vv - v) - hh * (Fn + Fs) - h * u - c1 + dm * vv
            dG = m + dm + hh * (hh * (kstat - dS) + cin)
            return G, dG

        Gref, dGref = resid(vref)
        if Ff > 0.0:
            stick = ca.fabs(Gref) <= lim
            target = ca.if_else(Gref > 0, lim, -lim)
        else:
            stick = None
            target = 0.0
        vs = vref - (Gref - target) / dGref
        for _ in range(NEWTON_STEPS):
            G, dG = resid(vs)
            vs = vs - (G - target) / dG
        if stick is not None:
            v1 = ca.if_else(stick, vref, vs)
            Fc = ca.if_else(stick, Gref / h, target / h)
        else:
            v1 = vs
            Fc = 0.0
        Fs1, Fg1, Frub1, _, P1, z1 = smooth(v1)
        return z1 + xi1, v1, z1, Fs1, Fc, Fg1, Frub1, P1

    return one_step


def _actuator(kind: int, a: dict, g: dict, h: float, cmd, ua, md, Pref, Fn, P, z):
    """One step of the add-on on casadi symbols: the force actuator's lag and rate limit (kind 1)
    or the valve's flow into the chamber at ``z`` (kind 2). Returns (u, ua, md, Pref, Fn, P)."""
    import casadi as ca

    n = g["n"]
    u = 0.0
    if kind == 1:
        c = ca.fmin(ca.fmax(cmd, -a["force_f_max"]), a["force_f_max"])
        ua1 = c + (ua - c) * math.exp(-h / a["force_tau"])
        dmax = a["force_rate_max"] * h
        ua1 = ca.fmin(ca.fmax(ua1, ua - dmax), ua + dmax)
        u = 0.5 * (ua + ua1)
        ua = ua1
    elif kind == 2:
        c = ca.fmin(ca.fmax(cmd, -a["valve_mdot_max"]), a["valve_mdot_max"])
        md1 = c + (md - c) * math.exp(-h / a["valve_tau"])
        V = g["V_con"] + g["V_slope"] * (g["L2"] + z)
        mdel = laws.delivered_flow(0.5 * (md + md1), P, a["valve_p_supply"], g["p_atm"],
                                   a["valve_C_valve"], a["valve_rho_anr"], a["valve_b_valve"])
        lam = g["lam"]
        Pref = Pref + h * lam * a["valve_RT"] * mdel / V * (V / g["V_eq"]) ** lam
        P1 = laws.polytropic_pressure(Pref, g["V_eq"], V, lam)
        Fn = Fn + n * g["A_ef"] * (P1 - P)
        P = P1
        md = md1
    return u, ua, md, Pref, Fn, P


def kernel_inputs(plant, *, horizon: int = 10**7) -> dict[str, Any]:
    """The packed arrays the closed loop steps for ``plant``: ``prm, act, w, r, d, h, nsub``.

    The same :class:`pneustudy.simulate.RigStepper` and add-on :func:`pneustudy.active.closed_loop`
    builds (without compiling a kernel).

    Parameters
    ----------
    plant : pneustudy.active.Plant
    horizon : int
        Steps the exponential tail is fitted for (the closed loop uses the run's length).

    Returns
    -------
    dict
    """
    from ._packing import pack_actuator, pack_rig
    from ._grid import MEMORY
    from .fractional import exact_weights, soe_tail
    from .rig import RigModel

    model = RigModel.from_params(plant.params)
    r, d, _ = soe_tail(model.alpha, MEMORY, int(horizon), "wsgd")
    return {"prm": pack_rig(model), "act": pack_actuator(plant.actuator_model()),
            "w": np.array(exact_weights(model.alpha, MEMORY, "wsgd")), "r": np.array(r), "d": np.array(d),
            "h": float(plant.dt_sub), "nsub": int(plant.substeps)}


def plant_step_function(plant, *, horizon: int = 10**7):
    """:func:`step_function` for an active plant, one control period ``plant.Ts`` per call.

    Parameters
    ----------
    plant : pneustudy.active.Plant
    horizon : int
        As :func:`kernel_inputs`.

    Returns
    -------
    F : casadi.Function
    names : tuple of str
        The state names (:func:`state_names`).
    """
    k = kernel_inputs(plant, horizon=horizon)
    F = step_function(k["prm"], k["act"], k["w"], k["r"], k["d"], k["h"], k["nsub"])
    return F, state_names(k["prm"], k["act"], k["w"].size - 1, k["r"].size)


def state_from_kernel(names: Sequence[str], st: np.ndarray, zz: np.ndarray, y: np.ndarray,
                      out: np.ndarray, xa: np.ndarray | None = None) -> np.ndarray:
    """The state vector of :func:`step_function` from the compiled step's arrays.

    Parameters
    ----------
    names : sequence of str
        :func:`state_names`.
    st, zz, y, out : numpy.ndarray
        The step state, ring of ``z``, exponential sums and output of
        :func:`pneustudy._kernel.step` (:meth:`pneustudy.simulate.RigStepper.kernel_arrays`).
    xa : numpy.ndarray, optional
        The add-on state ``[ua, md, P_ref]`` of the closed loop's compiled advance.

    Returns
    -------
    numpy.ndarray
    """
    K = zz.size // 2
    p = int(st[3])
    vals = {"X": st[0], "v": st[1], "Fn": st[2], "P": out[6], "q": st[5], "vp": st[6], "Fm": st[7]}
    if xa is not None:
        vals.update(ua=xa[0], md=xa[1], Pref=xa[2])
    for j in range(1, K + 1):
        vals[f"W{j - 1}"] = zz[p + K - j + 1]
    for l in range(y.size):
        vals[f"Y{l}"] = y[l]
    return np.array([float(vals[k]) for k in names])
