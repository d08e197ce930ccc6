"""Actuated plants: passive agreement with the exact linear model, limits, valve capacity, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneustudy import active, linear


@pytest.fixture(scope="module")
def fplant():
    return active.force_plant(10.0, 1.2)


def test_stiffness_matches_spring_module(fplant):
    from pneustudy import spring

    assert fplant.k_static == pytest.approx(spring.static_stiffness(fplant.params), rel=1e-9)


@pytest.mark.parametrize("f", [3.0, 10.0, 40.0])
def test_passive_nonlinear_run_matches_exact_linear_T(fplant, f):
    """The passive loop (5 mm) lands within 2 % of the exact fractional transmissibility."""
    df = active.closed_loop(fplant, active.Passive(fplant), f, noise=False)
    T = df.attrs["summary"]["T_pct"] / 100
    # linear.transmissibility_complex uses 1.001 m in the denominator; compare with the exact formula
    w = 2 * math.pi * f
    K = linear.k_eff(fplant.params, [w])[0]
    T_exact = abs(K / (K - fplant.m * w * w))
    assert T == pytest.approx(T_exact, rel=0.02)


def test_passive_valve_equals_passive_force():
    """With the valve shut the pressure state reproduces the sealed polytropic spring."""
    pf, pv = active.force_plant(), active.valve_plant()
    a = active.closed_loop(pf, active.Passive(pf), 7.0, noise=False).attrs["summary"]["T_pct"]
    b = active.closed_loop(pv, active.Passive(pv), 7.0, noise=False).attrs["summary"]["T_pct"]
    assert a == pytest.approx(b, rel=1e-6)


def test_linear_passive_poles_and_T(fplant):
    ctl = active.Passive(fplant)
    assert np.max(np.abs(active.closed_loop_poles(fplant, ctl))) < 1.0
    T = active.linear_transmissibility(fplant, ctl, [3.0, 40.0])
    assert T == pytest.approx(linear.transmissibility(fplant.params, [3.0, 40.0]), rel=0.03)


def test_valve_capacity_iso6358():
    p = active.valve_plant()
    q_in, q_out = active.valve_capacity(p, np.array([1.2e5, 3e5, 7e5]))
    choked = p.C_valve * active.RHO_ANR * p.p_supply
    assert q_in[0] == pytest.approx(choked)          # 1.2/7 < b: choked
    assert q_in[2] == 0.0 and q_out[2] > q_out[1] > q_out[0] > 0
    assert q_out[0] < p.mdot_max  # exhausting a 1.2 bar chamber, not the 3 g/s command, limits


@pytest.mark.parametrize("kw, match", [
    (dict(f_max=0.0), "f_max"),
    (dict(f_max=-5.0), "f_max"),
    (dict(mdot_max=0.0), "mdot_max"),
    (dict(stroke=0.0), "stroke"),
    (dict(p_supply=1.0e5), "p_supply"),
    (dict(bogus=1.0), "bogus"),
])
def test_infeasible_limits_raise(kw, match):
    with pytest.raises(ValueError, match=match):
        active.force_plant(**kw)


def test_bad_actuator_and_alpha():
    with pytest.raises(ValueError, match="actuator"):
        active.make_plant("hydraulic")
    from pneustudy import params

    p = params.load("baseline").with_values({"rubber.alpha": 0.8})
    with pytest.raises(ValueError, match="alpha"):
        active.force_plant(params=p)
