"""Spring physics (Eq 1-17, 26-27): analytic references and the printed-vs-corrected forms."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from pneustudy import params, spring

P = params.load("baseline")
G = P.geometry


def test_volume_eq6_equals_eq7_and_integral_eq4():
    for e2 in (0.3, 0.5, 0.7):
        g = params.Geometry(eps2=e2, lm=0.01)
        H = np.linspace(-0.02, 0.07, 7)
        assert np.allclose(spring.chamber_volume(g, H), spring.chamber_volume(g, H, dimensionless=True), rtol=1e-13)
        # Eq 4: integral of the cone's cross-section from 0 to H equals Eq 5
        from scipy.integrate import quad
        h = 0.04
        r = lambda x: g.dm / 2 + (g.D1 - g.dm) / (2 * h) * x
        ref, _ = quad(lambda x: math.pi * r(x) ** 2, 0, h)
        assert spring.chamber_volume_var(g, h) == pytest.approx(ref, rel=1e-12)


def test_gas_stiffness_is_minus_derivative_of_gas_force():
    dh = 1e-7
    num = -(spring.gas_force(G, P.gas, G.L2 + dh) - spring.gas_force(G, P.gas, G.L2 - dh)) / (2 * dh)
    assert spring.gas_stiffness(G, P.gas) == pytest.approx(num, rel=1e-6)
    # the printed Eq 11 (4 V) is 3/4 of it
    assert spring.gas_stiffness(G, P.gas, paper_form=True) == pytest.approx(0.75 * num, rel=1e-6)


def test_isothermal_vs_adiabatic_ratio():
    iso = params.Gas(polytropic_index=1.0, pressure_abs=1.6e5)
    adi = params.Gas(polytropic_index=1.4, pressure_abs=1.6e5)
    assert spring.gas_stiffness(G, adi) / spring.gas_stiffness(G, iso) == pytest.approx(1.4)


def test_rubber_stiffness_sign_and_eq16_integral():
    kx = spring.rubber_stiffness(G, P.rubber)
    assert kx > 0
    assert spring.rubber_stiffness(G, P.rubber, paper_form=True) == pytest.approx(-kx)
    # Eq 16 by quadrature over the cone (radius-based strip area, sin(alpha) projection)
    H = G.L2
    L = math.hypot(H, (G.D1 - G.dm) / 2)
    E, d = P.rubber.E, P.rubber.thickness
    from scipy.integrate import quad
    compliance, _ = quad(lambda l: 1.0 / (E * d * (G.dm + (G.D1 - G.dm) * l / L) / 2), 0, L)
    ref = 2 * math.pi * (H / L) / compliance
    assert kx == pytest.approx(ref, rel=1e-9)


def test_rubber_elastic_force_integrates_stiffness():
    H = np.array([0.03, 0.045, 0.056, 0.06])
    F = spring.rubber_elastic_force(G, P.rubber, H)
    assert F[0] == 0.0  # slack below h0 = 40 mm
    dh = 1e-7
    dF = (spring.rubber_elastic_force(G, P.rubber, H[2] + dh) - spring.rubber_elastic_force(G, P.rubber, H[2] - dh)) / (2 * dh)
    assert -dF == pytest.approx(spring.rubber_stiffness(G, P.rubber, H[2]), rel=1e-6)


def test_fractional_kv_eq14_eq15():
    w = np.logspace(0, 3, 5)
    for a in (0.3, 1.0, 1.45):
        # Eq 14 and Eq 15 as printed
        re = 1e4 + 50.0 * w**a * math.cos(a * math.pi / 2)
        im = 50.0 * w**a * math.sin(a * math.pi / 2)
        assert np.allclose(spring.dynamic_stiffness(1e4, 50.0, a, w), np.sqrt(re**2 + im**2), rtol=1e-13)
        assert np.allclose(spring.loss_tangent(1e4, 50.0, a, w), im / re, rtol=1e-12)
    # a = 1: viscous, loss tangent = b w / kx
    assert spring.loss_tangent(1e4, 50.0, 1.0, 10.0) == pytest.approx(50 * 10 / 1e4)


def test_equilibrium_pressures_of_the_experiments():
    assert spring.equilibrium_pressure(G, 10) / 1e5 == pytest.approx(1.195, abs=2e-3)
    assert spring.equilibrium_pressure(G, 50) / 1e5 == pytest.approx(1.976, abs=2e-3)
    with pytest.raises(ValueError, match="pressure_abs"):
        spring.equilibrium_payload(G, 0.5e5)
    with pytest.raises(ValueError, match="mass_kg"):
        spring.equilibrium_pressure(G, -1)


def test_natural_frequency_eq26():
    k = spring.static_stiffness(P)
    assert spring.natural_frequency(P) == pytest.approx(math.sqrt(k / 10) / (2 * math.pi))


@settings(max_examples=50, deadline=None)
@given(m=st.floats(0.0, 200.0))
def test_pressure_payload_inverse(m):
    p = spring.equilibrium_pressure(G, m)
    assert spring.equilibrium_payload(G, p) == pytest.approx(m, abs=1e-9)


@settings(max_examples=50, deadline=None)
@given(H1=st.floats(0.0, 0.1), dH=st.floats(1e-5, 0.05), e2=st.floats(0.05, 0.95))
def test_volume_increasing_in_H(H1, dH, e2):
    g = params.Geometry(eps2=e2)
    assert spring.chamber_volume(g, H1 + dH) > spring.chamber_volume(g, H1)


@settings(max_examples=50, deadline=None)
@given(p1=st.floats(1.01e5, 10e5), dp=st.floats(1e3, 5e5))
def test_gas_stiffness_positive_and_increasing_with_pressure(p1, dp):
    k1 = spring.gas_stiffness(G, params.Gas(pressure_abs=p1))
    k2 = spring.gas_stiffness(G, params.Gas(pressure_abs=p1 + dp))
    assert 0 < k1 < k2


@settings(max_examples=50, deadline=None)
@given(a=st.floats(0.01, 0.99), b=st.floats(0.0, 1e3), w=st.floats(1e-2, 1e4))
def test_loss_tangent_nonnegative_for_a_below_1(a, b, w):
    assert spring.loss_tangent(1e4, b, a, w) >= 0


def test_derived_frame_matches_derived_in_display_units():
    d = spring.derived(P)
    f = spring.derived_frame(P).set_index("quantity")
    assert f.loc["k_g", "value"] == pytest.approx(d["k_g"] / 1e3)
    assert f.loc["V", "unit"] == "cm^3" and f.loc["V", "value"] == pytest.approx(d["V"] * 1e6)
    assert set(f.index) == set(d)
