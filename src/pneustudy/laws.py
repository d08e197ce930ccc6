"""The rig's force laws, written once: gas, rubber, mount, friction, valve flow.

Every consumer of the physics calls these functions: :mod:`pneustudy.spring` (the spring's
static laws), :mod:`pneustudy.rig` (``forces``, ``spring_force``, equilibrium), the compiled
time-stepping kernels (:mod:`pneustudy._kernel`, which compiles these very functions with
numba, and the actuated plants of :mod:`pneustudy.active` that step on it), and the casadi
models (the functions accept casadi symbols). To allow all of that they are branch-free
expressions of arithmetic and numpy ufuncs (``np.log``, ``np.maximum``, ``np.tanh`` ...):
they take floats, numpy arrays or casadi ``SX``/``MX`` alike.

Conventions (SI; forces on the platform, up positive; ``z = X0 - Xi``, ``H = L2 + z``):

* gas: ``P = P_ref (V_ref / V)^lambda`` (Eq 2; ``P_ref`` is the pressure the chamber holds
  at the volume ``V_ref``; sealed chamber: ``P_eq`` at ``V(L2)``; with a valve ``P_ref``
  changes with the air let in or out), ``F_gas = (P - P0) A_ef`` per spring (Eq 10);
* rubber: ``k_x(H) = C H / (H^2 + c2)`` (Eq 17, sign corrected) above the activation length
  ``h0`` and slack below it; the elastic force is ``-integral_{h0}^{H} k_x dh`` (Eq 21 as
  read, see :mod:`pneustudy.rig`), per connector;
* mount: the force of the payload's mount on the platform, ``k_c q + c_c q'`` with ``q`` the
  payload's displacement relative to the platform;
* friction: Eq 19, ``-F sign(v)`` (Coulomb; the integrators treat it as set-valued) or the
  smooth ``-F tanh(v / v_s)``;
* valve: ISO 6358 flow ``C rho_ANR p_up psi(p_down / p_up)``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rubber_constant", "rubber_c2", "polytropic_pressure", "gas_force", "gas_force_dz",
           "rubber_elastic_force", "rubber_elastic_dz", "rubber_curvature_bound", "mount_force",
           "friction_coulomb", "friction_smooth", "friction_smooth_dv", "iso6358_psi", "valve_capacity", "delivered_flow"]


def rubber_constant(E: float, thickness: float, eps2: float, dm: float) -> float:
    """``C`` of Eq 17 written as ``k_x(H) = C H / (H^2 + c2)`` (N).

    ``C = E delta pi (1/eps2 - 1) d_m / ln(1/eps2)`` (the printed leading minus sign dropped,
    see :mod:`pneustudy.spring`).

    Parameters
    ----------
    E : float
        Young's modulus of the rubber (Pa).
    thickness : float
        Wall thickness ``delta`` (m).
    eps2 : float
        Diameter ratio of the cone, in (0, 1).
    dm : float
        Mean diameter (m).

    Returns
    -------
    float
    """
    return E * thickness * math.pi * (1.0 / eps2 - 1.0) * dm / np.log(1.0 / eps2)


def rubber_c2(D1: float, dm: float) -> float:
    """``c2 = ((D1 - d_m) / 2)^2`` of Eq 17 (m^2).

    Parameters
    ----------
    D1, dm : float
        Outer and mean diameter (m).

    Returns
    -------
    float
    """
    return ((D1 - dm) / 2.0) ** 2


def polytropic_pressure(P_ref, V_ref, V, lam):
    """Absolute pressure ``P_ref (V_ref / V)^lambda`` of a polytropic chamber (Pa), Eq 2.

    Parameters
    ----------
    P_ref : float or array
        Pressure at the volume ``V_ref`` (Pa, absolute).
    V_ref : float
        Reference volume (m^3).
    V : float or array
        Volume (m^3), > 0.
    lam : float
        Polytropic index.
    """
    return P_ref * (V_ref / V) ** lam


def gas_force(P, p_atm, A_ef):
    """Pneumatic force of one chamber on the platform, ``(P - P0) A_ef`` (N), Eq 10.

    Parameters
    ----------
    P : float or array
        Chamber pressure (Pa, absolute).
    p_atm : float
        Ambient pressure ``P0`` (Pa).
    A_ef : float
        Effective area (m^2).
    """
    return (P - p_atm) * A_ef


def gas_force_dz(P, V, lam, V_slope, A_ef):
    """``dF_gas / dz`` of one sealed chamber (N/m): ``-lambda P V_slope A_ef / V`` (Eq 11 corrected).

    Parameters
    ----------
    P : float or array
        Pressure (Pa).
    V : float or array
        Volume (m^3).
    lam : float
        Polytropic index.
    V_slope : float
        ``dV/dH`` (m^2).
    A_ef : float
        Effective area (m^2).
    """
    return -lam * P * V_slope * A_ef / V


def rubber_elastic_force(H, C, c2, h0):
    """Elastic force of one rubber connector (N): ``-C/2 ln((H^2 + c2)/(h0^2 + c2))`` above ``h0``, else 0.

    Branch-free: ``ln(max(H^2 + c2, h0^2 + c2) / (h0^2 + c2))`` is exactly 0 at and below
    ``h0`` (Eq 17, 21 as read).

    Parameters
    ----------
    H : float or array
        Floating height (m).
    C, c2 : float
        Eq 17 constants (:func:`rubber_constant`, :func:`rubber_c2`).
    h0 : float
        Activation length (m), >= 0.
    """
    D0 = h0 * h0 + c2
    return -0.5 * C * np.log(np.maximum(H * H + c2, D0) / D0)


def rubber_elastic_dz(H, C, c2, h0):
    """``dF_rub,el / dH`` of one connector (N/m): ``-k_x(H)`` above ``h0``, else 0.

    Parameters
    ----------
    H, C, c2, h0
        As :func:`rubber_elastic_force`.
    """
    return -C * H / (H * H + c2) * (H > h0)


def rubber_curvature_bound(H, C, c2, h0):
    """``|d^2 F_rub,el / dH^2|`` of one connector above ``h0`` (N/m^2), else 0.

    Used by the compiled step to bound the error of its one-correction solve.

    Parameters
    ----------
    H, C, c2, h0
        As :func:`rubber_elastic_force`.
    """
    D = H * H + c2
    return np.abs(C * (c2 - H * H)) / (D * D) * (H > h0)


def mount_force(k_mount, c_mount, q, dq):
    """Force of the payload's mount on the platform (N): ``k_c q + c_c q'``.

    Parameters
    ----------
    k_mount, c_mount : float
        Mount stiffness (N/m) and viscous coefficient (N s/m).
    q : float or array
        Payload displacement relative to the platform (m), from the unloaded mount.
    dq : float or array
        Its rate ``v_p - X0'`` (m/s).
    """
    return k_mount * q + c_mount * dq


def friction_coulomb(F_fric, v):
    """Coulomb friction ``-F sign(v)`` (N, Eq 19); 0 at ``v = 0`` where the force is set-valued.

    Parameters
    ----------
    F_fric : float
        Friction limit ``2 f m0 g`` (N).
    v : float or array
        Sliding velocity (m/s).
    """
    return -F_fric * np.sign(v)


def friction_smooth(F_fric, v, v_smooth):
    """Smoothed friction ``-F tanh(v / v_s)`` (N).

    Parameters
    ----------
    F_fric : float
        Friction limit (N).
    v : float or array
        Sliding velocity (m/s).
    v_smooth : float
        Velocity scale (m/s).
    """
    return -F_fric * np.tanh(v / v_smooth)


def friction_smooth_dv(F_fric, v, v_smooth):
    """``d/dv`` of :func:`friction_smooth`: ``-F (1 - tanh^2(v / v_s)) / v_s`` (N s/m).

    The implicit steps' Newton iterations need it.

    Parameters
    ----------
    F_fric, v, v_smooth
        As :func:`friction_smooth`.
    """
    th = np.tanh(v / v_smooth)
    return -F_fric * (1.0 - th * th) / v_smooth


def iso6358_psi(r, b):
    """ISO 6358 flow function: 1 when choked (``r <= b``), ``sqrt(1 - ((r - b)/(1 - b))^2)`` above, 0 at ``r >= 1``.

    Parameters
    ----------
    r : float or array
        Pressure ratio downstream / upstream.
    b : float
        Critical pressure ratio, in [0, 1).
    """
    rr = np.minimum(np.maximum(r, 0.0), 1.0)
    x = np.minimum(np.maximum((rr - b) / (1.0 - b), 0.0), 1.0)
    return np.sqrt(1.0 - x * x)


def valve_capacity(P, p_supply, p_atm, C_valve, rho_anr, b_valve):
    """Largest mass flow (kg/s) the fully open valve passes into and out of the chamber.

    ``q = C rho_ANR p_up psi(p_down / p_up)``: filling from ``p_supply``, exhausting to ``p_atm``.

    Parameters
    ----------
    P : float or array
        Chamber pressure (Pa, absolute), > 0.
    p_supply, p_atm : float
        Supply and ambient pressure (Pa).
    C_valve : float
        Sonic conductance (m^3/(s Pa)).
    rho_anr : float
        Air density at ANR conditions (kg/m^3).
    b_valve : float
        Critical pressure ratio.

    Returns
    -------
    q_in, q_out : float or array
        Non-negative flows (kg/s).
    """
    k = C_valve * rho_anr
    q_in = k * p_supply * iso6358_psi(P / p_supply, b_valve) * (P < p_supply)
    q_out = k * P * iso6358_psi(p_atm / np.maximum(P, 1.0), b_valve) * (P > p_atm)
    return q_in, q_out


def delivered_flow(md, P, p_supply, p_atm, C_valve, rho_anr, b_valve):
    """The spool's mass flow ``md`` (kg/s, + into the chamber) limited by :func:`valve_capacity`.

    Parameters
    ----------
    md : float or array
        Flow the spool would pass (kg/s).
    P : float or array
        Chamber pressure (Pa, absolute).
    p_supply, p_atm, C_valve, rho_anr, b_valve : float
        As :func:`valve_capacity`.
    """
    q_in, q_out = valve_capacity(P, p_supply, p_atm, C_valve, rho_anr, b_valve)
    return np.minimum(np.maximum(md, 0.0), q_in) + np.maximum(np.minimum(md, 0.0), -q_out)
