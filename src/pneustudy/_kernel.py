"""Compiled (numba) time-stepping kernels of :mod:`pneustudy.simulate`; private.

Everything here works on packed float arrays so that one call covers one run or one step with
little dispatch overhead. The numerical method is documented in :mod:`pneustudy.simulate`;
the reference implementation that this kernel must reproduce is :mod:`pneustudy._reference`.

One loop serves the rigid rig and the payload on a compliant mount (``prm[I_KC] > 0``): the
mount enters the platform's implicit step as an affine impulse ``c1 - dm v`` (zero for a
rigid mount), so the two cannot drift apart. :func:`run_mount` and :func:`step_mount` are
the same functions under their older names.

The implicit step (:func:`advance`) evaluates the spring forces (one polytropic power and one
logarithm) once per step, at an extrapolated velocity, and takes one Newton correction; it
falls back to the safeguarded Newton iteration of :func:`_advance_iter` (the first solver of this
kernel, unchanged) whenever the a-priori bound of the linearisation error, from the
curvature of the spring force, is not below :data:`PREDICT_TOL`, whenever a stick/slip
decision is within that bound of its threshold, at the rubber's activation kink, and always
for the tanh friction model.

A run can be continued: :func:`run` keeps its whole state (the ring of exact history terms,
the exponential sums, the last step's forces) in ``state`` and resumes from step ``i0``,
which is how :func:`pneustudy.simulate.sweep` extends a run that has not settled without
simulating its first periods again.

``@njit(cache=True, nogil=True, fastmath=_FM)``: compiled once per machine (a few seconds),
loaded from the cache afterwards; the GIL is released so that threads run runs in parallel.
"""

from __future__ import annotations

import math
import os

import numpy as np
from numba import njit
from numba.extending import register_jitable

from . import laws


def _install_cache_stamp() -> None:
    """Make numba's on-disk cache of the kernels depend on all the files they compile.

    numba stamps a cached function with its own source file only; the kernels also compile
    :mod:`pneustudy.laws` and call each other across files (:mod:`pneustudy.active._kernel`
    calls :func:`step`), so an edit of one of those files would leave a stale cache. The
    locators below (numba's own, first in its list, for these files only) stamp the cache with
    all of them.
    """
    from numba.core import caching

    here = os.path.dirname(os.path.abspath(__file__))
    deps = tuple(os.path.join(here, *f) for f in (("laws.py",), ("_kernel.py",), ("active", "_kernel.py")))
    ours = {os.path.realpath(f) for f in deps}
    if any(getattr(c, "_pneustudy", False) for c in caching.CacheImpl._locator_classes):
        return

    def make(base):
        class Locator(base):
            _pneustudy = True

            @classmethod
            def from_function(cls, py_func, py_file):
                if os.path.realpath(py_file) not in ours:
                    return None
                return super().from_function(py_func, py_file)

            def get_source_stamp(self):
                extra = tuple((os.stat(f).st_mtime, os.stat(f).st_size) for f in deps if os.path.exists(f))
                return (super().get_source_stamp(), extra)

        Locator.__name__ = f"Pneustudy{base.__name__}"
        return Locator

    caching.CacheImpl._locator_classes[:0] = [make(caching.InTreeCacheLocator),
                                              make(caching.UserWideCacheLocator)]


_install_cache_stamp()

#: The packed parameter vector, slot by slot: a copy of :data:`pneustudy._packing.RIG_LAYOUT`
#: (generated from the fields of :class:`pneustudy.rig.RigModel`; a test checks the copy, which
#: is kept here so that numba's on-disk cache sees a change of layout). Indices by name below.
LAYOUT = (
    'm_total', 'm0', 'n', 'L2', 'A_ef', 'V_con', 'V_slope', 'P_eq', 'V_eq', 'lam', 'p_atm',
    'C_rub', 'c2_rub', 'h0', 'b', 'alpha', 'k_support', 'c_inlet', 'F_fric', 'F_pre', 'g',
    'H_min', 'H_max', 'v_smooth', 'k_mount', 'c_mount', 'm_platform', 'm_plat', 'nb',
    'relative_friction', 'tanh_friction'
)
I_M = LAYOUT.index("m_plat")  # the mass of the platform's equation
I_N, I_L2, I_VCON, I_VSL = (LAYOUT.index(k) for k in ("n", "L2", "V_con", "V_slope"))
I_PEQ, I_VEQ, I_LAM, I_PATM, I_AEF = (LAYOUT.index(k) for k in ("P_eq", "V_eq", "lam", "p_atm", "A_ef"))
I_CR, I_C2, I_H0, I_NB, I_ALPHA = (LAYOUT.index(k) for k in ("C_rub", "c2_rub", "h0", "nb", "alpha"))
I_KS, I_CIN, I_FF, I_FPRE, I_G = (LAYOUT.index(k) for k in ("k_support", "c_inlet", "F_fric", "F_pre", "g"))
I_HMIN, I_HMAX, I_VS = (LAYOUT.index(k) for k in ("H_min", "H_max", "v_smooth"))
I_FON, I_FMOD = LAYOUT.index("relative_friction"), LAYOUT.index("tanh_friction")
# compliant mount: payload mass, mount stiffness and viscous coefficient (k_mount = 0: rigid)
I_M0, I_KC, I_CC = (LAYOUT.index(k) for k in ("m0", "k_mount", "c_mount"))
N_PRM = len(LAYOUT)

# layout of the resumable run state (see run): scalars, then the ring zz (2K), then y (L)
S_X, S_V, S_Z, S_F, S_XI, S_VI, S_FC, S_FG, S_FR, S_P, S_PTR, S_TAIL, S_Q, S_VP, S_FM, S_VPREV = range(16)
N_STATE = 16

#: Newton step tolerance of the iteration, relative to |v| + 1 mm/s.
NEWTON_TOL = 1e-6
#: The one-correction step is accepted when its error bound is below this, relative to
#: |v| + 1 mm/s (a thousandth of the iteration's tolerance).
PREDICT_TOL = 1e-9

# status codes
OK, STOP_LOW, STOP_HIGH, BAD_VOLUME, NONFINITE, NO_CONVERGENCE = 0, 1, 2, 3, 4, 5

#: fast-math flags: reassociation and contraction only (vectorised sums), NaN/inf kept.
_FM = {"reassoc", "contract"}

# the force laws of pneustudy.laws become callable from compiled code (they stay plain
# Python for numpy and casadi callers): the same source for rig.forces, the casadi models and
# these kernels
for _law in laws.__all__:
    register_jitable(getattr(laws, _law))
_pressure = laws.polytropic_pressure
_gas_force = laws.gas_force
_gas_force_dz = laws.gas_force_dz
_rubber_force = laws.rubber_elastic_force
_rubber_dz = laws.rubber_elastic_dz
_rubber_curvature = laws.rubber_curvature_bound
_friction_smooth = laws.friction_smooth
_friction_smooth_dv = laws.friction_smooth_dv


def state_size(K: int, L: int) -> int:
    """Length of the ``state`` vector of :func:`run` for ``K`` exact terms and ``L`` exponentials.

    Parameters
    ----------
    K : int
        Exact history terms.
    L : int
        Exponentials of the tail.

    Returns
    -------
    int
    """
    return N_STATE + 2 * int(K) + int(L)


@njit(cache=True, nogil=True, fastmath=_FM)
def _spring(prm, z):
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
    P = _pressure(prm[I_PEQ], prm[I_VEQ], V, lam)
    Fg = _gas_force(P, prm[I_PATM], A)
    dFg = _gas_force_dz(P, V, lam, vs, A)
    S2 = -(lam + 1.0) * vs / V * dFg
    C = prm[I_CR]
    c2 = prm[I_C2]
    h0 = prm[I_H0]
    Fr = _rubber_force(H, C, c2, h0)
    dFr = _rubber_dz(H, C, c2, h0)
    S2 += _rubber_curvature(H, C, c2, h0)
    dP = -lam * P * vs / V
    return n * Fg, n * Fr, n * dFg, n * dFr, n * S2, P, dP


@njit(cache=True, nogil=True, fastmath=_FM)
def _smooth_force(prm, z, v, vi1, Bh, w0, hist):
    Fg, Fr, dFg, dFr, S2, P, dP = _spring(prm, z)
    Fv = Bh * (w0 * z + hist)
    Fs = (Fg + Fr - Fv - prm[I_KS] * z - prm[I_CIN] * (v - vi1) + prm[I_FPRE]
          - prm[I_M] * prm[I_G])
    return Fs, Fg, Fr - Fv, dFg + dFr, P


@njit(cache=True, nogil=True, fastmath=_FM)
def _advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm):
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
        dFc = 0.0
        if tanh_model and Ff > 0.0:
            Fc = _friction_smooth(Ff, v - vref, prm[I_VS])
            dFc = _friction_smooth_dv(Ff, v - vref, prm[I_VS])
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


@njit(cache=True, nogil=True, fastmath=_FM)
def advance(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm, vpred):
    """One step of the trapezoidal (Moreau-Jean theta = 1/2) scheme with implicit friction.

    Solves ``G(v) = m (v - vn) - h/2 (Fn + Fs(v)) - h u - (c1 - dm v) = h Fc`` for the new
    velocity: one evaluation of the spring forces at the predictor ``vpred`` and one Newton
    correction, the smooth force updated to first order; exact to within ``PREDICT_TOL``
    by the curvature bound, else :func:`_advance_iter`. Returns (X1, v1, z1, Fs1, Fc, Fg,
    Frub, P, status).
    """
    Ff = prm[I_FF]
    tanh_model = prm[I_FMOD] > 0.5
    if tanh_model and Ff > 0.0:
        return _advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
    m = prm[I_M]
    vref = vi1 if prm[I_FON] > 0.5 else 0.0
    hh = 0.5 * h
    w0B = Bh * w0
    kstat = prm[I_KS] + w0B
    cin = prm[I_CIN]
    base = Xn + hh * vn - xi1
    vp = vpred
    z = base + hh * vp
    Fg, Fr, dFg, dFr, S2, P, dP = _spring(prm, z)
    if not math.isfinite(Fg):
        return _advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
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
                return _advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
            z1 = base + hh * vref
            dz = hh * dr
            return (z1 + xi1, vref, z1, Fs + slope * dr, Gref / h, Fg + dFg * dz,
                    Fr + dFr * dz - Fv - w0B * dz, P + dP * dz, OK)
        if abs(Gref) - E <= lim:  # too close to the threshold to decide on the linear model
            return _advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
        target = lim if Gref > 0 else -lim
    dv = -(G - target) / dG
    v = vp + dv
    if cq * dv * dv > PREDICT_TOL * (abs(v) + 1e-3):
        return _advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
    dz = hh * dv
    z1 = z + dz
    h0 = prm[I_H0]
    if (prm[I_L2] + z1 > h0) != (prm[I_L2] + z > h0):  # across the rubber's activation kink
        return _advance_iter(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, c1, dm)
    return (z1 + xi1, v, z1, Fs + slope * dv, target / h, Fg + dFg * dz,
            Fr + dFr * dz - Fv - w0B * dz, P + dP * dz, OK)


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
def advance_mount(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u, qn, vpn, Fmn, vpred):
    """One step of the rig with the payload on a compliant mount (same scheme as :func:`advance`).

    Returns (X1, v1, z1, Fs1, Fc, Fg, Frub, P, status, q1, vp1, Fm1).
    """
    c1, dm, A0, Cm, Mr, R0, rn = _mount_pre(prm, h, vn, qn, vpn, Fmn)
    X1, v1, z1, Fs1, Fc, Fg, Frub, P, st = advance(prm, h, Bh, w0, hist, Xn, vn, Fn, xi1, vi1, u,
                                                   c1, dm, vpred)
    r1 = (R0 - prm[I_M0] * v1) / Mr
    q1 = qn + 0.5 * h * (rn + r1)
    if st == OK and not (math.isfinite(q1) and math.isfinite(r1)):
        st = NONFINITE
    return X1, v1, z1, Fs1, Fc, Fg, Frub, P, st, q1, v1 + r1, A0 - Cm * r1


@njit(cache=True, nogil=True, fastmath=_FM)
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
    if kind == 0:
        # exact whole steps per period: tabulate one period of the sine
        tab_x = np.empty(nper)
        tab_v = np.empty(nper)
        for q in range(nper):
            ph = 2.0 * math.pi * q / nper
            tab_x[q] = amp * math.sin(ph)
            tab_v[q] = amp * omega * math.cos(ph)
    else:
        tab_x = np.empty(0)
        tab_v = np.empty(0)
    if i0 == 0:
        state[:] = 0.0
        if kind == 0:
            xi = 0.0
            vi = amp * omega
        else:
            xi = xi_s[0]
            vi = vi_s[0]
        Xn = X0i
        vn = v0i
        zn = Xn - xi
        zz[0] = zn
        zz[K] = zn
        Fs, Fg, Frub, dS, P = _smooth_force(prm, zn, vn, vi, Bh, w0, 0.0)
        Fn = Fs
        st = _check(prm, zn, vn, P)
        if st != OK:
            return st, 0
        p = 0
        tail = 0.0
        Fc = 0.0
        vprev = vn
        if mount:
            qn = -prm[I_M0] * prm[I_G] / prm[I_KC]
            vpn = vn
            Fmn = prm[I_M0] * prm[I_G]
        else:
            qn = 0.0
            vpn = vn
            Fmn = 0.0
        scal[0] = abs(zn)
        scal[1] = P
        scal[2] = P
    else:
        Xn = state[S_X]
        vn = state[S_V]
        zn = state[S_Z]
        Fn = state[S_F]
        xi = state[S_XI]
        vi = state[S_VI]
        Fc = state[S_FC]
        Fg = state[S_FG]
        Frub = state[S_FR]
        P = state[S_P]
        p = int(state[S_PTR])
        tail = state[S_TAIL]
        qn = state[S_Q]
        vpn = state[S_VP]
        Fmn = state[S_FM]
        vprev = state[S_VPREV]
    has_u = u_s.shape[0] > 0
    kb = i0 // nper  # block of sample i, and its position in the block / the sine period
    qb = i0 - kb * nper
    st = OK
    i = i0
    while True:
        # record sample i
        if store:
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
            yl = soe_r[l] * y[l] + old
            y[l] = yl
            tail += soe_d[l] * yl
        vprev = vn
        Xn, vn, zn, Fn, xi, vi = X1, v1, z1, Fs1, xi1, vi1
        qn, vpn, Fmn = q1, vp1, Fm1
        i += 1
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
    return OK, nsteps


#: The compliant-mount run is :func:`run` (it branches on ``prm[I_KC] > 0``).
run_mount = run


@njit(cache=True, nogil=True, fastmath=_FM)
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


@njit(cache=True, nogil=True, fastmath=_FM)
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
    vpred = 2.0 * st[1] - st[8]
    mount = prm[I_KC] > 0.0
    if mount:
        X1, v1, z1, Fs1, Fc, Fg, Frub, P, code, q1, vp1, Fm1 = advance_mount(
            prm, h, Bh, w_ex[0], hist, st[0], st[1], st[2], xi1, vi1, u, st[5], st[6], st[7], vpred)
    else:
        X1, v1, z1, Fs1, Fc, Fg, Frub, P, code = advance(prm, h, Bh, w_ex[0], hist, st[0], st[1],
                                                         st[2], xi1, vi1, u, 0.0, 0.0, vpred)
        q1 = 0.0
        vp1 = v1
        Fm1 = 0.0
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
