"""Compiled stepping of the actuated plants on the simulator's own step (private).

The plant is the rig of :mod:`pneustudy.rig` (the one model) with an actuator add-on; one
call advances it over one control period by ``nsub`` steps of
:func:`pneustudy._kernel.step` (the compiled step of :func:`pneustudy.simulate.simulate`
and :class:`pneustudy.simulate.RigStepper`: trapezoidal mechanics, set-valued Coulomb
friction, the fractional history) with the command held (zero-order hold). Between two
steps the add-on's states advance:

* force actuator: ``ua`` follows the clipped command through the first-order current loop
  (exact exponential over the step), its change limited to ``rate_max h``; the step applies
  the mean of ``ua`` over the step as ``u``;
* valve: the spool flow ``md`` follows the clipped command (exact exponential), the flow
  delivered (:func:`pneustudy.laws.delivered_flow`) changes the chamber's reference pressure
  ``P_ref`` (the packed ``P_eq`` slot, see :class:`pneustudy.rig.Valve`) by
  ``h lambda R T mdot / V (V / V_eq)^lambda``, and the step's carried smooth force is
  updated for the new pressure.

Actuator state ``xa = [ua, md, P_ref]``; measurements ``meas = [a0, ap]`` (platform and
payload acceleration over the last step, m/s^2).
"""

from __future__ import annotations

import math

from numba import njit

from .. import laws
from .._kernel import I_AEF, I_KC, I_L2, I_LAM, I_N, I_PATM, I_PEQ, I_VCON, I_VEQ, I_VSL, OK, step

#: The actuator vector, slot by slot: a copy of :data:`pneustudy._packing.ACT_LAYOUT` (a test
#: checks it). Indices by name below.
ACT_LAYOUT = (
    'kind', 'force_f_max', 'force_rate_max', 'force_tau', 'valve_mdot_max', 'valve_tau',
    'valve_C_valve', 'valve_b_valve', 'valve_p_supply', 'valve_RT', 'valve_rho_anr'
)
A_KIND = ACT_LAYOUT.index("kind")
A_FMAX, A_RATE, A_TAUF = (ACT_LAYOUT.index(k) for k in ("force_f_max", "force_rate_max", "force_tau"))
A_MMAX, A_TAUV, A_CV, A_BV, A_PS, A_RT, A_RHO = (ACT_LAYOUT.index(k) for k in (
    "valve_mdot_max", "valve_tau", "valve_C_valve", "valve_b_valve", "valve_p_supply", "valve_RT",
    "valve_rho_anr"))

_delivered = laws.delivered_flow  # made jitable by pneustudy._kernel


@njit(cache=True, nogil=True)
def advance(prm, act, st, zz, y, w_ex, soe_r, soe_d, Bh, h, xa, cmd, xi_s, vi_s, i0, nsub, out, meas):
    """Advance the plant over ``nsub`` steps of ``h`` with the command ``cmd`` held.

    ``xi_s[i0 + j + 1], vi_s[i0 + j + 1]`` is the bogie at the end of step ``j``. ``prm`` is
    the packed rig (its ``P_eq`` slot is the valve's moving reference pressure), ``act`` the
    packed add-on, ``st, zz, y, out`` the step state of :func:`pneustudy._kernel.step`
    (as :class:`pneustudy.simulate.RigStepper` holds it), ``xa`` the add-on state. Returns
    ``(status, step)``: 0 or the kernel's status code, and the failing step.
    """
    kind = act[A_KIND]
    mount = prm[I_KC] > 0.0
    for j in range(nsub):
        u = 0.0
        if kind == 1.0:
            c = min(max(cmd, -act[A_FMAX]), act[A_FMAX])
            ua0 = xa[0]
            ua1 = c + (ua0 - c) * math.exp(-h / act[A_TAUF])
            dmax = act[A_RATE] * h
            if ua1 - ua0 > dmax:
                ua1 = ua0 + dmax
            elif ua0 - ua1 > dmax:
                ua1 = ua0 - dmax
            xa[0] = ua1
            u = 0.5 * (ua0 + ua1)
        elif kind == 2.0:
            c = min(max(cmd, -act[A_MMAX]), act[A_MMAX])
            md0 = xa[1]
            md1 = c + (md0 - c) * math.exp(-h / act[A_TAUV])
            xa[1] = md1
            z = out[2]
            V = prm[I_VCON] + prm[I_VSL] * (prm[I_L2] + z)
            P = out[6]
            mdel = _delivered(0.5 * (md0 + md1), P, act[A_PS], prm[I_PATM], act[A_CV], act[A_RHO], act[A_BV])
            lam = prm[I_LAM]
            dref = h * lam * act[A_RT] * mdel / V * (V / prm[I_VEQ]) ** lam
            Pref = prm[I_PEQ] + dref
            prm[I_PEQ] = Pref
            xa[2] = Pref
            P1 = laws.polytropic_pressure(Pref, prm[I_VEQ], V, lam)
            # the step carries the smooth force of its last state: update its gas part
            st[2] += prm[I_N] * prm[I_AEF] * (P1 - P)
            out[6] = P1
        v_prev = st[1]
        vp_prev = out[8] if mount else v_prev
        code = step(prm, h, Bh, st, zz, y, w_ex, soe_r, soe_d, xi_s[i0 + j + 1], vi_s[i0 + j + 1], u, out)
        if code != OK:
            return code, j
        meas[0] = (out[1] - v_prev) / h
        meas[1] = ((out[8] if mount else out[1]) - vp_prev) / h
    return OK, nsub
