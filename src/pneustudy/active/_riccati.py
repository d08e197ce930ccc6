"""Discrete algebraic Riccati equations solved so that the answer does not depend on the CPU.

The design models of the active plants have modes on or next to the unit circle (the gas-mass
integrator of the valve plant at exactly 1, the bogie-velocity leak, slow fractional states) and
states whose scales span many decades. On such equations the Schur solvers disagree with each
other, and one of them (slycot ``sg02ad``, through ``control.dare``/``dlqr``/``dlqe``) flags its
own answer as inaccurate on some OpenBLAS kernels (Haswell, Zen) and not on others (Sandybridge,
Prescott). A warning is no measure of accuracy; the residual is. :func:`solve_dare`

- solves the equation on the (already scaled) matrices with scipy's balanced solver, then slycot,
  then scipy's unbalanced solver, in that order, stopping at the first that is accurate;
- judges each answer by its relative residual (:data:`RESIDUAL_TOL`), its symmetry and
  semi-definiteness, and by the closed-loop spectral radius (< 1);
- and, when none is accurate, raises :class:`RiccatiError` naming the design and what to change.

For a Kalman filter the equation is the dual one: ``solve_dare(A.T, C.T, Q, R)``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg

#: Largest accepted relative residual ``||F(X)|| / max(||X||, ||Q||)`` of the Riccati equation.
#: The accurate solvers reach 1e-12 - 1e-10 on the built-in designs under every kernel; slycot's
#: answers that it flags as inaccurate sit at 1e-8 - 5e-8 or fail outright.
RESIDUAL_TOL = 1e-7

#: The order in which the solvers are tried.
METHODS = ("scipy-balanced", "slycot", "scipy")


class RiccatiError(ArithmeticError):
    """No solver produced an accurate, stabilising solution of a design's Riccati equation."""


@dataclass(frozen=True)
class RiccatiSolution:
    """An accepted solution of ``X = A'XA - (A'XB + S)(R + B'XB)^-1(B'XA + S') + Q``.

    Attributes
    ----------
    X : numpy.ndarray
        The stabilising solution (symmetric).
    K : numpy.ndarray
        The gain ``(R + B'XB)^-1 (B'XA + S')``; ``A - B K`` is the closed loop.
    method : str
        The solver that produced it (one of :data:`METHODS`).
    residual : float
        Its relative residual.
    radius : float
        Spectral radius of ``A - B K``.
    tried : tuple of str
        One line per solver tried, with its residual or its error.
    """

    X: np.ndarray
    K: np.ndarray
    method: str
    residual: float
    radius: float
    tried: tuple[str, ...]


def residual(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, X: np.ndarray,
             S: np.ndarray | None = None) -> float:
    """Relative residual of the discrete Riccati equation at ``X``.

    Parameters
    ----------
    A, B, Q, R : numpy.ndarray
        The equation's matrices (``n x n``, ``n x m``, ``n x n``, ``m x m``).
    X : numpy.ndarray
        A candidate solution.
    S : numpy.ndarray, optional
        Cross weight (``n x m``); zero when omitted.

    Returns
    -------
    float
        ``||A'XA - X - (A'XB + S)(R + B'XB)^-1(B'XA + S') + Q||_F / max(||X||_F, ||Q||_F)``.
    """
    S = np.zeros_like(B) if S is None else S
    AXB = A.T @ X @ B + S
    F = A.T @ X @ A - X - AXB @ np.linalg.solve(R + B.T @ X @ B, AXB.T) + Q
    scale = max(np.linalg.norm(X), np.linalg.norm(Q), np.finfo(float).tiny)
    return float(np.linalg.norm(F) / scale)


def _solve_with(method: str, A, B, Q, R, S):
    if method == "slycot":
        from slycot import sg02ad

        n, m = B.shape
        Sm = np.zeros((n, m)) if S is None else S
        with warnings.catch_warnings():
            # sg02ad's own accuracy flag is replaced by the residual check below
            warnings.simplefilter("ignore")
            out = sg02ad("D", "B", "N", "U", "N", "N", "S", "R", n, m, 0, A, np.eye(n), B, Q, R, Sm)
        return out[1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
        return scipy.linalg.solve_discrete_are(A, B, Q, R, s=S, balanced=(method == "scipy-balanced"))


def solve_dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
               S: np.ndarray | None = None, *, design: str = "design",
               tol: float = RESIDUAL_TOL) -> RiccatiSolution:
    """Solve a discrete Riccati equation with the first solver whose answer is accurate.

    Parameters
    ----------
    A, B, Q, R : numpy.ndarray
        ``X = A'XA - (A'XB + S)(R + B'XB)^-1(B'XA + S') + Q``; for an estimator pass the
        dual ``(A', C', Q_noise, R_noise)``. Scale the states to order one first.
    S : numpy.ndarray, optional
        Cross weight (``n x m``).
    design : str
        Name of the design, used in the error message.
    tol : float
        Largest accepted relative residual.

    Returns
    -------
    RiccatiSolution

    Raises
    ------
    RiccatiError
        When no solver gives a symmetric, semi-definite, stabilising solution with a residual
        below ``tol``; the message names the design, each solver's outcome and what to change.
    """
    A, B, Q, R = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, Q, R))
    S = None if S is None else np.atleast_2d(np.asarray(S, dtype=float))
    tried = []
    for method in METHODS:
        try:
            X = np.asarray(_solve_with(method, A, B, Q, R, S), dtype=float)
        except Exception as exc:  # noqa: BLE001 - every solver failure is recorded and judged alike
            tried.append(f"{method}: {type(exc).__name__}")
            continue
        if not np.all(np.isfinite(X)):
            tried.append(f"{method}: not finite")
            continue
        X = 0.5 * (X + X.T)
        res = residual(A, B, Q, R, X, S)
        Sm = np.zeros_like(B) if S is None else S
        K = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + Sm.T)
        radius = float(np.abs(np.linalg.eigvals(A - B @ K)).max())
        psd = np.linalg.eigvalsh(X).min() >= -1e-9 * max(np.linalg.norm(X), 1.0)
        tried.append(f"{method}: residual {res:.1e}, closed-loop radius {radius:.9f}")
        if res <= tol and radius < 1.0 and psd:
            return RiccatiSolution(X, K, method, res, radius, tuple(tried))
    raise RiccatiError(
        f"{design}: no accurate stabilising Riccati solution ({'; '.join(tried)}; tolerance {tol:.0e}); "
        "check that every mode on or outside the unit circle is reached by the input (LQR) or seen "
        "by the measurements (Kalman filter), raise the smallest weights or noise intensities, or "
        "remove the modes the design cannot affect")
