"""The rig model (Eq 18-25): forces against spring.py, equilibrium, guards, signs."""

import math

import numpy as np
import pytest

from pneustudy import params, rig, spring, units
from pneustudy.rig import RigError, RigModel


@pytest.fixture(scope="module")
def p():
    return params.load("baseline")


def test_spring_force_matches_spring_module(p):
    m = RigModel.from_params(p)
    z = np.linspace(-0.015, 0.015, 31)
    Fg, Fr, P = rig.spring_force(m, z)
    H = p.geometry.L2 + z
    assert np.allclose(Fg, spring.gas_force(p.geometry, p.gas, H), rtol=1e-12)
    assert np.allclose(Fr, spring.rubber_elastic_force(p.geometry, p.rubber, H), rtol=1e-12, atol=1e-12)
    assert np.allclose(P, spring.gas_pressure(p.geometry, p.gas, H), rtol=1e-12)
    # the scalar form used by the kernels agrees and its derivative is -(k_g + k_x)
    for zi in (-0.01, 0.0, 0.007):
        g, r, dS, Pi = rig.spring_force_scalar(zi, *m._spring_args())
        Hi = p.geometry.L2 + zi
        k = spring.gas_stiffness(p.geometry, p.gas, Hi) + spring.rubber_stiffness(p.geometry, p.rubber, Hi)
        assert dS == pytest.approx(-k, rel=1e-10)
        assert g == pytest.approx(float(spring.gas_force(p.geometry, p.gas, Hi)), rel=1e-12)


def test_balanced_equilibrium_is_at_L2(p):
    for mass, bar in ((10, 1.2), (50, 1.2), (10, 2.0)):
        q = p.operating_point(mass_kg=mass, pressure_bar=bar)
        m = RigModel.from_params(q)
        eq = rig.equilibrium(m)
        assert eq["z_eq"] == pytest.approx(0.0, abs=1e-12)
        assert m.F_pre == pytest.approx(float(spring.static_imbalance(q)))
        f = rig.forces(m, 0.0, 0.0, 0.0, 0.0)
        assert float(f["total"]) == pytest.approx(0.0, abs=1e-9)
        assert eq["stiffness"] == pytest.approx(spring.static_stiffness(q), rel=1e-10)


def test_settle_equilibrium_balances_weight(p):
    q = p.operating_point(mass_kg=12.0, pressure_bar=1.2)
    m = RigModel.from_params(q, start="settle")
    eq = rig.equilibrium(m)
    Fg, Fr, _ = rig.spring_force(m, eq["z_eq"])
    assert float(Fg + Fr) == pytest.approx(12.0 * units.G, rel=1e-10)
    assert eq["z_eq"] < 0  # heavier than the gas carries at 1.2 bar: the platform sinks


def test_signs_gas_force_and_friction(p):
    m = RigModel.from_params(p)
    Fg, _, P = rig.spring_force(m, np.array([-0.005, 0.0, 0.005]))
    assert Fg[0] > Fg[1] > Fg[2] and P[0] > P[1] > P[2]  # compression pushes up
    assert float(rig.friction_force(m, 0.1)) == pytest.approx(-m.F_fric)
    assert float(rig.friction_force(m, -0.1)) == pytest.approx(m.F_fric)
    assert m.F_fric == pytest.approx(2 * p.rig.friction * p.rig.payload * units.G)
    mt = RigModel.from_params(p, friction_model="tanh", v_smooth=1e-3)
    assert abs(float(rig.friction_force(mt, 1e-4))) < m.F_fric
    d = rig.derivative(m, np.array([0.0, 0.0]), 0.0, 0.0, 0.0)
    assert d[0] == 0 and d[1] == pytest.approx(0.0, abs=1e-9)
    d = rig.derivative(m, np.array([-0.002, 0.0]), 0.0, 0.0, 0.0)
    assert d[1] > 0  # pushed back up


def test_guards_name_what_and_when(p):
    m = RigModel.from_params(p, stroke=0.01)
    rig.check_state(m, 0.1, 0.005, 0.0)
    with pytest.raises(RigError, match=r"end stop at t = 0.25 s"):
        rig.check_state(m, 0.25, -0.0101, 0.0)
    with pytest.raises(RigError, match="non-finite"):
        rig.check_state(m, 0.3, math.nan, 0.0)
    with pytest.raises(ValueError, match="non-positive"):
        rig.spring_force(m, -1.0)


@pytest.mark.parametrize("kw, needle", [
    ({"start": "nope"}, "start"), ({"friction_on": "x"}, "friction_on"),
    ({"friction_model": "x"}, "friction_model"), ({"v_smooth": 0.0}, "v_smooth"),
    ({"inlet_damping": -1.0}, "inlet_damping"), ({"stroke": -1.0}, "stroke"),
])
def test_bad_model_options(p, kw, needle):
    with pytest.raises(ValueError, match=needle):
        RigModel.from_params(p, **kw)


def test_mount_forces_and_derivative():
    from pneustudy import params, units
    from pneustudy.rig import RigModel, derivative, equilibrium, forces

    q = params.load("two_mass_phys").operating_point(mass_kg=50, pressure_bar=2.0)
    m = RigModel.from_params(q)
    assert m.has_mount and m.m_plat == q.rig.platform_mass and m.m_total == q.rig.moving_mass
    assert m.c_mount == pytest.approx(2 * q.rig.mount_damping_ratio * np.sqrt(q.rig.mount_stiffness * 50))
    f = forces(m, 0.0, 0.0, 0.0, 0.0)
    assert float(f["F_mount"]) == pytest.approx(-50 * units.G)      # the sagged mount passes the weight on
    assert float(f["total"]) == pytest.approx(0.0, abs=1e-9)
    d = derivative(m, np.array([0.0, 0.0, m.q_static, 0.0]), 0.0, 0.0, 0.0)
    assert np.allclose(d, 0.0, atol=1e-9)
    d = derivative(m, np.array([0.0, 0.0, m.q_static + 1e-4, 0.0]), 0.0, 0.0, 0.0)
    assert d[1] == pytest.approx(m.k_mount * 1e-4 / m.m_platform) and d[3] == pytest.approx(-m.k_mount * 1e-4 / 50)
    assert equilibrium(m)["q_mount"] == m.q_static
    rigid = RigModel.from_params(q.with_values({"rig.mount_stiffness": 0.0}))
    assert not rigid.has_mount and rigid.m_plat == rigid.m_total and float(forces(rigid, 0, 0, 0, 0)["F_mount"]) == 0.0
