"""The bogie feed-forward ('ff'): the issue's targets on the realistic loop, and its parts."""

from __future__ import annotations

import math

import numpy as np
import pytest

#: ff on a well-cancelled plant (two_mass_phys, member mount) sticks and slips on the bearing's
#: friction at 1-3 Hz: its per-period T swings between 0 and 2.6 %, and the closed loop's steady-state
#: test (pneustudy._grid.steady_window, grouped) needs 80-160 periods to know T to 5 % or 0.1 point;
#: these tests run such points (minutes each).
SLOW_S = 1800
#: Factor within which ff's T follows the linear estimate (1 - W) T_passive where the actuator
#: cannot supply the whole cancelling force (W < 1, BogieFeedforward.cancelled_share).
SHARE_FACTOR = 1.5

from pneustudy.rig import RigError

from pneustudy import active
from pneustudy.studies.active import CONTROL_SET   # the default set (params.DEFAULT_SET)
from pneustudy.active._controllers import BogieFeedforward

FREQS = [1.0, 3.0, 7.0, 10.0, 20.0, 40.0, 100.0]
#: The set of the family member ``mount``, on which the pressure hold's need was shown (the light
#: platform is driven past the stroke without it); the other tests run on the default set.
MOUNT = active.family_sets("experiment")[0]["mount"]


@pytest.fixture(scope="module")
def force_tables():
    p = active.force_plant(params=CONTROL_SET)
    pas = active.evaluate(p, active.Passive(p), FREQS).T_pct.to_numpy()
    ff = active.evaluate(p, active.make_controller("ff", p), FREQS, extra=True)
    return pas, ff


def within_share(T, T_pas, W, target):
    """ff's target where the actuator covers the cancelling force (W = 1); elsewhere T follows
    the uncancelled share (1 - W) T_passive within SHARE_FACTOR (or meets the target)."""
    if W == 1.0:
        return T <= target
    return T <= max(target, SHARE_FACTOR * (1.0 - W) * T_pas) and T >= (1.0 - W) * T_pas / SHARE_FACTOR - 1.0


@pytest.mark.timeout(SLOW_S)
def test_force_ff_meets_targets(force_tables):
    """10 kg / 1.2 bar, 100 N, noise and one-sample delay, on the default set: T(3) <= 2 %, <= 5 %
    on 1-10 Hz where the coil covers the cancelling force (else the uncancelled share), no more
    than 1 point above passive at 20, 40 and 100 Hz, and no limit violation."""
    pas, ff = force_tables
    T = ff.T_pct.to_numpy()
    p = active.force_plant(params=CONTROL_SET)
    ctl = active.make_controller("ff", p)
    for i, f in enumerate(FREQS[:4]):
        assert within_share(T[i], pas[i], ctl.cancelled_share(f), 2.0 if f == 3.0 else 5.0), (f, T[i], pas[i])
    assert T[4] <= pas[4] + 1.0 and T[5] <= pas[5] + 1.0
    assert np.all(T <= pas + 1.0)  # and at 100 Hz
    assert ff.violations.sum() == 0


@pytest.mark.timeout(SLOW_S)
def test_valve_ff_never_loses_to_passive():
    """+-3 g/s valve: T(3) <= 3 % where the valve covers the cancelling flow and the chamber's
    headroom (W = 1), and no more than 0.5 point above passive at 1-100 Hz, no limit violation.
    (Where W < 1 the valve's residual does not follow (1 - W) T_passive: near ambient its exhaust
    capacity falls, so only the passive bound is asserted there.)"""
    p = active.valve_plant(params=CONTROL_SET)
    pas = active.evaluate(p, active.Passive(p), FREQS).T_pct.to_numpy()
    ctl = active.make_controller("ff", p)
    ff = active.evaluate(p, ctl, FREQS, extra=True)
    T = ff.T_pct.to_numpy()
    if ctl.cancelled_share(3.0) == 1.0:
        assert T[1] <= 3.0, (T[1], pas[1])
    assert np.all(T <= pas + 0.5), list(zip(FREQS, T, pas))
    assert ff.violations.sum() == 0


def test_cancelled_share_is_the_controllers_rule():
    """W = 1 for a small enough motion; below 1 it falls as 1 / amplitude (the actuator's budget
    over the force the cancellation needs) and is the same for every set's own rule."""
    for actuator in ("force", "valve"):
        ctl = active.make_controller("ff", active.make_plant(actuator, 10.0, 1.2, params=CONTROL_SET))
        for f in (1.0, 3.0, 40.0):
            assert ctl.cancelled_share(f, 1e-9) == 1.0
            w1 = ctl.cancelled_share(f, 1.0)
            assert 0.0 < w1 < 1.0
            assert ctl.cancelled_share(f, 2.0) == pytest.approx(w1 / 2.0, rel=1e-12)
    with pytest.raises(ValueError, match="^freq_hz"):
        ctl.cancelled_share(0.0)
    with pytest.raises(ValueError, match="^amplitude"):
        ctl.cancelled_share(3.0, -1.0)


def test_valve_ff_10s_holds_the_pressure():
    """Member mount, 10 s at 40 Hz: the pressure hold keeps the mean pressure (without it the rectified
    pumping drives the platform past the end stop)."""
    p = active.valve_plant(params=MOUNT)
    s = active.closed_loop(p, active.make_controller("ff", p), 40.0, duration=10.0).attrs["summary"]
    assert s["violations"] == 0
    # without the hold the platform is driven past the stroke; the plant is the simulator's rig,
    # which raises its end-stop guard when the floating height leaves its range
    try:
        bad = active.closed_loop(p, BogieFeedforward(p, None), 40.0, duration=10.0).attrs["summary"]
    except RigError as exc:
        assert "end stop" in str(exc)
    else:
        assert bad["violations"] > 0


@pytest.mark.timeout(2 * SLOW_S)
def test_force_ff_robust_full_grid():
    """The design at 10 kg / 1.2 bar, unchanged, over the full 5 x 5 grid: T(3 Hz) <= 10 % where
    the coil covers the cancelling force at that point (else within the uncancelled share of the
    point's linear passive T), no limit violation."""
    p = active.force_plant(params=CONTROL_SET)
    ctl = active.make_controller("ff", p)
    df = active.robustness(ctl, p, [10, 20, 30, 40, 50], [1.2, 1.4, 1.6, 1.8, 2.0], [3.0])
    assert len(df) == 25
    for r in df.itertuples():
        q = p.at(r.mass_kg, r.pressure_bar)
        W = active.make_controller("ff", q).cancelled_share(3.0)
        T_pas = 100 * float(active.linear_transmissibility(q, active.Passive(q), [3.0])[0])
        assert r.T_pct <= max(10.0, SHARE_FACTOR * (1.0 - W) * T_pas), (r.mass_kg, r.pressure_bar, r.T_pct, W, T_pas)
    assert df.violations.sum() == 0


def test_ff_feedback_is_stable_and_ff_adds_no_poles():
    p = active.force_plant(params=CONTROL_SET)
    ctl = active.make_controller("ff", p)
    assert np.max(np.abs(active.closed_loop_poles(p, ctl))) < 1.0 - 1e-6
    v = active.valve_plant(params=CONTROL_SET)
    assert np.max(np.abs(active.closed_loop_poles(v, active.make_controller("ff", v)))) < 1.0 - 1e-6


@pytest.mark.parametrize("actuator", ["force", "valve"])
@pytest.mark.parametrize("f", [1.3, 4.0, 17.0])
def test_quadrature_gains_deliver_the_complex_gain(actuator, f):
    """On a sampled sinusoid the pair (filtered a_i, w v_i) with (g1, g2) gives exactly
    Re(G A e^{jwt}) for G = K(jw)/w^2 exp(jw tau) / actuator, after the filters settle."""
    p = active.make_plant(actuator, 10.0, 1.2, params=CONTROL_SET)
    c = BogieFeedforward(p, None)
    w = 2 * math.pi * f
    g1, g2 = c.gains(w, p.P_eq)
    al = c._al
    alp = math.exp(-2 * math.pi * min(c.lp_hz, c.lp_ratio * f) * p.Ts)
    c._alp = alp
    g1, g2 = c.gains(w, p.P_eq)
    n = int(20.0 / p.Ts)
    t = np.arange(n) * p.Ts
    ai = np.cos(w * t)  # from rest: the true v_i = sin(w t) / w starts at 0, like the integrator
    vi = aif = 0.0
    out = np.empty(n)
    for k in range(n):
        vi = al * vi + p.Ts * ai[k]
        aif = alp * aif + (1 - alp) * ai[k]
        out[k] = g1 * aif + g2 * w * vi
    G = c.stiffness(w) / w**2 * np.exp(1j * w * c._tau) * c.actuator_inverse(w)
    ref = np.real(G * np.exp(1j * w * t))
    tail = slice(n // 2, n)
    # (what is left is the integrator's start-up offset of half a sample, decaying at the leak)
    assert np.max(np.abs(out[tail] - ref[tail])) < 5e-3 * np.max(np.abs(ref))


@pytest.mark.parametrize("f", [1.0, 3.0, 40.0])
def test_frequency_estimate_from_zero_crossings(f):
    p = active.force_plant(params=CONTROL_SET)
    c = active.make_controller("ff", p)
    T = max(1.0, 4.0 / f)
    active.closed_loop(p, c, f, duration=T, settle=T / 2)   # the estimate only: no steady state needed
    assert c.freq_hz == pytest.approx(f, rel=5e-3)


def test_gas_stiffness_scheduled_on_the_tared_pressure():
    p = active.force_plant(params=CONTROL_SET)
    c = BogieFeedforward(p, None)
    k12 = c.stiffness(0.0 + 1e-9, p.P_eq).real
    k20 = c.stiffness(0.0 + 1e-9, 2.0 / 1.2 * p.P_eq).real
    assert k20 - k12 == pytest.approx(p.k_gas * (2.0 / 1.2 - 1.0), rel=1e-9)


def test_nonlinear_rest_is_second_order():
    """The cancelled remainder of the spring force has zero value and slope at equilibrium."""
    p = active.force_plant(params=CONTROL_SET)
    c = BogieFeedforward(p, None)
    h = 1e-5
    assert abs(c._nonlinear_rest(0.0, p.P_eq)) < 1e-9
    assert abs(c._nonlinear_rest(h, p.P_eq) - c._nonlinear_rest(-h, p.P_eq)) / (2 * h) < 1e-2
    r = c._nonlinear_rest(5e-3, p.P_eq)
    assert 0.01 < abs(r) < 0.1 * p.k_static * 5e-3


def test_ff_bad_options():
    p = active.force_plant(params=CONTROL_SET)
    with pytest.raises(ValueError, match="budget"):
        BogieFeedforward(p, budget=0.0)
    with pytest.raises(ValueError, match="f_range"):
        BogieFeedforward(p, f_range=(5.0, 1.0))
    with pytest.raises(ValueError, match="feedback"):
        BogieFeedforward(p, feedback="pid")


def test_hinf_valve_removed():
    with pytest.raises(ValueError, match="force actuator only"):
        active.make_controller("hinf", active.valve_plant(params=CONTROL_SET))


@pytest.mark.timeout(300)
def test_mpc_longer_horizon_does_not_hurt():
    """Force MPC at 10 Hz: with the harmonic disturbance prediction T does not grow with the
    horizon (the held/decaying acceleration gave 2.75 % at N = 30, 16 % at 60, 55 % at 150)."""
    p = active.force_plant(params=CONTROL_SET)
    T = {N: active.closed_loop(p, active.make_controller("mpc", p, horizon=N), 10.0).attrs["summary"]["T_pct"]
         for N in (30, 60, 150)}
    assert max(T.values()) <= 3.5, T
    assert T[150] <= 1.5 * T[30], T
    old = active.closed_loop(p, active.make_controller("mpc", p, horizon=150, disturbance="decay"),
                             10.0).attrs["summary"]["T_pct"]
    assert old > 10.0  # the mismatch the test guards against


def test_harmonic_tracker_prediction():
    """The tracker's analytic signal predicts a sampled sinusoid ahead."""
    from pneustudy.active._controllers import HarmonicTracker

    Ts, f = 1e-3, 7.0
    w = 2 * math.pi * f
    tr = HarmonicTracker(Ts)
    t = np.arange(int(3.0 / Ts)) * Ts
    ai = 2.0 * np.cos(w * t)
    for tk, a in zip(t, ai):
        tr.update(tk, a)
    assert tr.omega == pytest.approx(w, rel=2e-3)
    c = tr.analytic(ai[-1])
    s = 0.02
    assert np.real(c * np.exp(1j * tr.omega * s)) == pytest.approx(2.0 * math.cos(w * (t[-1] + s)), abs=0.02)
