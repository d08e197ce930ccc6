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
N_PRM = 25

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
def run_batch(prms, hs, nsteps, amps, omegas, w_ex, soe_r, soe_d, nper, nblk, acc, scal, status):
    """Run every row of a batch of sine runs (no time series); fills acc, scal, status."""
    empty = np.zeros(0)
    ts = np.zeros((7, 0))
    for r in range(prms.shape[0]):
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
