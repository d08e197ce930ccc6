"""One transmissibility: the linear model, the protocol's T(s), the Table 2 mechanisms and the
Zener candidates are the one body transfer (linear.body_transfer / mass_transfer), checked equal
on every parameter set, with and without a mount."""

from __future__ import annotations

import numpy as np
import pytest

from pneustudy import linear, mechanisms, params, protocol

FREQS = np.array([0.5, 1, 3, 7, 10, 20, 40, 100, 200.0])


@pytest.fixture(params=params.available())
def op(request):
    return params.load(request.param).operating_point(mass_kg=20, pressure_bar=1.4)


def test_closed_form_one_mass():
    K = np.array([1e4 + 2e3j, 5e3 + 0j])
    s = np.array([2j * np.pi * 3, 2j * np.pi * 40])
    assert np.allclose(linear.mass_transfer(K, 10.0, s), K / (K - 10.0 * (2 * np.pi * np.array([3, 40])) ** 2))


def test_linear_protocol_agree(op):
    w = 2 * np.pi * FREQS
    T = linear.transmissibility_complex(op, FREQS)
    assert np.allclose(protocol.rig_transfer(op, 1j * w), T, rtol=1e-12, atol=0)
    assert np.allclose(linear.body_transfer(linear.k_eff(op, w), op.rig, 1j * w), T, rtol=1e-12, atol=0)


def test_payload_output_is_platform_times_mount(op):
    w = 2 * np.pi * FREQS
    T = linear.transmissibility_complex(op, FREQS)
    Tp = linear.transmissibility_complex(op, FREQS, output="payload")
    if not op.rig.has_mount:
        assert np.array_equal(T, Tp)
    else:
        r = op.rig
        Zc = r.mount_stiffness + 1j * w * r.mount_damping
        assert np.allclose(Tp, T * Zc / (Zc - r.payload * w**2), rtol=1e-12)


def test_mechanisms_reduce_to_the_linear_model(op):
    if op.rig.has_mount:
        pytest.skip("the one-mass mechanisms are defined for a rigid payload")
    T = linear.transmissibility(op, FREQS)
    assert np.allclose(mechanisms.coupled_mass_transmissibility(op, FREQS, 1.0), T, rtol=1e-12)
    assert np.allclose(mechanisms.parallel_path_transmissibility(op, FREQS, 0.0), T, rtol=1e-12)
    w = 2 * np.pi * FREQS
    assert np.allclose(mechanisms.transmissibility_of(linear.k_eff(op, w), op.rig.moving_mass, w), T, rtol=1e-12)


def test_body_transfer_refuses_an_unknown_output(op):
    with pytest.raises(ValueError, match="output: 'base'"):
        linear.body_transfer(1.0, op.rig, 1j, output="base")


def test_real_pair_body_transfer_equals_the_complex_one(op):
    """The casadi path of the spring optimiser (RealPair arithmetic) is the same body transfer."""
    w = 2 * np.pi * FREQS
    K = linear.k_eff(op, w)
    T = linear.body_transfer(K, op.rig, 1j * w)
    Tp = linear.body_transfer(linear.RealPair(K.real, K.imag), op.rig, linear.RealPair(0.0, w))
    assert np.allclose(Tp.to_complex(), T, rtol=1e-12)
    assert np.allclose(Tp.abs2(), np.abs(T) ** 2, rtol=1e-12)


def test_real_pair_arithmetic_against_complex():
    rng = np.random.default_rng(1)
    a, b = complex(*rng.normal(size=2)), complex(*rng.normal(size=2))
    A, B = linear.RealPair(a.real, a.imag), linear.RealPair(b.real, b.imag)
    for got, want in ((A + B, a + b), (A - B, a - b), (A * B, a * b), (A / B, a / b), (2.0 - A, 2 - a),
                      (3.0 / A, 3 / a), (A ** 3, a**3), (2.0 * A + 1.0, 2 * a + 1)):
        assert got.to_complex() == pytest.approx(want, rel=1e-12)
    with pytest.raises(ValueError, match="k: 0.5"):
        A ** 0.5
