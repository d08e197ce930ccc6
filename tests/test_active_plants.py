"""Actuated plants: passive agreement with the exact linear model, limits, valve capacity, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneustudy import active, linear, params


@pytest.fixture(scope="module")
def fplant():
    return active.force_plant(10.0, 1.2)


@pytest.fixture(scope="module")
def mplant():
    """The mount member's set: payload on a compliant mount on a light platform."""
    return active.force_plant(10.0, 1.2, params="two_mass_phys")


@pytest.fixture(scope="module")
def bplant():
    return active.force_plant(10.0, 1.2, params="baseline")


def test_default_set_is_the_toolbox_default(fplant, mplant):
    assert fplant.params.name == params.DEFAULT_SET
    assert fplant.alpha == pytest.approx(fplant.params.rubber.alpha)
    assert fplant.m_total == pytest.approx(fplant.params.rig.moving_mass)
    if not fplant.has_mount:                       # a rigid payload moves with the platform
        assert fplant.m == pytest.approx(fplant.m_total) and fplant.m_payload == 0.0
    assert mplant.has_mount and mplant.alpha < 1.0 and mplant.m_payload == pytest.approx(10.0)
    assert mplant.m == pytest.approx(mplant.params.rig.platform_mass)
    assert mplant.m_total == pytest.approx(mplant.params.rig.moving_mass)


def test_stiffness_matches_spring_module(fplant, bplant):
    from pneustudy import spring

    for p in (fplant, bplant):
        assert p.k_static == pytest.approx(spring.static_stiffness(p.params), rel=1e-9)


@pytest.mark.parametrize("f", [3.0, 7.0, 10.0, 40.0, 100.0])
def test_passive_mount_set_matches_linear_transmissibility(mplant, f):
    """First-pass set (alpha ~ 0.91 on z, payload on its compliant mount, platform sensor): the
    passive nonlinear loop (5 mm) lands within 2 % of linear.transmissibility. (Every set in
    data/params is checked against the simulator in tests/test_crosscheck.py.)"""
    df = active.closed_loop(mplant, active.Passive(mplant), f, noise=False)
    T = df.attrs["summary"]["T_pct"] / 100
    T_lin = float(linear.transmissibility(mplant.params, [f])[0])
    assert T == pytest.approx(T_lin, rel=0.02)


@pytest.mark.parametrize("f", [3.0, 10.0, 40.0])
def test_passive_baseline_matches_exact_linear_T(bplant, f):
    """Baseline (rigid, alpha = 1.45): within 2 % of the exact fractional transmissibility."""
    df = active.closed_loop(bplant, active.Passive(bplant), f, noise=False)
    T = df.attrs["summary"]["T_pct"] / 100
    # linear.transmissibility_complex uses 1.001 m in the denominator; compare with the exact formula
    w = 2 * math.pi * f
    K = linear.k_eff(bplant.params, [w])[0]
    T_exact = abs(K / (K - bplant.m * w * w))
    assert T == pytest.approx(T_exact, rel=0.02)


@pytest.mark.parametrize("alpha", [0.6, 1.0, 1.45])
def test_any_alpha_matches_linear(alpha):
    """alpha < 1 (s^a on z), alpha = 1 (a dashpot), alpha > 1 (s^(a-1) on z') on the flanking rig."""
    from pneustudy import params

    p = params.load("flanking").with_values({"rubber.alpha": alpha})
    pl = active.force_plant(params=p)
    if alpha == 1.0:
        assert len(active.cascade_filter(pl)[2]) == 0  # no filter states: a dashpot
    T = active.linear_transmissibility(pl, active.Passive(pl), [3.0, 10.0, 40.0])
    assert T == pytest.approx(linear.transmissibility(pl.params, [3.0, 10.0, 40.0]), rel=0.02)


def test_mount_resonance_in_plant(mplant):
    """The platform sensor sees the payload's mount anti-resonance (~21 Hz): T there is small."""
    T = active.linear_transmissibility(mplant, active.Passive(mplant), [mplant.mount_hz, 10.0])
    assert T[0] < 0.1 < T[1]


def test_passive_valve_equals_passive_force():
    """With the valve shut the pressure state reproduces the sealed polytropic spring."""
    pf, pv = active.force_plant(), active.valve_plant()
    a = active.closed_loop(pf, active.Passive(pf), 7.0, noise=False).attrs["summary"]["T_pct"]
    b = active.closed_loop(pv, active.Passive(pv), 7.0, noise=False).attrs["summary"]["T_pct"]
    assert a == pytest.approx(b, rel=1e-6)


@pytest.mark.parametrize("which", ["fplant", "bplant"])
def test_linear_passive_poles_and_T(which, request):
    pl = request.getfixturevalue(which)
    ctl = active.Passive(pl)
    assert np.max(np.abs(active.closed_loop_poles(pl, ctl))) < 1.0
    T = active.linear_transmissibility(pl, ctl, [3.0, 40.0])
    assert T == pytest.approx(linear.transmissibility(pl.params, [3.0, 40.0]), rel=0.03)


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
        active.make_plant("valve" if set(kw) & {"mdot_max", "p_supply"} else "force", **kw)


def test_bad_actuator_and_alpha():
    with pytest.raises(ValueError, match="actuator"):
        active.make_plant("hydraulic")
    from pneustudy import params

    for a in (0.0, 2.0, -0.5):
        with pytest.raises(ValueError, match="alpha"):
            active.force_plant().with_(alpha=a)
    p = params.load("baseline").with_values({"rubber.alpha": 0.8})
    assert active.force_plant(params=p).frac_input == 0  # allowed now: s^a on z
    with pytest.raises(ValueError, match="params"):
        active.force_plant(params=42)


def test_the_plant_holds_the_rig_and_copies_none_of_it():
    """Plant(rig, actuator add-on, sensors): every physical number is read from plant.rig."""
    from pneustudy import rig as rig_mod

    for make, klass in ((active.force_plant, rig_mod.ForceActuator), (active.valve_plant, rig_mod.Valve)):
        p = make(mass_kg=10, pressure_bar=1.2)
        assert isinstance(p.rig, rig_mod.RigModel) and isinstance(p.rig.actuator, klass)
        ref = rig_mod.RigModel.from_params(p.params)
        for name in ("n", "L2", "A_ef", "V_con", "V_slope", "P_eq", "V_eq", "lam", "C_rub", "alpha", "F_fric"):
            assert getattr(p, name) == getattr(ref, name), name
        assert p.m == ref.m_plat and p.rig_model() is p.rig
        assert set(p.__dataclass_fields__) == {"rig", "params", "stroke", "sensors", "truth_order", "truth_band"}


def test_other_actuators_limit_refused():
    with pytest.raises(ValueError, match="mdot_max: not a limit of the force actuator"):
        active.force_plant(mdot_max=1e-3)
    with pytest.raises(ValueError, match="f_max: not a limit of the valve actuator"):
        active.valve_plant(f_max=50.0)
    p = active.force_plant(f_max=50.0)
    assert p.with_(f_max=20.0).f_max == 20.0 and p.at(20, 1.4).f_max == 50.0
