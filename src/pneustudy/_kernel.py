"""Compiled (numba) time-stepping kernels of :mod:`pneustudy.simulate`; private.

Everything here works on packed float arrays so that one call covers one run or one step with
little dispatch overhead. The numerical method is documented in :mod:`pneustudy.simulate`;
the reference implementation that this kernel must reproduce is :mod:`pneustudy._reference`.

``@njit(cache=True, nogil=True, fastmath=_FM)``: compiled once per machine (a few seconds), loaded from the
cache afterwards; the GIL is released so that threads run runs in parallel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .rig import spring_force_scalar

# indices into the packed parameter vector (see simulate._pack)
I_M, I_N, I_L2, I_VCON, I_VSL, I_PEQ, I_VEQ, I_LAM, I_PATM, I_AEF = range(10)
I_CR, I_C2, I_H0, I_NB, I_ALPHA, I_KS, I_CIN, I_FF, I_FPRE, I_G = range(10, 20)
I_HMIN, I_HMAX, I_FON, I_FMOD, I_VS = range(20, 25)
# compliant mount: payload mass, mount stiffness and viscous coefficient (I_KC = 0: rigid;
# then I_M is the whole moving mass, else the platform's own mass)
I_M0, I_KC, I_CC = range(25, 28)
N_PRM = 28

#: Newton step tolerance, relative to |v| + 1 mm/s.
NEWTON_TOL = 1e-6

# status codes
OK, STOP_LOW, STOP_HIGH, BAD_VOLUME, NONFINITE, NO_CONVERGENCE = 0, 1, 2, 3, 4, 5

#: fast-math flags: reassociation and contraction only (vectorised sums), NaN/inf kept.
_FM = {"reassoc", "contract"}

_spring = njit(cache=True, nogil=True, fastmath=_FM)(spring_force_scalar)


@njit(cache=True, nogil=True, fastmath=_FM)
def _smooth_force(prm, z, v, vi1, Bh, w0, hist):
    Fg, Fr, dS, P = _spring(z, prm[I_N], prm[I_L2], prm[I_VCON], prm[I_VSL], prm[I_PEQ],
                            prm[I_VEQ], prm[I_LAM], prm[I_PATM], prm[I_AEF], prm[I_CR],
                            prm[I_C2], prm[I_H0])
    Fv = Bh * (w0 * z + hist)
    Fs = (Fg + Fr - Fv - prm[I_KS] * z - prm[I_CIN] * (v - vi1) + prm[I_FPRE]
          - prm[I_M] * prm[I_G])
    return Fs, Fg, Fr - Fv, dS, P


@njit(cache=True, nogil=True, fastmath=_FM)
def advance(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u):
    """One step of the trapezoidal (Moreau-Jean theta = 1/2) scheme with implicit friction.

    Returns (X1, v1, z1, Fs1, Fc, Fg, Frub, P, status).
    """
    m = prm[I_M]
    Ff = prm[I_FF]
    vref = vi1 if prm[I_FON] > 0.5 else 0.0
    tanh_model = prm[I_FMOD] > 0.5
    th = 0.0
    hh = 0.5 * h
    kstat = prm[I_KS] + Bh * w0
    cin = prm[I_CIN]
    base = Xn + hh * vn - xi1

    # residual G(v) = m (v - vn) - h/2 (Fn + Fs(v)) - h u ; increasing in v
    z = base + hh * vref
    Fs, Fg, Frub, dS, P = _smooth_force(prm, z, vref, vi1, Bh, w0, hist)
    if not math.isfinite(Fs):
        return 0.0, 0.0, z, 0.0, 0.0, 0.0, 0.0, math.nan, BAD_VOLUME
    G = m * (vref - vn) - hh * (Fn + Fs) - h * u
    dG = m + hh * (hh * (kstat - dS) + cin)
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
        Fs, Fg, Frub, dS, P = _smooth_force(prm, z, v, vi1, Bh, w0, hist)
        if not math.isfinite(Fs):
            return 0.0, 0.0, z, 0.0, 0.0, 0.0, 0.0, math.nan, BAD_VOLUME
        phi = m * (v - vn) - hh * (Fn + Fs) - h * u - target
        dphi = m + hh * (hh * (kstat - dS) + cin)
        Fc = target / h
        if tanh_model and Ff > 0.0:
            th = math.tanh((v - vref) / prm[I_VS])
            phi += h * Ff * th
            dphi += h * Ff * (1.0 - th * th) / prm[I_VS]
            Fc = -Ff * th
        dv = -phi / dphi
        if abs(dv) <= NEWTON_TOL * (abs(v) + 1e-3):
            # converged: take the last Newton step and update the smooth force to first
            # order in it (the neglected term is O(S'' (h dv / 2)^2), below 1e-20 N)
            Fs += (hh * (dS - kstat) - cin) * dv
            if tanh_model and Ff > 0.0:
                Fc -= Ff * (1.0 - th * th) / prm[I_VS] * dv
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


@njit(cache=True, nogil=True, fastmath=_FM)
def _advance(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm):
    """:func:`advance` with an affine extra impulse ``c1 - dm v`` on the platform (the mount).

    A copy of :func:`advance` with two extra terms, kept separate so that the rigid kernel is
    exactly as fast as before; change both together (tests compare each with the reference).
    """
    m = prm[I_M]
    Ff = prm[I_FF]
    vref = vi1 if prm[I_FON] > 0.5 else 0.0
    tanh_model = prm[I_FMOD] > 0.5
    th = 0.0
    hh = 0.5 * h
    kstat = prm[I_KS] + Bh * w0
    cin = prm[I_CIN]
    base = Xn + hh * vn - xi1

    # residual G(v) = m (v - vn) - h/2 (Fn + Fs(v)) - h u - (c1 - dm v); increasing in v
    z = base + hh * vref
    Fs, Fg, Frub, dS, P = _smooth_force(prm, z, vref, vi1, Bh, w0, hist)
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
        Fs, Fg, Frub, dS, P = _smooth_force(prm, z, v, vi1, Bh, w0, hist)
        if not math.isfinite(Fs):
            return 0.0, 0.0, z, 0.0, 0.0, 0.0, 0.0, math.nan, BAD_VOLUME
        phi = m * (v - vn) - hh * (Fn + Fs) - h * u - c1 + dm * v - target
        dphi = m + dm + hh * (hh * (kstat - dS) + cin)
        Fc = target / h
        if tanh_model and Ff > 0.0:
            th = math.tanh((v - vref) / prm[I_VS])
            phi += h * Ff * th
            dphi += h * Ff * (1.0 - th * th) / prm[I_VS]
            Fc = -Ff * th
        dv = -phi / dphi
        if abs(dv) <= NEWTON_TOL * (abs(v) + 1e-3):
            # converged: take the last Newton step and update the smooth force to first
            # order in it (the neglected term is O(S'' (h dv / 2)^2), below 1e-20 N)
            Fs += (hh * (dS - kstat) - cin) * dv
            if tanh_model and Ff > 0.0:
                Fc -= Ff * (1.0 - th * th) / prm[I_VS] * dv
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


@njit(cache=True, nogil=True, fastmath=_FM)
def _check(prm, z, v, P):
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


@njit(cache=True, nogil=True, fastmath=_FM)
def run(prm, h, nsteps, kind, amp, omega, xi_s, vi_s, u_s, w_ex, soe_r, soe_d, X0i, v0i,
        nper, nblk, store, ts, acc, scal):
    """Integrate one run of ``nsteps`` steps.

    kind 0: sine ``amp sin(omega t)``; kind 1: sampled ``xi_s, vi_s`` (length nsteps + 1).
    ``u_s``: actuator force per step (zero-order hold), length nsteps + 1 or 0.
    ``ts`` (7, nsteps + 1) receives X0, v0, z, F_gas, F_rubber, F_friction, P when ``store``.
    ``acc`` (4, nblk): per-block sum v0^2, sum vi^2, max |v0|, max |vi| over blocks of ``nper``
    samples. ``scal``: max |z|, max P, min P. Returns (status, step).
    """
    K = w_ex.shape[0] - 1
    L = soe_r.shape[0]
    w0 = w_ex[0]
    Bh = prm[I_NB] * h ** (-prm[I_ALPHA])
    zz = np.zeros(2 * K)
    y = np.zeros(L)
    p = 0
    Xn = X0i
    vn = v0i
    if kind == 0:
        # exact whole steps per period: tabulate one period of the sine
        tab_x = np.empty(nper)
        tab_v = np.empty(nper)
        for q in range(nper):
            ph = 2.0 * math.pi * q / nper
            tab_x[q] = amp * math.sin(ph)
            tab_v[q] = amp * omega * math.cos(ph)
        xi = 0.0
        vi = amp * omega
    else:
        xi = xi_s[0]
        vi = vi_s[0]
    zn = Xn - xi
    zz[p] = zn
    zz[p + K] = zn
    Fs, Fg, Frub, dS, P = _smooth_force(prm, zn, vn, vi, Bh, w0, 0.0)
    Fn = Fs
    st = _check(prm, zn, vn, P)
    if st != OK:
        return st, 0
    has_u = u_s.shape[0] > 0
    scal[0] = abs(zn)
    scal[1] = P
    scal[2] = P
    Fc = 0.0
    tail = 0.0
    for i in range(nsteps + 1):
        # record sample i
        if store:
            ts[0, i] = Xn
            ts[1, i] = vn
            ts[2, i] = zn
            ts[3, i] = Fg
            ts[4, i] = Frub
            ts[5, i] = Fc
            ts[6, i] = P
        k = i // nper
        if k < nblk:
            acc[0, k] += vn * vn
            acc[1, k] += vi * vi
            if abs(vn) > acc[2, k]:
                acc[2, k] = abs(vn)
            if abs(vi) > acc[3, k]:
                acc[3, k] = abs(vi)
        if abs(zn) > scal[0]:
            scal[0] = abs(zn)
        if P > scal[1]:
            scal[1] = P
        if P < scal[2]:
            scal[2] = P
        if i == nsteps:
            break
        # history of z for step i -> i+1 (z_{i+1-j}, j = 1..K exact, tail by exponentials)
        hist = tail
        for j in range(1, K + 1):
            hist += w_ex[j] * zz[p + K - j + 1]
        if kind == 0:
            q = (i + 1) % nper
            xi1 = tab_x[q]
            vi1 = tab_v[q]
        else:
            xi1 = xi_s[i + 1]
            vi1 = vi_s[i + 1]
        u = u_s[i] if has_u else 0.0
        X1, v1, z1, Fs1, Fc, Fg, Frub, P, st = advance(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u)
        if st == OK:
            st = _check(prm, z1, v1, P)
        if st != OK:
            return st, i + 1
        # push z1; the value leaving the exact window enters the exponential sums
        p = p + 1
        if p == K:
            p = 0
        old = zz[p]
        zz[p] = z1
        zz[p + K] = z1
        tail = 0.0
        for l in range(L):
            y[l] = soe_r[l] * y[l] + old
            tail += soe_d[l] * y[l]
        Xn, vn, zn, Fn, xi, vi = X1, v1, z1, Fs1, xi1, vi1
    return OK, nsteps


@njit(cache=True, nogil=True, fastmath=_FM)
def _mount_pre(prm, h, vn, qn, vpn, Fmn):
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


@njit(cache=True, nogil=True, fastmath=_FM)
def advance_mount(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, qn, vpn, Fmn):
    """One step of the rig with the payload on a compliant mount (same scheme as :func:`advance`).

    Returns (X1, v1, z1, Fs1, Fc, Fg, Frub, P, status, q1, vp1, Fm1).
    """
    c1, dm, A0, Cm, Mr, R0, rn = _mount_pre(prm, h, vn, qn, vpn, Fmn)
    X1, v1, z1, Fs1, Fc, Fg, Frub, P, st = _advance(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
    r1 = (R0 - prm[I_M0] * v1) / Mr
    q1 = qn + 0.5 * h * (rn + r1)
    if st == OK and not (math.isfinite(q1) and math.isfinite(r1)):
        st = NONFINITE
    return X1, v1, z1, Fs1, Fc, Fg, Frub, P, st, q1, v1 + r1, A0 - Cm * r1


@njit(cache=True, nogil=True, fastmath=_FM)
def run_mount(prm, h, nsteps, kind, amp, omega, xi_s, vi_s, u_s, w_ex, soe_r, soe_d, X0i, v0i,
              nper, nblk, store, ts, acc, scal):
    """:func:`run` with the payload on a compliant mount (``prm[I_KC] > 0``).

    ``ts`` (9, nsteps + 1) also receives the mount deflection q and the payload velocity vp;
    ``acc`` (6, nblk) also the per-block max |vp| and sum vp^2. The payload starts at rest relative to the
    platform on its static sag ``q = -m0 g / kc``.
    """
    K = w_ex.shape[0] - 1
    L = soe_r.shape[0]
    w0 = w_ex[0]
    Bh = prm[I_NB] * h ** (-prm[I_ALPHA])
    zz = np.zeros(2 * K)
    y = np.zeros(L)
    p = 0
    Xn = X0i
    vn = v0i
    if kind == 0:
        tab_x = np.empty(nper)
        tab_v = np.empty(nper)
        for q in range(nper):
            ph = 2.0 * math.pi * q / nper
            tab_x[q] = amp * math.sin(ph)
            tab_v[q] = amp * omega * math.cos(ph)
        xi = 0.0
        vi = amp * omega
    else:
        xi = xi_s[0]
        vi = vi_s[0]
    zn = Xn - xi
    zz[p] = zn
    zz[p + K] = zn
    Fs, Fg, Frub, dS, P = _smooth_force(prm, zn, vn, vi, Bh, w0, 0.0)
    Fn = Fs
    st = _check(prm, zn, vn, P)
    if st != OK:
        return st, 0
    qn = -prm[I_M0] * prm[I_G] / prm[I_KC]
    vpn = vn
    Fmn = prm[I_M0] * prm[I_G]
    has_u = u_s.shape[0] > 0
    scal[0] = abs(zn)
    scal[1] = P
    scal[2] = P
    Fc = 0.0
    tail = 0.0
    for i in range(nsteps + 1):
        if store:
            ts[0, i] = Xn
            ts[1, i] = vn
            ts[2, i] = zn
            ts[3, i] = Fg
            ts[4, i] = Frub
            ts[5, i] = Fc
            ts[6, i] = P
            ts[7, i] = qn
            ts[8, i] = vpn
        k = i // nper
        if k < nblk:
            acc[0, k] += vn * vn
            acc[1, k] += vi * vi
            if abs(vn) > acc[2, k]:
                acc[2, k] = abs(vn)
            if abs(vi) > acc[3, k]:
                acc[3, k] = abs(vi)
            if abs(vpn) > acc[4, k]:
                acc[4, k] = abs(vpn)
            acc[5, k] += vpn * vpn
        if abs(zn) > scal[0]:
            scal[0] = abs(zn)
        if P > scal[1]:
            scal[1] = P
        if P < scal[2]:
            scal[2] = P
        if i == nsteps:
            break
        hist = tail
        for j in range(1, K + 1):
            hist += w_ex[j] * zz[p + K - j + 1]
        if kind == 0:
            q = (i + 1) % nper
            xi1 = tab_x[q]
            vi1 = tab_v[q]
        else:
            xi1 = xi_s[i + 1]
            vi1 = vi_s[i + 1]
        u = u_s[i] if has_u else 0.0
        X1, v1, z1, Fs1, Fc, Fg, Frub, P, st, q1, vp1, Fm1 = advance_mount(
            prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, qn, vpn, Fmn)
        if st == OK:
            st = _check(prm, z1, v1, P)
        if st != OK:
            return st, i + 1
        p = p + 1
        if p == K:
            p = 0
        old = zz[p]
        zz[p] = z1
        zz[p + K] = z1
        tail = 0.0
        for l in range(L):
            y[l] = soe_r[l] * y[l] + old
            tail += soe_d[l] * y[l]
        Xn, vn, zn, Fn, xi, vi = X1, v1, z1, Fs1, xi1, vi1
        qn, vpn, Fmn = q1, vp1, Fm1
    return OK, nsteps


@njit(cache=True, nogil=True, fastmath=_FM)
def run_batch(prms, hs, nsteps, amps, omegas, w_ex, soe_r, soe_d, nper, nblk, acc, scal, status):
    """Run every row of a batch of sine runs (no time series); fills acc, scal, status.

    ``acc`` is (R, 6, nblk); the rigid kernel leaves rows 4-5 (max |vp|, sum vp^2) to the caller.
    """
    empty = np.zeros(0)
    ts = np.zeros((9, 0))
    for r in range(prms.shape[0]):
        if prms[r, I_KC] > 0.0:  # one branch per run: the rigid kernel stays as it was
            st, step = run_mount(prms[r], hs[r], nsteps[r], 0, amps[r], omegas[r], empty, empty, empty,
                                 w_ex[r], soe_r[r], soe_d[r], 0.0, 0.0, nper[r], nblk[r], False, ts,
                                 acc[r], scal[r])
        else:
            st, step = run(prms[r], hs[r], nsteps[r], 0, amps[r], omegas[r], empty, empty, empty,
                           w_ex[r], soe_r[r], soe_d[r], 0.0, 0.0, nper[r], nblk[r], False, ts,
                           acc[r], scal[r])
        status[r, 0] = st
        status[r, 1] = step


@njit(cache=True, nogil=True, fastmath=_FM)
def step(prm, h, Bh, st, zz, y, w_ex, soe_r, soe_d, xi1, vi1, u, out):
    """Closed-loop step: advance the packed state ``st`` = [X, v, Fn, p, n] by one step.

    ``zz`` (2K) ring of z, ``y`` (L) exponential sums; ``out`` receives
    [X0, v0, z, F_gas, F_rubber, F_friction, P]. Returns the status code.
    """
    K = w_ex.shape[0] - 1
    L = soe_r.shape[0]
    p = int(st[3])
    hist = 0.0
    for j in range(1, K + 1):
        hist += w_ex[j] * zz[p + K - j + 1]
    for l in range(L):
        hist += soe_d[l] * y[l]
    X1, v1, z1, Fs1, Fc, Fg, Frub, P, code = advance(prm, h, Bh, w_ex[0], hist, st[0], st[1],
                                                     st[2], xi1, vi1, u)
    if code == OK:
        code = _check(prm, z1, v1, P)
    if code != OK:
        return code
    p = p + 1
    if p == K:
        p = 0
    old = zz[p]
    zz[p] = z1
    zz[p + K] = z1
    for l in range(L):
        y[l] = soe_r[l] * y[l] + old
    st[0] = X1
    st[1] = v1
    st[2] = Fs1
    st[3] = p
    st[4] += 1.0
    out[0] = X1
    out[1] = v1
    out[2] = z1
    out[3] = Fg
    out[4] = Frub
    out[5] = Fc
    out[6] = P
    return OK


@njit(cache=True, nogil=True, fastmath=_FM)
def step_mount(prm, h, Bh, st, zz, y, w_ex, soe_r, soe_d, xi1, vi1, u, out):
    """:func:`step` with the payload on a compliant mount.

    ``st`` = [X, v, Fn, p, n, q, vp, Fm]; ``out`` receives [X0, v0, z, F_gas, F_rubber,
    F_friction, P, q, vp]. Returns the status code.
    """
    K = w_ex.shape[0] - 1
    L = soe_r.shape[0]
    p = int(st[3])
    hist = 0.0
    for j in range(1, K + 1):
        hist += w_ex[j] * zz[p + K - j + 1]
    for l in range(L):
        hist += soe_d[l] * y[l]
    X1, v1, z1, Fs1, Fc, Fg, Frub, P, code, q1, vp1, Fm1 = advance_mount(
        prm, h, Bh, w_ex[0], hist, st[0], st[1], st[2], xi1, vi1, u, st[5], st[6], st[7])
    if code == OK:
        code = _check(prm, z1, v1, P)
    if code != OK:
        return code
    p = p + 1
    if p == K:
        p = 0
    old = zz[p]
    zz[p] = z1
    zz[p + K] = z1
    for l in range(L):
        y[l] = soe_r[l] * y[l] + old
    st[0] = X1
    st[1] = v1
    st[2] = Fs1
    st[3] = p
    st[4] += 1.0
    st[5] = q1
    st[6] = vp1
    st[7] = Fm1
    out[0] = X1
    out[1] = v1
    out[2] = z1
    out[3] = Fg
    out[4] = Frub
    out[5] = Fc
    out[6] = P
    out[7] = q1
    out[8] = vp1
    return OK
