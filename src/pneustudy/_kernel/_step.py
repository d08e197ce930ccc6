"""The implicit trapezoidal step of the rig (rigid, or with the payload on its mount): the spring forces, the one-correction solve and its safeguarded Newton fallback, the rig's guards."""

from __future__ import annotations

import math

from numba import njit

from ._layout import (BAD_VOLUME, FM, I_AEF, I_C2, I_CC, I_CIN, I_CR, I_FF, I_FMOD, I_FON, I_FPRE, I_G, I_H0, I_HMAX,
                      I_HMIN, I_KC, I_KS, I_L2, I_LAM, I_M, I_M0, I_N, I_PATM, I_PEQ, I_VCON, I_VEQ, I_VS, I_VSL,
                      NEWTON_TOL, NO_CONVERGENCE, NONFINITE, OK, PREDICT_TOL, STOP_HIGH, STOP_LOW, friction_smooth,
                      friction_smooth_dv, gas_force, gas_force_dz, pressure, rubber_curvature, rubber_dz, rubber_force)


@njit(cache=True, nogil=True, fastmath=FM)
def spring(prm, z):
    """Gas and elastic rubber force of the springs at ``z``, their z-derivatives, a bound of
    the curvature of their sum, the pressure and its z-derivative.

    Same arithmetic as :func:`pneustudy.rig.spring_force_scalar` for the forces and ``dS``.
    Returns (Fg, Fr, dFg, dFr, S2, P, dP).
    """
    n = prm[I_N]
    H = prm[I_L2] + z
    V = prm[I_VCON] + prm[I_VSL] * H
    if V <= 0.0:
        return math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan
    lam = prm[I_LAM]
    vs = prm[I_VSL]
    A = prm[I_AEF]
    P = pressure(prm[I_PEQ], prm[I_VEQ], V, lam)
    Fg = gas_force(P, prm[I_PATM], A)
    dFg = gas_force_dz(P, V, lam, vs, A)
    S2 = -(lam + 1.0) * vs / V * dFg
    C = prm[I_CR]
    c2 = prm[I_C2]
    h0 = prm[I_H0]
    Fr = rubber_force(H, C, c2, h0)
    dFr = rubber_dz(H, C, c2, h0)
    S2 += rubber_curvature(H, C, c2, h0)
    dP = -lam * P * vs / V
    return n * Fg, n * Fr, n * dFg, n * dFr, n * S2, P, dP


@njit(cache=True, nogil=True, fastmath=FM)
def smooth_force(prm, z, v, vi1, Bh, w0, hist):
    Fg, Fr, dFg, dFr, S2, P, dP = spring(prm, z)
    Fv = Bh * (w0 * z + hist)
    Fs = (Fg + Fr - Fv - prm[I_KS] * z - prm[I_CIN] * (v - vi1) + prm[I_FPRE]
          - prm[I_M] * prm[I_G])
    return Fs, Fg, Fr - Fv, dFg + dFr, P


@njit(cache=True, nogil=True, fastmath=FM)
def advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm):
    """The safeguarded Newton iteration of the trapezoidal step (started at the reference
    velocity; used when the one-correction step of :func:`advance` is not safe).

    ``c1 - dm v`` is the mount's impulse on the platform (0, 0 for a rigid mount).
    Returns (X1, v1, z1, Fs1, Fc, Fg, Frub, P, status).
    """
    m = prm[I_M]
    Ff = prm[I_FF]
    vref = vi1 if prm[I_FON] > 0.5 else 0.0
    tanh_model = prm[I_FMOD] > 0.5
    hh = 0.5 * h
    kstat = prm[I_KS] + Bh * w0
    cin = prm[I_CIN]
    base = Xn + hh * vn - xi1

    # residual G(v) = m (v - vn) - h/2 (Fn + Fs(v)) - h u - (c1 - dm v); increasing in v
    z = base + hh * vref
    Fs, Fg, Frub, dS, P = smooth_force(prm, z, vref, vi1, Bh, w0, hist)
    if not math.isfinite(Fs):
        return 0.0, 0.0, z, 0.0, 0.0, 0.0, 0.0, math.nan, BAD_VOLUME
    G = m * (vref - vn) - hh * (Fn + Fs) - h * u - c1 + dm * vref
    dG = m + dm + hh * (hh * (kstat - dS) + cin)
    target = 0.0
    v = vref
    if Ff > 0.0 and not tanh_model:
        if abs(G) <= h * Ff:  # stick: velocity exactly vref, friction holds
            X1 = base + hh * vref + xi1
            return X1, vref, z, Fs, G / h, Fg, Frub, P, OK
        target = h * Ff if G > 0 else -h * Ff
    v = vref - (G - target) / dG
    if tanh_model and Ff > 0.0:
        v = vn
    lo = -math.inf
    hi = math.inf
    for _ in range(60):
        z = base + hh * v
        Fs, Fg, Frub, dS, P = smooth_force(prm, z, v, vi1, Bh, w0, hist)
        if not math.isfinite(Fs):
            return 0.0, 0.0, z, 0.0, 0.0, 0.0, 0.0, math.nan, BAD_VOLUME
        phi = m * (v - vn) - hh * (Fn + Fs) - h * u - c1 + dm * v - target
        dphi = m + dm + hh * (hh * (kstat - dS) + cin)
        Fc = target / h
        dFc = 0.0
        if tanh_model and Ff > 0.0:
            Fc = friction_smooth(Ff, v - vref, prm[I_VS])
            dFc = friction_smooth_dv(Ff, v - vref, prm[I_VS])
            phi -= h * Fc
            dphi -= h * dFc
        dv = -phi / dphi
        if abs(dv) <= NEWTON_TOL * (abs(v) + 1e-3):
            # converged: take the last Newton step and update the smooth force to first
            # order in it (the neglected term is O(S'' (h dv / 2)^2), below 1e-20 N)
            Fs += (hh * (dS - kstat) - cin) * dv
            Fc += dFc * dv
            z += hh * dv
            return z + xi1, v + dv, z, Fs, Fc, Fg, Frub, P, OK
        if phi > 0.0:
            hi = min(hi, v)
        else:
            lo = max(lo, v)
        vnew = v + dv
        if (vnew <= lo or vnew >= hi) and math.isfinite(lo) and math.isfinite(hi):
            vnew = 0.5 * (lo + hi)
        v = vnew
    return z + xi1, v, z, Fs, 0.0, Fg, Frub, P, NO_CONVERGENCE


@njit(cache=True, nogil=True, fastmath=FM)
def advance(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm, vpred):
    """One step of the trapezoidal (Moreau-Jean theta = 1/2) scheme with implicit friction.

    Solves ``G(v) = m (v - vn) - h/2 (Fn + Fs(v)) - h u - (c1 - dm v) = h Fc`` for the new
    velocity: one evaluation of the spring forces at the predictor ``vpred`` and one Newton
    correction, the smooth force updated to first order; exact to within ``PREDICT_TOL``
    by the curvature bound, else :func:`advance_iter`. Returns (X1, v1, z1, Fs1, Fc, Fg,
    Frub, P, status).
    """
    Ff = prm[I_FF]
    tanh_model = prm[I_FMOD] > 0.5
    if tanh_model and Ff > 0.0:
        return advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
    m = prm[I_M]
    vref = vi1 if prm[I_FON] > 0.5 else 0.0
    hh = 0.5 * h
    w0B = Bh * w0
    kstat = prm[I_KS] + w0B
    cin = prm[I_CIN]
    base = Xn + hh * vn - xi1
    vp = vpred
    z = base + hh * vp
    Fg, Fr, dFg, dFr, S2, P, dP = spring(prm, z)
    if not math.isfinite(Fg):
        return advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
    Fv = Bh * (w0 * z + hist)
    Fs = (Fg + Fr - Fv - prm[I_KS] * z - cin * (vp - vi1) + prm[I_FPRE] - m * prm[I_G])
    dS = dFg + dFr
    G = m * (vp - vn) - hh * (Fn + Fs) - h * u - c1 + dm * vp
    dG = m + dm + hh * (hh * (kstat - dS) + cin)
    slope = hh * (dS - kstat) - cin  # dFs/dv
    # bound (x10) of the velocity error of the linearised solve per unit (v - vp)^2
    cq = 5.0 * hh * hh * hh * S2 / dG
    target = 0.0
    if Ff > 0.0:
        dr = vref - vp
        Gref = G + dG * dr
        E = cq * dr * dr * dG
        lim = h * Ff
        if abs(Gref) + E <= lim:  # stick: velocity exactly vref, friction holds
            if cq * dr * dr > PREDICT_TOL * (abs(vref) + 1e-3):
                return advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
            z1 = base + hh * vref
            dz = hh * dr
            return (z1 + xi1, vref, z1, Fs + slope * dr, Gref / h, Fg + dFg * dz,
                    Fr + dFr * dz - Fv - w0B * dz, P + dP * dz, OK)
        if abs(Gref) - E <= lim:  # too close to the threshold to decide on the linear model
            return advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
        target = lim if Gref > 0 else -lim
    dv = -(G - target) / dG
    v = vp + dv
    if cq * dv * dv > PREDICT_TOL * (abs(v) + 1e-3):
        return advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
    dz = hh * dv
    z1 = z + dz
    h0 = prm[I_H0]
    if (prm[I_L2] + z1 > h0) != (prm[I_L2] + z > h0):  # across the rubber's activation kink
        return advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
    return (z1 + xi1, v, z1, Fs + slope * dv, target / h, Fg + dFg * dz,
            Fr + dFr * dz - Fv - w0B * dz, P + dP * dz, OK)


@njit(cache=True, nogil=True, fastmath=FM)
def check(prm, z, v, P):
    if not (math.isfinite(z) and math.isfinite(v)):
        return NONFINITE
    if not math.isfinite(P):
        return BAD_VOLUME
    H = prm[I_L2] + z
    if H <= prm[I_HMIN]:
        return STOP_LOW
    if H >= prm[I_HMAX]:
        return STOP_HIGH
    return OK


@njit(cache=True, nogil=True, fastmath=FM)
def mount_pre(prm, h, vn, qn, vpn, Fmn):
    """Trapezoidal payload step, eliminated: the mount's impulse on the platform is
    ``c1 - dm v1`` (affine in the platform's new velocity ``v1``).

    Payload ``m0 vp' = Fm - m0 g`` with the mount force ``Fm = -kc q - cc (vp - v)`` and
    ``q' = vp - v``; with ``r = vp - v`` at the new time ``r1 = (R0 - m0 v1) / Mr``.
    Returns (c1, dm, A0, Cm, Mr, R0, rn).
    """
    m0 = prm[I_M0]
    kc = prm[I_KC]
    cc = prm[I_CC]
    hh = 0.5 * h
    rn = vpn - vn
    A0 = -kc * (qn + hh * rn)
    Cm = kc * hh + cc
    Mr = m0 + hh * Cm
    R0 = hh * (Fmn + A0) - h * m0 * prm[I_G] + m0 * vpn
    c1 = hh * (-Fmn - A0 + Cm * R0 / Mr)
    dm = hh * Cm * m0 / Mr
    return c1, dm, A0, Cm, Mr, R0, rn


@njit(cache=True, nogil=True, fastmath=FM)
def advance_mount(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, qn, vpn, Fmn, vpred):
    """One step of the rig with the payload on a compliant mount (same scheme as :func:`advance`).

    Returns (X1, v1, z1, Fs1, Fc, Fg, Frub, P, status, q1, vp1, Fm1).
    """
    c1, dm, A0, Cm, Mr, R0, rn = mount_pre(prm, h, vn, qn, vpn, Fmn)
    X1, v1, z1, Fs1, Fc, Fg, Frub, P, st = advance(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u,
                                                   c1, dm, vpred)
    r1 = (R0 - prm[I_M0] * v1) / Mr
    q1 = qn + 0.5 * h * (rn + r1)
    if st == OK and not (math.isfinite(q1) and math.isfinite(r1)):
        st = NONFINITE
    return X1, v1, z1, Fs1, Fc, Fg, Frub, P, st, q1, v1 + r1, A0 - Cm * r1
