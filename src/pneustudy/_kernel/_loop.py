"""The compiled loops: one run (resumable), a batch of sine runs, and the closed-loop step."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._layout import (FM, I_ALPHA, I_G, I_KC, I_M0, I_NB, N_STATE, OK, S_F, S_FC, S_FG, S_FM, S_FR, S_P, S_PTR, S_Q,
                      S_TAIL, S_V, S_VI, S_VP, S_VPREV, S_X, S_XI, S_Z)
from ._step import advance, advance_mount, check, smooth_force


@njit(cache=True, nogil=True, fastmath=FM, inline="always")
def _store(ts, i, mount, Xn, vn, zn, Fg, Frub, Fc, P, qn, vpn):
    """Sample ``i`` of the time series: X0, v0, z, F_gas, F_rubber, F_friction, P (and q, vp)."""
    ts[0, i] = Xn
    ts[1, i] = vn
    ts[2, i] = zn
    ts[3, i] = Fg
    ts[4, i] = Frub
    ts[5, i] = Fc
    ts[6, i] = P
    if mount:
        ts[7, i] = qn
        ts[8, i] = vpn


@njit(cache=True, nogil=True, fastmath=FM, inline="always")
def _sine_table(kind, nper, amp, omega):
    """One period of the sine source, ``nper`` whole steps (empty for a sampled source)."""
    if kind != 0:
        return np.empty(0), np.empty(0)
    tab_x = np.empty(nper)
    tab_v = np.empty(nper)
    for q in range(nper):
        ph = 2.0 * math.pi * q / nper
        tab_x[q] = amp * math.sin(ph)
        tab_v[q] = amp * omega * math.cos(ph)
    return tab_x, tab_v


@njit(cache=True, nogil=True, fastmath=FM, inline="always")
def _fresh_start(prm, kind, amp, omega, xi_s, vi_s, X0i, v0i, Bh, w0, K, zz, scal, state):
    """The state at step 0 of a run started at ``X0i, v0i`` (the payload on its static sag
    with a compliant mount): (status, Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, qn, vpn, Fmn)."""
    state[:] = 0.0
    if kind == 0:
        xi = 0.0
        vi = amp * omega
    else:
        xi = xi_s[0]
        vi = vi_s[0]
    zn = X0i - xi
    zz[0] = zn
    zz[K] = zn
    Fs, Fg, Frub, dS, P = smooth_force(prm, zn, v0i, vi, Bh, w0, 0.0)
    st = check(prm, zn, v0i, P)
    if st != OK:
        return st, X0i, v0i, zn, Fs, xi, vi, 0.0, Fg, Frub, P, 0.0, v0i, 0.0
    if prm[I_KC] > 0.0:
        qn = -prm[I_M0] * prm[I_G] / prm[I_KC]
        Fmn = prm[I_M0] * prm[I_G]
    else:
        qn = 0.0
        Fmn = 0.0
    scal[0] = abs(zn)
    scal[1] = P
    scal[2] = P
    return OK, X0i, v0i, zn, Fs, xi, vi, 0.0, Fg, Frub, P, qn, v0i, Fmn


@njit(cache=True, nogil=True, fastmath=FM, inline="always")
def _start(prm, i0, kind, amp, omega, xi_s, vi_s, X0i, v0i, Bh, w0, K, zz, scal, state):
    """The scalars at step ``i0``: a fresh start (``i0 = 0``) or those kept in ``state``; (status,
    Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, p, tail, qn, vpn, Fmn, vprev)."""
    if i0 == 0:
        st, Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, qn, vpn, Fmn = _fresh_start(
            prm, kind, amp, omega, xi_s, vi_s, X0i, v0i, Bh, w0, K, zz, scal, state)
        return st, Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, 0, 0.0, qn, vpn, Fmn, vn
    Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, p, tail, qn, vpn, Fmn, vprev = _resume(state)
    return OK, Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, p, tail, qn, vpn, Fmn, vprev


@njit(cache=True, nogil=True, fastmath=FM, inline="always")
def _resume(state):
    """The scalars of a run's saved ``state`` (layout ``S_*``): (Xn, vn, zn, Fn, xi, vi, Fc, Fg,
    Frub, P, p, tail, qn, vpn, Fmn, vprev)."""
    return (state[S_X], state[S_V], state[S_Z], state[S_F], state[S_XI], state[S_VI], state[S_FC], state[S_FG],
            state[S_FR], state[S_P], int(state[S_PTR]), state[S_TAIL], state[S_Q], state[S_VP], state[S_FM],
            state[S_VPREV])


@njit(cache=True, nogil=True, fastmath=FM, inline="always")
def _save(state, Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, p, tail, qn, vpn, Fmn, vprev):
    """Keep the scalars a later call of :func:`run` needs to continue (the inverse of :func:`_resume`)."""
    state[S_X] = Xn
    state[S_V] = vn
    state[S_Z] = zn
    state[S_F] = Fn
    state[S_XI] = xi
    state[S_VI] = vi
    state[S_FC] = Fc
    state[S_FG] = Fg
    state[S_FR] = Frub
    state[S_P] = P
    state[S_PTR] = p
    state[S_TAIL] = tail
    state[S_Q] = qn
    state[S_VP] = vpn
    state[S_FM] = Fmn
    state[S_VPREV] = vprev


@njit(cache=True, nogil=True, fastmath=FM, inline="always")
def _advance_checked(prm, mount, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, qn, vpn, Fmn, vpred):
    """One step of the rigid rig or of the payload on its mount, then the rig's guards:
    (X1, v1, z1, Fs1, Fc, Fg, Frub, P, status, q1, vp1, Fm1)."""
    if mount:
        X1, v1, z1, Fs1, Fc, Fg, Frub, P, st, q1, vp1, Fm1 = advance_mount(
            prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, qn, vpn, Fmn, vpred)
    else:
        X1, v1, z1, Fs1, Fc, Fg, Frub, P, st = advance(
            prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, 0.0, 0.0, vpred)
        q1 = 0.0
        vp1 = v1
        Fm1 = 0.0
    if st == OK:
        st = check(prm, z1, v1, P)
    return X1, v1, z1, Fs1, Fc, Fg, Frub, P, st, q1, vp1, Fm1


@njit(cache=True, nogil=True, fastmath=FM, inline="always")
def _push(zz, y, soe_r, soe_d, p, K, z1):
    """Put ``z1`` in the ring of the exact history; the value leaving it enters the exponential
    sums ``y``. Returns the ring's new position and the tail ``sum_l d_l y_l``."""
    p = p + 1
    if p == K:
        p = 0
    old = zz[p]
    zz[p] = z1
    zz[p + K] = z1
    tail = 0.0
    for l in range(soe_r.shape[0]):
        yl = soe_r[l] * y[l] + old
        y[l] = yl
        tail += soe_d[l] * yl
    return p, tail


@njit(cache=True, nogil=True, fastmath=FM)
def run(prm, h, i0, nsteps, kind, amp, omega, xi_s, vi_s, u_s, w_ex, soe_r, soe_d, X0i, v0i,
        nper, nblk, store, ts, acc, scal, state):
    """Integrate one run from step ``i0`` (0: a fresh start at ``X0i, v0i``) to ``nsteps``.

    kind 0: sine ``amp sin(omega t)``; kind 1: sampled ``xi_s, vi_s`` (length nsteps + 1).
    ``u_s``: actuator force per step (zero-order hold), length nsteps + 1 or 0.
    ``ts`` (7 or 9, nsteps + 1) receives X0, v0, z, F_gas, F_rubber, F_friction, P (and with
    a compliant mount q, vp) when ``store``. ``acc`` (6, nblk): per-block sum v0^2, sum vi^2,
    max |v0|, max |vi|, max |vp|, sum vp^2 over blocks of ``nper`` samples (the rigid run
    leaves rows 4-5 to the caller). ``scal``: max |z|, max P, min P. ``state``
    (:func:`state_size`) holds everything a later call with ``i0 = nsteps`` needs to
    continue; the sample at ``i0`` is recorded again (idempotent, and it enters the block
    sums once ``nblk`` has grown to include it). With a compliant mount (``prm[I_KC] > 0``)
    the payload starts at rest relative to the platform on its static sag
    ``q = -m0 g / kc``. Returns (status, step).
    """
    K = w_ex.shape[0] - 1
    L = soe_r.shape[0]
    mount = prm[I_KC] > 0.0
    w0 = w_ex[0]
    Bh = prm[I_NB] * h ** (-prm[I_ALPHA])
    wr = np.empty(K)
    for k in range(K):
        wr[k] = w_ex[K - k]
    zz = state[N_STATE:N_STATE + 2 * K]
    y = state[N_STATE + 2 * K:N_STATE + 2 * K + L]
    tab_x, tab_v = _sine_table(kind, nper, amp, omega)
    st, Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, p, tail, qn, vpn, Fmn, vprev = _start(
        prm, i0, kind, amp, omega, xi_s, vi_s, X0i, v0i, Bh, w0, K, zz, scal, state)
    if st != OK:
        return st, 0
    has_u = u_s.shape[0] > 0
    kb = i0 // nper  # block of sample i, and its position in the block / the sine period
    qb = i0 - kb * nper
    i = i0
    while True:
        # record sample i
        if store:
            _store(ts, i, mount, Xn, vn, zn, Fg, Frub, Fc, P, qn, vpn)
        if kb < nblk:
            acc[0, kb] += vn * vn
            acc[1, kb] += vi * vi
            if abs(vn) > acc[2, kb]:
                acc[2, kb] = abs(vn)
            if abs(vi) > acc[3, kb]:
                acc[3, kb] = abs(vi)
            if mount:
                if abs(vpn) > acc[4, kb]:
                    acc[4, kb] = abs(vpn)
                acc[5, kb] += vpn * vpn
        if abs(zn) > scal[0]:
            scal[0] = abs(zn)
        if P > scal[1]:
            scal[1] = P
        if P < scal[2]:
            scal[2] = P
        if i >= nsteps:
            break
        # history of z for step i -> i+1 (z_{i+1-j}, j = 1..K exact, tail by exponentials)
        hist = tail
        for k in range(K):
            hist += wr[k] * zz[p + 1 + k]
        qb += 1
        if qb == nper:
            qb = 0
            kb += 1
        if kind == 0:
            xi1 = tab_x[qb]
            vi1 = tab_v[qb]
        else:
            xi1 = xi_s[i + 1]
            vi1 = vi_s[i + 1]
        u = u_s[i] if has_u else 0.0
        vpred = 2.0 * vn - vprev
        if mount:
            X1, v1, z1, Fs1, Fc, Fg, Frub, P, st, q1, vp1, Fm1 = advance_mount(
                prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, qn, vpn, Fmn, vpred)
        else:
            X1, v1, z1, Fs1, Fc, Fg, Frub, P, st = advance(
                prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, 0.0, 0.0, vpred)
            q1 = 0.0
            vp1 = v1
            Fm1 = 0.0
        if st == OK:
            st = check(prm, z1, v1, P)
        if st != OK:
            return st, i + 1
        p, tail = _push(zz, y, soe_r, soe_d, p, K, z1)
        vprev = vn
        Xn, vn, zn, Fn, xi, vi = X1, v1, z1, Fs1, xi1, vi1
        qn, vpn, Fmn = q1, vp1, Fm1
        i += 1
    _save(state, Xn, vn, zn, Fn, xi, vi, Fc, Fg, Frub, P, p, tail, qn, vpn, Fmn, vprev)
    return OK, nsteps


#: The compliant-mount run is :func:`run` (it branches on ``prm[I_KC] > 0``).
run_mount = run


@njit(cache=True, nogil=True, fastmath=FM)
def run_batch(rows, prms, hs, i0s, nsteps, amps, omegas, w_ex, soe_r, soe_d, Ls, nper, nblk, acc,
              scal, status, states):
    """Run (or continue from ``i0s``) the ``rows`` of a batch of sine runs (no time series);
    fills acc, scal, status and the resumable ``states``.

    ``soe_r, soe_d`` are padded; row ``r`` uses its first ``Ls[r]`` exponentials. ``acc`` is
    (R, 6, nblk); the rigid runs leave rows 4-5 (max |vp|, sum vp^2) to the caller.
    """
    empty = np.zeros(0)
    ts = np.zeros((9, 0))
    for r in rows:
        L = Ls[r]
        st, step = run(prms[r], hs[r], i0s[r], nsteps[r], 0, amps[r], omegas[r], empty, empty, empty,
                       w_ex[r], soe_r[r, :L], soe_d[r, :L], 0.0, 0.0, nper[r], nblk[r], False, ts,
                       acc[r], scal[r], states[r])
        status[r, 0] = st
        status[r, 1] = step


@njit(cache=True, nogil=True, fastmath=FM)
def step(prm, h, Bh, st, zz, y, w_ex, soe_r, soe_d, xi1, vi1, u, out):
    """Closed-loop step: advance the packed state ``st`` = [X, v, Fn, p, n, q, vp, Fm, v_prev]
    by one step (``q, vp, Fm`` unused for a rigid mount).

    ``zz`` (2K) ring of z, ``y`` (L) exponential sums; ``out`` receives
    [X0, v0, z, F_gas, F_rubber, F_friction, P] and with a compliant mount also [q, vp].
    Returns the status code.
    """
    K = w_ex.shape[0] - 1
    L = soe_r.shape[0]
    p = int(st[3])
    hist = 0.0
    for j in range(1, K + 1):
        hist += w_ex[j] * zz[p + K - j + 1]
    for l in range(L):
        hist += soe_d[l] * y[l]
    mount = prm[I_KC] > 0.0
    X1, v1, z1, Fs1, Fc, Fg, Frub, P, code, q1, vp1, Fm1 = _advance_checked(
        prm, mount, h, Bh, w_ex[0], hist, st[0], st[1], st[2], xi1, vi1, u, st[5], st[6], st[7],
        2.0 * st[1] - st[8])
    if code != OK:
        return code
    p, _ = _push(zz, y, soe_r, soe_d, p, K, z1)
    st[8] = st[1]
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
    if mount:
        st[5] = q1
        st[6] = vp1
        st[7] = Fm1
        out[7] = q1
        out[8] = vp1
    return OK


#: The compliant-mount step is :func:`step` (it branches on ``prm[I_KC] > 0``).
step_mount = step
