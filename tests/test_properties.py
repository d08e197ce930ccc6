"""Property-based tests (hypothesis) on the linear model, for all inputs in physical ranges."""

import math

import numpy as np
from hypothesis import given, settings, strategies as st

from pneustudy import linear, params, spring

BASE = params.load("baseline")


def _set(mass, pressure_bar, alpha, b, eps2):
    return BASE.operating_point(mass_kg=mass, pressure_bar=pressure_bar, eps2=eps2).with_values(
        {"rubber.alpha": alpha, "rubber.b": b})


@settings(max_examples=60, deadline=None)
@given(mass=st.floats(1.0, 100.0), pb=st.floats(1.05, 5.0), alpha=st.floats(0.05, 1.95),
       b=st.floats(0.0, 200.0), eps2=st.floats(0.1, 0.9))
def test_T_tends_to_one_at_low_frequency(mass, pb, alpha, b, eps2):
    p = _set(mass, pb, alpha, b, eps2)
    fn = spring.natural_frequency(p)
    T = linear.transmissibility(p, [1e-4 * fn])[0]
    assert abs(T - 1.0) < 1e-3


@settings(max_examples=60, deadline=None)
@given(mass=st.floats(1.0, 100.0), pb=st.floats(1.05, 5.0), eps2=st.floats(0.1, 0.9),
       ratio=st.floats(1.45, 50.0))
def test_undamped_T_below_one_above_sqrt2_fn(mass, pb, eps2, ratio):
    p = _set(mass, pb, 0.5, 0.0, eps2)
    fn = spring.natural_frequency(p)
    T = linear.transmissibility(p, [ratio * fn])[0]
    assert T < 1.0
    assert math.isclose(T, 1.0 / abs(1.0 - ratio**2), rel_tol=1e-9)


@settings(max_examples=40, deadline=None)
@given(mass=st.floats(1.0, 100.0), pb=st.floats(1.05, 5.0), alpha=st.floats(0.05, 1.95), b=st.floats(0.0, 200.0))
def test_crossing_frequency_is_where_T_equals_one(mass, pb, alpha, b):
    p = _set(mass, pb, alpha, b, 0.5)
    fc = linear.crossing_frequency_hz(p, f_lo=1e-3, f_hi=1e5)
    T_lo, T_hi = linear.transmissibility(p, [fc * 0.999, fc * 1.001])
    assert T_lo > 1.0 > T_hi


@settings(max_examples=40, deadline=None)
@given(alpha=st.floats(0.05, 0.95), b=st.floats(0.1, 500.0), w=st.floats(0.1, 1e4))
def test_fractional_element_dissipates(alpha, b, w):
    """Energy dissipated per cycle pi * Im(k) * X^2 >= 0 for 0 < a < 1 (loss tangent >= 0)."""
    k = spring.fractional_kv(1e4, b, alpha, w)
    assert k.imag >= 0 and spring.loss_tangent(1e4, b, alpha, w) >= 0
