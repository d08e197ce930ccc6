"""Plain reference integrator of the rig: numpy, one run at a time, full-memory history.

The same time-stepping scheme as the compiled kernel of :mod:`pneustudy.simulate` (the
trapezoidal / Moreau-Jean theta = 1/2 scheme with implicit set-valued friction and the
second-order weighted shifted Grunwald-Letnikov weights, see there), but the fractional
history ``sum_{j=1}^{n+1} w_j z_{n+1-j}`` is one full-length vector dot product per step:
O(N) work per step, O(N^2) per run, no approximation. It exists to check the fast kernel
and to time it against (``benchmarks/bench_simulate.py``); it is deliberately simple.

With a compliant mount (``model.has_mount``) the payload's linear trapezoidal step is
eliminated as in the kernel (:mod:`pneustudy.simulate`, "Compliant mount"): the mount's
impulse on the platform is affine in the platform's new velocity and enters the same
scalar solve.
"""

from __future__ import annotations

import math

import numpy as np

from . import laws
from .rig import RigModel, spring_force_scalar

# status codes (same as the kernel)
OK, STOP_LOW, STOP_HIGH, BAD_VOLUME, NONFINITE, NO_CONVERGENCE = 0, 1, 2, 3, 4, 5
NEWTON_TOL = 1e-6


def run_reference(model: RigModel, h: float, nsteps: int, w: np.ndarray, xi: np.ndarray,
                  vi: np.ndarray, u: np.ndarray | None = None, X0: float = 0.0,
                  v0: float = 0.0) -> tuple[np.ndarray, int, int]:
    """Integrate ``nsteps`` steps of size ``h`` with the full weight vector ``w`` (len >= nsteps + 1).

    ``xi, vi`` are the bogie displacement and velocity at the ``nsteps + 1`` sample times,
    ``u`` the actuator force per step (zero-order hold). Returns ``(ts, status, step)`` with
    ``ts`` of shape (7, nsteps + 1): X0, v0, z, F_gas, F_rubber, F_friction, P; with a
    compliant mount (9, nsteps + 1), also the mount deflection q and the payload velocity vp.
    """
    args = model._spring_args()
    m, Ff = model.m_plat, model.F_fric
    mount = model.has_mount
    m0, kc, cc = model.m0, model.k_mount, model.c_mount
    Bh = model.n * model.b * h ** (-model.alpha)
    w0 = float(w[0])
    relative = model.friction_on == "relative"
    tanh_model = model.friction_model == "tanh"
    const = model.F_pre - m * model.g
    ts = np.zeros((9 if mount else 7, nsteps + 1))
    z = np.zeros(nsteps + 1)

    def smooth(zv: float, v: float, vi1: float, hist: float):
        Fg, Fr, dS, P = spring_force_scalar(zv, *args)
        Fv = Bh * (w0 * zv + hist)
        Fs = Fg + Fr - Fv - model.k_support * zv - model.c_inlet * (v - vi1) + const
        return Fs, Fg, Fr - Fv, dS, P

    def check(zv: float, v: float, P: float) -> int:
        if not (math.isfinite(zv) and math.isfinite(v)):
            return NONFINITE
        if not math.isfinite(P):
            return BAD_VOLUME
        H = model.L2 + zv
        if H <= model.H_min:
            return STOP_LOW
        if H >= model.H_max:
            return STOP_HIGH
        return OK

    Xn, vn = X0, v0
    z[0] = Xn - xi[0]
    Fn, Fg, Frub, _, P = smooth(z[0], vn, vi[0], 0.0)
    st = check(z[0], vn, P)
    if st != OK:
        return ts, st, 0
    hh = 0.5 * h
    qn, vpn, Fmn = (-m0 * model.g / kc, vn, m0 * model.g) if mount else (0.0, vn, 0.0)
    ts[:7, 0] = (Xn, vn, z[0], Fg, Frub, 0.0, P)
    if mount:
        ts[7:, 0] = (qn, vpn)
    kstat = model.k_support + Bh * w0

    def store(k: int, row: tuple, v1: float) -> None:
        """Finish the payload's step from the platform's new velocity and record sample k."""
        nonlocal qn, vpn, Fmn
        ts[:7, k] = row
        if mount:
            r1 = (R0 - m0 * v1) / Mr
            qn, vpn, Fmn = qn + hh * (rn + r1), v1 + r1, A0 - Cm * r1
            ts[7:, k] = (qn, vpn)

    for n in range(nsteps):
        hist = float(np.dot(w[1:n + 2], z[n::-1]))
        xi1, vi1 = float(xi[n + 1]), float(vi[n + 1])
        un = 0.0 if u is None else float(u[n])
        vref = vi1 if relative else 0.0
        base = Xn + hh * vn - xi1
        c1 = dm = 0.0
        if mount:  # payload: m0 (vp1 - vpn) = h/2 (Fm_n + Fm_1) - h m0 g, Fm = -kc q - cc (vp - v)
            rn = vpn - vn
            A0 = -kc * (qn + hh * rn)
            Cm = kc * hh + cc
            Mr = m0 + hh * Cm
            R0 = hh * (Fmn + A0) - h * m0 * model.g + m0 * vpn
            c1 = hh * (-Fmn - A0 + Cm * R0 / Mr)
            dm = hh * Cm * m0 / Mr

        def G(v: float):
            zv = base + hh * v
            Fs, Fg, Frub, dS, P = smooth(zv, v, vi1, hist)
            g = m * (v - vn) - hh * (Fn + Fs) - h * un - c1 + dm * v
            dg = m + dm + hh * (hh * (kstat - dS) + model.c_inlet)
            return g, dg, Fs, Fg, Frub, P, dS

        st, v, Fs, Fg, Frub, Fc, P = _solve(G, vref, vn, h, Ff, tanh_model, model.v_smooth, kstat,
                                            model.c_inlet)
        if st != OK:
            return ts, st, n + 1
        zv = base + hh * v
        st = check(zv, v, P)
        if st != OK:
            return ts, st, n + 1
        Xn, vn, Fn = zv + xi1, v, Fs
        z[n + 1] = zv
        store(n + 1, (Xn, vn, zv, Fg, Frub, Fc, P), v)
        if mount and not (math.isfinite(qn) and math.isfinite(vpn)):
            return ts, NONFINITE, n + 1
    return ts, OK, nsteps


def _solve(G, vref: float, vn: float, h: float, Ff: float, tanh_model: bool, v_smooth: float, kstat: float,
           c_inlet: float):
    """The platform's new velocity: the stick test of the set-valued friction, else the
    safeguarded Newton iteration on ``G(v) = h Fc`` (``G`` returns the residual, its slope and
    the smooth forces at ``v``; ``h/2 (dS - kstat) - c_inlet`` is the smooth force's slope in
    ``v``). Returns (status, v, Fs, Fg, Frub, Fc, P)."""
    hh = 0.5 * h
    g, dg, Fs, Fg, Frub, P, dS = G(vref)
    if not math.isfinite(Fs):
        return BAD_VOLUME, vref, Fs, Fg, Frub, 0.0, P
    target = 0.0
    if Ff > 0 and not tanh_model:
        if abs(g) <= h * Ff:  # stick
            return OK, vref, Fs, Fg, Frub, g / h, P
        target = h * Ff if g > 0 else -h * Ff
    v = vn if (tanh_model and Ff > 0) else vref - (g - target) / dg
    lo, hi = -math.inf, math.inf
    for _ in range(60):
        g, dg, Fs, Fg, Frub, P, dS = G(v)
        if not math.isfinite(Fs):
            return BAD_VOLUME, v, Fs, Fg, Frub, 0.0, P
        phi = g - target
        Fc = target / h
        dFc = 0.0
        if tanh_model and Ff > 0:
            Fc = laws.friction_smooth(Ff, v - vref, v_smooth)
            dFc = laws.friction_smooth_dv(Ff, v - vref, v_smooth)
            phi -= h * Fc
            dg -= h * dFc
        dv = -phi / dg
        if abs(dv) <= NEWTON_TOL * (abs(v) + 1e-3):
            # last Newton step, smooth force updated to first order in it
            return OK, v + dv, Fs + (hh * (dS - kstat) - c_inlet) * dv, Fg, Frub, Fc + dFc * dv, P
        if phi > 0:
            hi = min(hi, v)
        else:
            lo = max(lo, v)
        vnew = v + dv
        if (vnew <= lo or vnew >= hi) and math.isfinite(lo) and math.isfinite(hi):
            vnew = 0.5 * (lo + hi)
        v = vnew
    return NO_CONVERGENCE, v, Fs, Fg, Frub, 0.0, P
