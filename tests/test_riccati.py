"""The Riccati solver behind every LQR and Kalman design: accurate, judged by its residual, CPU-independent."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pneustudy import active, params
from pneustudy.active import _riccati
from pneustudy.active._riccati import RESIDUAL_TOL, RiccatiError, solve_dare


def _scalar_dare(a, b, q, r):
    """Positive root of b^2 x^2 + (r (1 - a^2) - q b^2) x - q r = 0."""
    c1 = r * (1 - a * a) - q * b * b
    return (-c1 + np.sqrt(c1 * c1 + 4 * b * b * q * r)) / (2 * b * b)


@pytest.mark.parametrize("a, b, q, r", [(0.5, 1.0, 1.0, 1.0), (1.0, 0.1, 2.0, 0.3),
                                        (1.2, 2.0, 1e-3, 5.0), (-0.99, 1e-2, 1.0, 1e-4)])
def test_scalar_equation_against_closed_form(a, b, q, r):
    sol = solve_dare([[a]], [[b]], [[q]], [[r]])
    assert sol.X[0, 0] == pytest.approx(_scalar_dare(a, b, q, r), rel=1e-10)
    assert sol.residual <= RESIDUAL_TOL and sol.radius < 1.0
    assert sol.K[0, 0] == pytest.approx(b * sol.X[0, 0] * a / (r + b * b * sol.X[0, 0]), rel=1e-10)


def test_random_systems_residual_and_stability():
    rng = np.random.default_rng(7)
    for _ in range(20):
        n, m = rng.integers(2, 7), rng.integers(1, 3)
        A = rng.normal(size=(n, n)) / np.sqrt(n) * 1.3
        B = rng.normal(size=(n, m))
        G = rng.normal(size=(n, n))
        Q = G @ G.T + 1e-3 * np.eye(n)
        R = np.eye(m) * rng.uniform(0.1, 10)
        sol = solve_dare(A, B, Q, R)
        assert _riccati.residual(A, B, Q, R, sol.X) == pytest.approx(sol.residual)
        assert sol.residual <= RESIDUAL_TOL
        assert np.abs(np.linalg.eigvals(A - B @ sol.K)).max() < 1.0
        assert np.allclose(sol.X, sol.X.T)


def test_cross_weight_equals_the_completed_square():
    """With S, the equation equals the one without S on A - B R^-1 S', Q - S R^-1 S'."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4)) * 0.5
    B = rng.normal(size=(4, 1))
    Q = np.eye(4)
    R = np.array([[2.0]])
    S = 0.1 * rng.normal(size=(4, 1))
    with_s = solve_dare(A, B, Q, R, S)
    A2 = A - B @ np.linalg.solve(R, S.T)
    Q2 = Q - S @ np.linalg.solve(R, S.T)
    without = solve_dare(A2, B, Q2, R)
    assert np.allclose(with_s.X, without.X, rtol=1e-9, atol=1e-12)


def test_falls_back_when_a_solver_fails(monkeypatch):
    real = _riccati._solve_with

    def broken(method, *args):
        if method == "scipy-balanced":
            raise np.linalg.LinAlgError("forced")
        return real(method, *args)

    monkeypatch.setattr(_riccati, "_solve_with", broken)
    sol = solve_dare([[0.9]], [[1.0]], [[1.0]], [[1.0]])
    assert sol.method == "slycot"
    assert sol.tried[0].startswith("scipy-balanced: LinAlgError")


def test_inaccurate_answer_is_refused(monkeypatch):
    """An answer that fails the residual test is not used, even when no solver raised."""
    monkeypatch.setattr(_riccati, "_solve_with", lambda method, A, B, Q, R, S: np.eye(A.shape[0]) * 3.0)
    with pytest.raises(RiccatiError, match=r"my design: no accurate .*scipy-balanced: residual"):
        solve_dare([[0.9]], [[1.0]], [[1.0]], [[1.0]], design="my design")


def test_unstabilisable_equation_names_the_design():
    # a mode at 2 that the input does not reach: no stabilising solution exists
    A = np.diag([2.0, 0.5])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(RiccatiError, match="LQR of the test") as err:
        solve_dare(A, B, np.eye(2), np.eye(1), design="LQR of the test")
    assert "reached by the input" in str(err.value)


@pytest.mark.parametrize("set_name", params.available())
@pytest.mark.parametrize("actuator", ["force", "valve"])
def test_builtin_designs_are_accurate_on_every_set(set_name, actuator, monkeypatch):
    """The valve Kalman filter that slycot flagged on Haswell/Zen kernels: every set, both actuators."""
    seen = []
    real = _riccati.solve_dare

    def spy(*args, **kwargs):
        sol = real(*args, **kwargs)
        seen.append(sol)
        return sol

    import pneustudy.active._controllers._design as ctl

    monkeypatch.setattr(ctl, "solve_dare", spy)
    plant = active.make_plant(actuator, mass_kg=10, pressure_bar=1.2, params=set_name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        active.make_controller("lqr", plant)
    assert len(seen) == 2  # the filter and the regulator
    for sol in seen:
        assert sol.residual <= RESIDUAL_TOL and sol.radius < 1.0
