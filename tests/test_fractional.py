"""Fractional calculus: GL weights/derivative (Eq 13) and rational approximations of s^alpha."""

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import binom, gamma

from pneustudy import fractional as fr


# ---------------------------------------------------------------------------- GL weights

@pytest.mark.parametrize("alpha", [0.3, 0.5, 1.0, 1.45, 1.9, -0.5])
def test_weights_match_binomial_definition(alpha):
    i = np.arange(30)
    expected = (-1.0) ** i * binom(alpha, i)
    assert fr.gl_weights(alpha, 30) == pytest.approx(expected, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.8, 1.2, 1.7])
def test_weights_first_terms_and_vanishing_sum(alpha):
    w = fr.gl_weights(alpha, 200_000)
    assert w[0] == 1.0
    assert w[1] == pytest.approx(-alpha, rel=1e-15)
    partial = np.cumsum(w)
    # sum_{i<=n} w_i = w_n^(alpha-1) ~ n^-alpha / Gamma(1 - alpha) -> 0
    n = len(w) - 1
    assert abs(partial[-1]) < 2.0 * n**-alpha
    assert abs(partial[-1]) < abs(partial[len(w) // 100])
    assert partial[-1] == pytest.approx(fr.gl_weights(alpha - 1.0, n + 1)[-1], rel=1e-8)


def test_integer_order_weights_are_finite_differences():
    assert fr.gl_weights(1.0, 4) == pytest.approx([1, -1, 0, 0])
    assert fr.gl_weights(0.0, 3) == pytest.approx([1, 0, 0])


# ---------------------------------------------------------------------------- GL derivative

@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.8, 1.2, 1.45, 1.8, -0.5])
@pytest.mark.parametrize("signal", ["smooth", "noise"])
def test_fft_equals_direct_sum(alpha, signal):
    n, dt = 2500, 1e-3
    t = np.arange(n) * dt
    if signal == "smooth":
        y = np.sin(7 * t) + t**2
    else:
        y = np.random.default_rng(1).standard_normal(n)
    direct = fr.gl_derivative(y, dt, alpha, method="direct")
    fast = fr.gl_derivative(y, dt, alpha)
    assert np.max(np.abs(fast - direct)) <= 1e-10 * np.max(np.abs(direct))


def test_fft_handles_batches_along_last_axis():
    y = np.random.default_rng(2).standard_normal((3, 300))
    batch = fr.gl_derivative(y, 0.01, 0.6)
    for row, out in zip(y, batch):
        assert out == pytest.approx(fr.gl_derivative(row, 0.01, 0.6, method="direct"), rel=1e-10, abs=1e-12)


def _gl_error(alpha, p, dt):
    n = int(round(1.0 / dt))
    t = np.arange(n + 1) * dt
    d = fr.gl_derivative(t**p, dt, alpha)
    sel = t >= 0.5 - 1e-12
    exact = gamma(p + 1) / gamma(p + 1 - alpha) * t[sel] ** (p - alpha)
    return np.max(np.abs(d[sel] - exact) / np.abs(exact))


@pytest.mark.parametrize("p", [1, 2])
@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.8])
def test_gl_first_order_convergence_on_power_law(alpha, p):
    errs = [_gl_error(alpha, p, dt) for dt in (2e-3, 1e-3, 5e-4)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders >= 0.9), orders
    assert errs[1] < 2e-3


@pytest.mark.parametrize("alpha", [1.45, -0.5])
def test_gl_converges_beyond_unit_interval(alpha):
    errs = [_gl_error(alpha, 2, dt) for dt in (2e-3, 1e-3, 5e-4)]
    assert np.all(np.log2(np.array(errs[:-1]) / np.array(errs[1:])) >= 0.9)
    assert errs[1] < 2e-3


def test_gl_integer_orders_are_exact_differences():
    y = np.array([0.0, 1.0, 4.0, 9.0])
    assert fr.gl_derivative(y, 0.5, 1.0) == pytest.approx([0, 2, 6, 10])
    assert fr.gl_derivative(y, 0.5, 0.0) == pytest.approx(y)


@settings(max_examples=40, deadline=None)
@given(
    alpha=st.floats(0.05, 1.95),
    a=st.floats(-10, 10),
    b=st.floats(-10, 10),
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 400),
)
def test_gl_derivative_is_linear(alpha, a, b, seed, n):
    rng = np.random.default_rng(seed)
    y1, y2 = rng.standard_normal((2, n))
    dt = 1e-2
    lhs = fr.gl_derivative(a * y1 + b * y2, dt, alpha)
    rhs = a * fr.gl_derivative(y1, dt, alpha) + b * fr.gl_derivative(y2, dt, alpha)
    scale = (abs(a) + abs(b) + 1) * np.max(np.abs(fr.gl_derivative(np.abs(y1) + np.abs(y2), dt, alpha))) + 1
    assert np.max(np.abs(lhs - rhs)) <= 1e-11 * scale


# ---------------------------------------------------------------------------- Oustaloup / Matsuda

def _errors(sys, alpha, w):
    h = np.asarray(sys.frequency_response(w).complex).ravel()
    exact = fr.fractional_response(alpha, w)
    db = np.max(np.abs(20 * np.log10(np.abs(h) / np.abs(exact))))
    deg = np.max(np.abs(np.degrees(np.angle(h / exact))))
    return db, deg


BANDS = [(1e-2, 1e4), (1e-3, 1e5), (0.5, 2e6)]


@pytest.mark.parametrize("order", [5, 7])
@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.5, 0.7, 0.95, 1.2, 1.45, 1.8])
@pytest.mark.parametrize("band", BANDS)
def test_oustaloup_within_0p1_db_and_1_degree(alpha, order, band):
    w_low, w_high = band
    w = np.geomspace(100 * w_low, w_high / 100, 801)
    db, deg = _errors(fr.oustaloup(alpha, w_low, w_high, order), alpha, w)
    assert db < 0.1 and deg < 1.0, (db, deg)


def test_oustaloup_low_order_is_measurably_worse():
    # the check above can fail: order 2 misses the 0.1 dB / 1 degree target
    w = np.geomspace(1.0, 100.0, 401)
    db, deg = _errors(fr.oustaloup(0.5, 1e-2, 1e4, 2), 0.5, w)
    assert db > 0.1 or deg > 1.0


def test_oustaloup_structure():
    sys = fr.oustaloup(0.5, 1e-2, 1e4, 5)
    poles, zeros = np.sort(sys.poles().real), np.sort(sys.zeros().real)
    assert len(poles) == len(zeros) == 11
    assert np.all(poles < 0) and np.all(zeros < 0)
    both = np.sort(np.concatenate([poles, zeros]))
    # real, negative, interlaced: zero and pole alternate along the axis
    kinds = [("p" if np.any(np.isclose(x, poles, rtol=1e-9)) else "z") for x in both]
    assert all(kinds[i] != kinds[i + 1] for i in range(len(kinds) - 1))
    # the filter flattens outside the band: G(0) = w_low^alpha, G(inf) = w_high^alpha
    assert sys(0.0).real == pytest.approx(1e-2**0.5, rel=1e-9)
    assert sys.num[0][0][0] / sys.den[0][0][0] == pytest.approx(1e4**0.5, rel=1e-12)


def test_integer_orders_are_exact():
    s = control.tf("s")
    one = fr.oustaloup(1.0, 1e-2, 1e2)
    assert np.allclose(one.num[0][0], [1, 0]) and np.allclose(one.den[0][0], [1])
    zero = fr.matsuda(0.0, 1e-2, 1e2)
    assert zero(1j * 3.0) == pytest.approx(1.0)
    split = fr.oustaloup(1.45, 1e-2, 1e4)
    frac = fr.oustaloup(0.45, 1e-2, 1e4)
    assert split(2j) == pytest.approx((s * frac)(2j), rel=1e-12)


@pytest.mark.parametrize("order", [8, 10])
@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5, 0.7, 0.9, 1.45])
def test_matsuda_accuracy(alpha, order):
    w = np.geomspace(1.0, 100.0, 801)
    db, deg = _errors(fr.matsuda(alpha, 1e-2, 1e4, order), alpha, w)
    assert db < 0.1 and deg < 0.6, (db, deg)


def test_matsuda_interpolates_at_nodes_and_is_stable():
    z, p, g, k = fr.matsuda_zpk(0.5, 1e-2, 1e4, 6)
    assert k == 0 and len(z) == len(p) == 6
    assert np.all(np.isreal(z)) and np.all(z < 0) and np.all(p < 0)
    nodes = np.geomspace(1e-2, 1e4, 13)
    values = g * np.prod(nodes[:, None] - z, axis=1) / np.prod(nodes[:, None] - p, axis=1)
    assert values == pytest.approx(nodes**0.5, rel=1e-9)


def test_fractional_response():
    assert fr.fractional_response(0.5, 4.0) == pytest.approx(2 * np.exp(1j * math.pi / 4))
    assert fr.fractional_response(1.0, [0.0, 2.0]) == pytest.approx([0, 2j])


# ---------------------------------------------------------------------------- bad inputs

@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: fr.gl_weights(2.0, 5), "alpha"),
        (lambda: fr.gl_weights(0.5, 0), "n"),
        (lambda: fr.gl_derivative([1.0, 2.0], 0.1, 2.5), "alpha"),
        (lambda: fr.gl_derivative([1.0, 2.0], 0.1, math.nan), "alpha"),
        (lambda: fr.gl_derivative([1.0, 2.0], 0.0, 0.5), "dt"),
        (lambda: fr.gl_derivative([1.0, 2.0], -1e-3, 0.5), "dt"),
        (lambda: fr.gl_derivative([1.0, math.nan], 0.1, 0.5), "y"),
        (lambda: fr.gl_derivative([1.0, math.inf], 0.1, 0.5), "y"),
        (lambda: fr.gl_derivative([], 0.1, 0.5), "y"),
        (lambda: fr.gl_derivative([1.0], 0.1, 0.5, method="magic"), "method"),
        (lambda: fr.oustaloup(0.5, 10.0, 1.0), "w_high"),
        (lambda: fr.oustaloup(0.5, 1.0, 1.0), "w_high"),
        (lambda: fr.oustaloup(0.5, 0.0, 1.0), "w_low"),
        (lambda: fr.oustaloup(0.5, 0.1, 10.0, order=0), "order"),
        (lambda: fr.oustaloup(0.5, 0.1, 10.0, order=2.5), "order"),
        (lambda: fr.oustaloup(-2.0, 0.1, 10.0), "alpha"),
        (lambda: fr.matsuda(0.5, 10.0, 1.0), "w_high"),
        (lambda: fr.matsuda(0.5, 0.1, 10.0, order=0), "order"),
        (lambda: fr.matsuda(3.0, 0.1, 10.0), "alpha"),
        (lambda: fr.fractional_response(0.5, -1.0), "omega"),
    ],
)
def test_bad_inputs_raise_one_line_value_error(call, name):
    with pytest.raises(ValueError) as exc:
        call()
    msg = str(exc.value)
    assert msg.startswith(name) and "\n" not in msg
