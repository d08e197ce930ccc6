"""Stability margins without the fixed pole, the gain range, and the scoring function."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneustudy import active


@pytest.fixture(scope="module")
def plant():
    return active.force_plant(mass_kg=10, pressure_bar=1.2)


def test_fixed_modes():
    A = np.array([[0.5, 0.1, 0.0], [0.2, 0.3, 0.4], [0.0, 0.0, 0.9]])
    assert active.fixed_modes(A).tolist() == [False, False, True]
    with pytest.raises(ValueError, match="square"):
        active.fixed_modes(np.zeros((2, 3)))


def test_margins_of_an_analytic_loop():
    """L = K exp(-j w tau) / (j w): crossover at w = K, PM = 90 deg - K tau, GM = pi / (2 K tau)."""
    K, tau = 20.0, 0.01
    f = np.geomspace(0.01, 500, 200000)
    w = 2 * np.pi * f
    L = K * np.exp(-1j * w * tau) / (1j * w)
    m = active.margins_from_response(f, L)
    assert m["phase_margin_deg"] == pytest.approx(90 - math.degrees(K * tau), abs=0.01)
    assert m["f_gain_crossover_hz"] == pytest.approx(K / (2 * np.pi), rel=1e-4)
    assert m["gain_margin_db"] == pytest.approx(20 * math.log10(math.pi / (2 * K * tau)), abs=0.01)
    assert m["f_phase_crossover_hz"] == pytest.approx(1 / (4 * tau), rel=1e-4)
    assert m["modulus_margin"] == pytest.approx(np.min(np.abs(1 + L)))
    none = active.margins_from_response(f, 0.1 / (1 + 1j * w))
    assert none["gain_margin_db"] == math.inf and none["phase_margin_deg"] == math.inf


def test_fixed_pole_left_out(plant):
    sky = active.make_controller("skyhook", plant)
    sm = active.stability_margins(plant, sky)
    fixed = np.exp(-2 * np.pi * 1e-3 * plant.Ts)    # the bogie-velocity leak of the evaluation model
    assert np.any(np.isclose(sm["fixed_poles"], fixed, rtol=0, atol=1e-12))
    assert np.max(np.abs(active.closed_loop_poles(plant, sky))) == pytest.approx(fixed, abs=1e-12)
    assert sm["stable"] and sm["max_pole"] < fixed


def test_gain_range_is_where_the_poles_cross(plant):
    """Scaling the controller just inside the range is stable, just outside unstable; for a loop
    with one phase crossover the upper end equals the gain margin."""
    sky = active.make_controller("skyhook", plant)
    sm = active.stability_margins(plant, sky)
    lo, hi = active.gain_range(plant, sky)
    assert 20 * math.log10(hi) == pytest.approx(sm["gain_margin_db"], abs=0.05)
    Ac, Bc, Cc, Dc = sky.linear_system()
    for k, stable in ((0.97 * hi, True), (1.03 * hi, False)):
        lc = active.LinearController(plant, Ac, Bc, np.asarray(Cc) * k, np.asarray(Dc) * k, clip=False)
        assert active.stability_margins(plant, lc)["stable"] is stable
    # u = 5e5 z: a negative stiffness far above any set's spring (10-60 kN/m), unstable on every plant
    unstable = active.LinearController(plant, np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)),
                                       [[-3.0, 0.0, 5e5, 0.0]])
    m = active.stability_margins(plant, unstable)
    assert not m["stable"] and m["max_pole"] > 1 and all(math.isnan(x) for x in m["gain_range_db"])
    with pytest.raises(ValueError, match="unstable"):
        active.gain_range(plant, unstable)
    with pytest.raises(ValueError, match="linear_system"):
        active.stability_margins(plant, lambda t, meas: 0.0)


def test_score_ranks_against_the_builtins(plant):
    def mine(t, meas):
        return -800.0 * meas.a0 * plant.Ts   # a weak law without a linear system
    df = active.score(plant, mine, [3.0, 10.0], against=("passive", "skyhook"), name="mine")
    assert list(df["rank"]) == list(range(1, len(df) + 1))
    assert set(df["controller"]) == {"passive", "skyhook", "mine"}
    r = df.set_index("controller")
    assert r.loc["passive", "score"] == pytest.approx(1.0)
    ok = df[(df["violations"] == 0) & (df["stable"] != False)]  # noqa: E712
    assert list(ok["score"]) == sorted(ok["score"])
    assert math.isnan(r.loc["mine", "gain_margin_db"])
    assert r.loc["skyhook", "stable"] == True  # noqa: E712
    t = active.evaluate(plant, active.make_controller("skyhook", plant), [3.0, 10.0])["T_pct"].to_numpy()
    tp = active.evaluate(plant, active.make_controller("passive", plant), [3.0, 10.0])["T_pct"].to_numpy()
    assert r.loc["skyhook", "score"] == pytest.approx(float(np.exp(np.mean(np.log(t / tp)))), rel=1e-12)


def test_phase_margin_of_a_leading_crossover_is_positive():
    """L = K (jw)^2 / (jw + a)^2 (a high-pass loop, stable closed loop for K > 0) crosses
    |L| = 1 with a leading phase: the margin is the lead 180 - arg L > 0, which python-control
    reports as remainder(arg L, 360) - 180 < 0 (the same magnitude, lag convention)."""
    import control

    K, a = 4.0, 2 * np.pi
    f = np.geomspace(0.01, 100, 100000)
    w = 2 * np.pi * f
    L = K * (1j * w) ** 2 / (1j * w + a) ** 2
    m = active.margins_from_response(f, L)
    wc = a / math.sqrt(K - 1)  # |L| = K w^2 / (w^2 + a^2) = 1
    arg = 180 - 2 * math.degrees(math.atan(wc / a))
    assert m["f_gain_crossover_hz"] == pytest.approx(wc / (2 * np.pi), rel=1e-4)
    assert m["phase_margin_deg"] == pytest.approx(180 - arg, abs=0.01) and m["phase_margin_deg"] > 0
    assert m["phase_margin_lead"] is True
    # python-control on every 100th point of the same response (its spline resolves the crossover
    # to 1e-8 deg from 1000 points; on all 100000 its smoothing costs 30 s)
    _, pm, *_ = control.stability_margins(control.frd(L[::100], w[::100], smooth=True), returnall=True)
    assert np.min(np.abs(pm)) == pytest.approx(m["phase_margin_deg"], abs=0.05) and np.all(pm < 0)


@pytest.mark.parametrize("name", ["skyhook", "pid", "lqr"])
def test_stable_loops_report_a_positive_phase_margin(plant, name):
    """Every built-in loop on the force plant is stable (its poles) and its phase margin is
    positive; its magnitude is python-control's smallest |PM| on the same loop response."""
    import control

    ctl = active.make_controller(name, plant)
    sm = active.stability_margins(plant, ctl)
    f, L = active.loop_response(plant, ctl)
    _, pm, *_ = control.stability_margins(control.frd(L, 2 * np.pi * f, smooth=True), returnall=True)
    assert sm["stable"] and sm["phase_margin_deg"] > 0
    assert sm["phase_margin_deg"] == pytest.approx(np.min(np.abs(pm)), abs=0.1)


def test_unstable_loop_reports_a_negative_phase_margin(plant):
    sky = active.make_controller("skyhook", plant)
    hi = active.gain_range(plant, sky)[1]
    Ac, Bc, Cc, Dc = sky.linear_system()
    k = 1.3 * hi
    lc = active.LinearController(plant, Ac, Bc, np.asarray(Cc) * k, np.asarray(Dc) * k, clip=False)
    sm = active.stability_margins(plant, lc)
    assert not sm["stable"] and sm["phase_margin_deg"] < 0
