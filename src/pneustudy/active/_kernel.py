"""Compiled (numba) integrator of the actuated plants (private).

One call advances a :class:`~pneustudy.active.Plant` over one control period by ``nsub``
classical RK4 sub-steps with the actuator command held (zero-order hold). State layout::

    x = [z, v0, P, md, ua, q, vp, xf_0 .. xf_{nf-1}]

``z = X0 - Xi`` (m), ``v0`` absolute platform velocity (m/s), ``P`` chamber pressure (Pa abs),
``md`` valve flow state (kg/s), ``ua`` actuator force (N), ``q`` mount deflection from its
static sag (m) and ``vp`` payload velocity (m/s) (both stay 0 with a rigid mount), ``xf``
Oustaloup states of ``D^(a-1)`` acting on ``z'`` (``alpha >= 1``) or of ``D^a`` acting on
``z`` (``alpha < 1``). The bogie velocity is supplied at every half sub-step.
Packed parameters: see ``Plant.kernel_params``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

(I_M, I_N, I_L2, I_AEF, I_VCON, I_VSL, I_PEQ, I_VEQ, I_LAM, I_PATM, I_CR, I_C2, I_H0, I_B, I_KS,
 I_FF, I_FPRE, I_G, I_VS, I_FMAX, I_RATE, I_TAUF, I_MMAX, I_TAUV, I_CV, I_BV, I_PS, I_RT, I_RHO,
 I_VALVE, I_MTOT, I_MPAY, I_KC, I_CC, I_FZ) = range(35)

NX0 = 7


@njit(cache=True, nogil=True)
def _psi(r, b):
    if r <= 0.0:
        r = 0.0
    if r >= 1.0:
        return 0.0
    x = (r - b) / (1.0 - b)
    if x <= 0.0:
        return 1.0
    return math.sqrt(1.0 - x * x)


@njit(cache=True, nogil=True)
def delivered_flow(prm, P, md):
    """Valve flow actually delivered: the spool flow limited by the ISO 6358 capacity."""
    k = prm[I_CV] * prm[I_RHO]
    if md >= 0.0:
        q = k * prm[I_PS] * _psi(P / prm[I_PS], prm[I_BV]) if P < prm[I_PS] else 0.0
        return md if md < q else q
    q = k * P * _psi(prm[I_PATM] / P, prm[I_BV]) if P > prm[I_PATM] else 0.0
    return md if -md < q else -q


@njit(cache=True, nogil=True)
def deriv(x, dx, prm, Af, Bf, Cf, Df, cmd, vi):
    """State derivative; returns the platform acceleration (m/s^2)."""
    z = x[0]
    v0 = x[1]
    P = x[2]
    md = x[3]
    ua = x[4]
    zd = v0 - vi
    e = z if prm[I_FZ] > 0.5 else zd
    H = prm[I_L2] + z
    V = prm[I_VCON] + prm[I_VSL] * H
    nf = Cf.shape[0]
    y = Df * e
    for i in range(nf):
        s = Bf[i] * e
        for j in range(i + 1):
            s += Af[i, j] * x[NX0 + j]
        dx[NX0 + i] = s
        y += Cf[i] * x[NX0 + i]
    h0 = prm[I_H0]
    if H > h0:
        Fr = -0.5 * prm[I_CR] * math.log((H * H + prm[I_C2]) / (h0 * h0 + prm[I_C2]))
    else:
        Fr = 0.0
    Fg = (P - prm[I_PATM]) * prm[I_AEF]
    Ff = -prm[I_FF] * math.tanh(v0 / prm[I_VS])
    n = prm[I_N]
    Fm = 0.0
    if prm[I_KC] > 0.0:
        Fm = prm[I_KC] * x[5] + prm[I_CC] * (x[6] - v0)
        dx[5] = x[6] - v0
        dx[6] = -Fm / prm[I_MPAY]
    else:
        dx[5] = 0.0
        dx[6] = 0.0
    F = (n * (Fg + Fr) - n * prm[I_B] * y - prm[I_KS] * z + prm[I_FPRE] - prm[I_MTOT] * prm[I_G]
         + Ff + ua + Fm)
    acc = F / prm[I_M]
    dx[0] = zd
    dx[1] = acc
    if prm[I_VALVE] > 0.5:
        mdel = delivered_flow(prm, P, md)
        dx[2] = prm[I_LAM] / V * (prm[I_RT] * mdel - P * prm[I_VSL] * zd)
        c = cmd
        if c > prm[I_MMAX]:
            c = prm[I_MMAX]
        elif c < -prm[I_MMAX]:
            c = -prm[I_MMAX]
        dx[3] = (c - md) / prm[I_TAUV]
        dx[4] = 0.0
    else:
        dx[2] = -prm[I_LAM] / V * P * prm[I_VSL] * zd
        dx[3] = 0.0
        c = cmd
        if c > prm[I_FMAX]:
            c = prm[I_FMAX]
        elif c < -prm[I_FMAX]:
            c = -prm[I_FMAX]
        r = (c - ua) / prm[I_TAUF]
        if r > prm[I_RATE]:
            r = prm[I_RATE]
        elif r < -prm[I_RATE]:
            r = -prm[I_RATE]
        dx[4] = r
    return acc


@njit(cache=True, nogil=True)
def advance(x, prm, Af, Bf, Cf, Df, cmd, vi_half, i0, nsub, dt):
    """Advance ``x`` in place over ``nsub`` RK4 steps of ``dt``; return the final acceleration.

    ``vi_half[i0 + 2 j + {0, 1, 2}]`` is the bogie velocity at the start, middle and end of
    sub-step ``j``.
    """
    n = x.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    xt = np.empty(n)
    for j in range(nsub):
        ib = i0 + 2 * j
        deriv(x, k1, prm, Af, Bf, Cf, Df, cmd, vi_half[ib])
        for i in range(n):
            xt[i] = x[i] + 0.5 * dt * k1[i]
        deriv(xt, k2, prm, Af, Bf, Cf, Df, cmd, vi_half[ib + 1])
        for i in range(n):
            xt[i] = x[i] + 0.5 * dt * k2[i]
        deriv(xt, k3, prm, Af, Bf, Cf, Df, cmd, vi_half[ib + 1])
        for i in range(n):
            xt[i] = x[i] + dt * k3[i]
        deriv(xt, k4, prm, Af, Bf, Cf, Df, cmd, vi_half[ib + 2])
        for i in range(n):
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return deriv(x, k1, prm, Af, Bf, Cf, Df, cmd, vi_half[i0 + 2 * nsub])
