"""The linear closed loop: a plant's linear design model with a linear controller (private module).

:func:`linear_loop` builds the discrete closed loop of the linearised plant (truth filter,
delay) and a controller's ``linear_system()``; :func:`closed_loop_poles`, :func:`linear_loop_decays` and
:func:`linear_transmissibility` analyse it. Controller design (H-infinity's verification)
uses these; the nonlinear evaluation is :mod:`pneustudy.active._evaluate`.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .._validate import check_array
from ._design_model import design_model
from ._plants import Plant


def controller_matrices(controller: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A linear controller's ``linear_system()`` as arrays of fixed shapes.

    Parameters
    ----------
    controller : Controller
        Must provide ``linear_system()`` returning ``(A, B, C, D)``.

    Returns
    -------
    A, B, C, D : numpy.ndarray
        Shapes ``(n, n)``, ``(n, 4)``, ``(1, n)``, ``(1, 4)`` on ``y = [a0, ai, z, p - P_eq]``
        (``n = 0`` for a static gain).
    """
    sysc = getattr(controller, "linear_system", None)
    lin = sysc() if callable(sysc) else None
    if lin is None:
        raise ValueError(f"controller: {getattr(controller, 'name', controller)!r} has no linear_system()")
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.asarray(mat, float)) for mat in lin)
    nc = Ac.shape[0] if Ac.size else 0
    return Ac.reshape(nc, nc), Bc.reshape(nc, 4), Cc.reshape(1, nc), Dc.reshape(1, 4)


def linear_loop(plant: Plant, controller: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Discrete closed loop of the linearised plant (truth filter, delay) and a linear controller.

    Parameters
    ----------
    plant : Plant
    controller : Controller
        Must provide ``linear_system()`` (all built-in causal controllers do; MPC gives its
        unconstrained law, NMPC a finite-difference linearisation).

    Returns
    -------
    A : numpy.ndarray
        Closed-loop state matrix (its eigenvalues are the closed-loop poles).
    G : numpy.ndarray
        Input column of the bogie acceleration (zero-order hold).
    c_v0, c_vi : numpy.ndarray
        Output rows of the platform and the bogie velocity.
    """
    if plant.sensors.delay_steps not in (0, 1):
        raise ValueError("plant: the linear loop supports delay_steps 0 or 1")
    Ac, Bc, Cc, Dc = controller_matrices(controller)
    nc = Ac.shape[0]
    m = design_model(plant, order=plant.truth_order, band=plant.truth_band, leak_hz=1e-3)
    npl = m.nx  # plant states incl. vi and uprev
    Cy = np.vstack([m.out["a0"], np.zeros(npl), m.out["z"], m.out["p"]])
    Dy = np.array([0.0, 1.0, 0.0, 0.0])  # the ai measurement
    n = npl + nc
    A = np.zeros((n, n))
    G = np.zeros(n)
    # u = Cc xc + Dc (Cy x + Dy ai)
    Ku = np.hstack([Dc @ Cy, Cc])[0]
    ku_ai = float((Dc @ Dy)[0])
    A[:npl, :npl] = m.A
    A[:npl] += np.outer(m.B[:, 0], Ku)
    G[:npl] = m.G[:, 0] + m.B[:, 0] * ku_ai
    if nc:
        A[npl:, :npl] = Bc @ Cy
        A[npl:, npl:] = Ac
        G[npl:] = Bc @ Dy
    c_v0 = np.zeros(n)
    c_vi = np.zeros(n)
    c_v0[:npl] = m.out["v0"]
    c_vi[:npl] = m.out["vi"]
    return A, G, c_v0, c_vi


def closed_loop_poles(plant: Plant, controller: Any) -> np.ndarray:
    """Eigenvalues (z-plane) of the linear closed loop; stable iff all ``|p| < 1``.

    Parameters
    ----------
    plant : Plant
    controller : Controller
    """
    A = linear_loop(plant, controller)[0]
    return np.linalg.eigvals(A)


#: Largest pole radius (z-plane) of a linear closed loop that counts as decaying
#: (:func:`linear_loop_decays`); the plant's slowest built-in pole, the bogie-velocity leak of
#: the design model, is at ``1 - 6e-6`` for 1 kHz sampling.
POLE_RADIUS_MAX = 1.0 - 1e-9
#: Pole radius above which a mode of the linear closed loop grows (:func:`linear_loop_decays`).
POLE_RADIUS_UNSTABLE = 1.0 + 1e-6


def linear_loop_decays(plant: Plant, controller: Any) -> bool:
    """Whether every mode of the linear closed loop that the run can excite decays.

    A pole outside the unit circle by more than ``POLE_RADIUS_UNSTABLE - 1`` always counts (a
    growing mode; its reachability is not tested, for a stiff loop its left eigenvector is too
    ill-conditioned to tell). A pole on the circle (radius above ``POLE_RADIUS_MAX``) counts if
    its mode is reachable from the bogie acceleration or from the controller's measurements
    (their noise enters through the controller); a mode no input reaches keeps its rest value
    (the valve chamber's gas mass under the passive controller: a pole at exactly 1 that
    nothing drives). True also when the loop cannot be formed (a
    controller without ``linear_system()``, a delay the linear loop does not model): the
    nonlinear run's steady-state test then judges alone.

    Parameters
    ----------
    plant : Plant
    controller : controller or callable

    Returns
    -------
    bool
        False if a pole of :func:`closed_loop_poles` has radius above ``POLE_RADIUS_UNSTABLE``
        (an unstable loop) or a reachable one above ``POLE_RADIUS_MAX`` (an undamped loop).
    """
    import scipy.linalg

    if not callable(getattr(controller, "linear_system", None)):
        return True
    try:
        A, G, _, _ = linear_loop(plant, controller)
        _, Bc, _, Dc = controller_matrices(controller)
    except ValueError:  # no linear form (an MPC's constrained law, the delay)
        return True
    m = design_model(plant, order=plant.truth_order, band=plant.truth_band, leak_hz=1e-3)
    inputs = np.zeros((A.shape[0], 5))  # the bogie acceleration, the four measured channels
    inputs[:, 0] = G
    inputs[:m.nx, 1:] = np.outer(m.B[:, 0], Dc[0])
    inputs[m.nx:, 1:] = Bc
    lam, W = scipy.linalg.eig(A, left=True, right=False)
    scale = np.linalg.norm(inputs, axis=0)
    scale[scale == 0] = 1.0
    if np.any(np.abs(lam) > POLE_RADIUS_UNSTABLE):
        return False
    for i in np.nonzero(np.abs(lam) > POLE_RADIUS_MAX)[0]:
        w = W[:, i] / np.linalg.norm(W[:, i])
        if np.max(np.abs(w.conj() @ inputs) / scale) > 1e-9:
            return False
    return True


def linear_transmissibility(plant: Plant, controller: Any, freqs_hz: Sequence[float] | float) -> np.ndarray:
    """``|T|`` of the linear closed loop (ratio): ``|H_v0 / H_vi|`` at ``z = exp(j w Ts)``.

    ``H_v0`` and ``H_vi`` are the discrete responses of the platform and the bogie velocity to
    the bogie acceleration (zero-order hold). Use it to tune; :func:`evaluate` verifies on
    the nonlinear plant.

    Parameters
    ----------
    plant : Plant
    controller : Controller
    freqs_hz : array_like
    """
    f = check_array("freqs_hz", freqs_hz, positive=True)
    A, G, c0, ci = linear_loop(plant, controller)
    n = A.shape[0]
    out = np.empty(len(f))
    I = np.eye(n)
    for i, fi in enumerate(f):
        zz = np.exp(1j * 2 * math.pi * fi * plant.Ts)
        x = np.linalg.solve(zz * I - A, G)
        out[i] = abs((c0 @ x) / (ci @ x))
    return out
