"""Mechanisms beyond the paper's rig, in the frequency domain: candidate explanations of Table 2.

Each function gives the transmissibility ``T(f)`` of one operating point (a
:class:`~pneustudy.params.ParameterSet` after ``operating_point``) with one mechanism added
to the linearised rig of :mod:`pneustudy.linear` (its complex stiffness
:func:`pneustudy.linear.k_eff`, which includes ``rig.support_stiffness``):

* :func:`coupled_mass_transmissibility` - only a fraction ``c`` of the payload moves with the
  platform: moving mass ``platform_mass + c * payload``;
* :func:`parallel_path_transmissibility` - a viscous flanking path bogie-platform, ``j w c_par``
  added to ``k_eff``;
* :func:`measurement_floor` - an additive floor uncorrelated with the motion (sensor noise,
  cross-talk), ``T_meas = sqrt(T^2 + (T_fl40 (f / 40 Hz)^-beta)^2)``;
* :func:`relative_friction_transmissibility` - Coulomb friction ``F = 2 mu m0 g`` of the two
  bearings on the *relative* velocity, by its describing function (equivalent dashpot
  ``4 F / (pi w Z)`` at relative amplitude ``Z``, a fixed point).

The paper's rig itself (mass, springs, payload mount) is :mod:`pneustudy.linear`; the studies
that fit these mechanisms to Table 2 are :mod:`pneustudy.studies.table2`.
"""

from __future__ import annotations

import math

import numpy as np

from . import linear, units
from .params import ParameterSet

__all__ = ["transmissibility_of", "coupled_mass_transmissibility", "parallel_path_transmissibility",
           "measurement_floor", "relative_friction_transmissibility"]


def transmissibility_of(K: np.ndarray, m: float, w: np.ndarray) -> np.ndarray:
    """``|K / (K - m w^2)|``: a mass ``m`` on the complex stiffness ``K(jw)``, base-driven.

    Parameters
    ----------
    K : array of complex
        Complex stiffness at ``w`` (N/m).
    m : float
        Moving mass (kg).
    w : array
        Angular frequency (rad/s).

    Returns
    -------
    numpy.ndarray
    """
    return np.abs(linear.mass_transfer(K, m, 1j * w))


def _w(freq_hz) -> np.ndarray:
    return 2.0 * math.pi * np.atleast_1d(np.asarray(freq_hz, dtype=float))


def coupled_mass_transmissibility(p: ParameterSet, freq_hz, coupling: float) -> np.ndarray:
    """T with the moving mass ``platform_mass + coupling * payload``.

    Parameters
    ----------
    p : ParameterSet
        Operating point.
    freq_hz : float or array
        Frequencies (Hz).
    coupling : float
        Fraction ``c`` of the payload that moves with the platform, in [0, 1].

    Returns
    -------
    numpy.ndarray
    """
    w = _w(freq_hz)
    return transmissibility_of(linear.k_eff(p, w), p.rig.platform_mass + coupling * p.rig.payload, w)


def parallel_path_transmissibility(p: ParameterSet, freq_hz, c_par: float) -> np.ndarray:
    """T with a parallel viscous path ``j w c_par`` between bogie and platform.

    Parameters
    ----------
    p : ParameterSet
        Operating point.
    freq_hz : float or array
        Frequencies (Hz).
    c_par : float
        Dashpot (N s/m), >= 0.

    Returns
    -------
    numpy.ndarray
    """
    w = _w(freq_hz)
    return transmissibility_of(linear.k_eff(p, w) + 1j * w * c_par, p.rig.moving_mass, w)


def measurement_floor(T: np.ndarray, freq_hz, t40: float, beta: float) -> np.ndarray:
    """``sqrt(T^2 + (t40 (f / 40 Hz)^-beta)^2)``: a floor uncorrelated with the motion.

    Parameters
    ----------
    T : array
        True transmissibility (ratio) at ``freq_hz``.
    freq_hz : float or array
        Frequencies (Hz).
    t40 : float
        Floor at 40 Hz (ratio).
    beta : float
        The floor falls as ``f^-beta``.

    Returns
    -------
    numpy.ndarray
    """
    f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    return np.sqrt(np.asarray(T, float) ** 2 + (t40 * (f / 40.0) ** (-beta)) ** 2)


def relative_friction_transmissibility(p: ParameterSet, freq_hz, mu: float, amplitude) -> np.ndarray:
    """Describing-function T with Coulomb friction on the relative velocity.

    ``m X0'' = -K (X0 - Xi) - F sign(X0' - Xi')``, ``F = 2 mu m0 g``; friction replaced by the
    equivalent dashpot ``c_eq = 4 F / (pi w Z)`` at the relative amplitude ``Z``:
    ``Z = m w^2 Y / |K + j w c_eq - m w^2|``, iterated to a fixed point (damped, 200 steps).

    Parameters
    ----------
    p : ParameterSet
        Operating point (moving mass ``p.rig.moving_mass``, payload ``m0 = p.rig.payload``).
    freq_hz : float or array
        Frequencies (Hz).
    mu : float
        Bearing friction coefficient.
    amplitude : float or array
        Bogie displacement amplitude ``Y`` (m) at each frequency.

    Returns
    -------
    numpy.ndarray
    """
    w = _w(freq_hz)
    m = p.rig.moving_mass
    K = linear.k_eff(p, w)
    Y = np.broadcast_to(np.asarray(amplitude, dtype=float), w.shape)
    F = 2.0 * mu * p.rig.payload * units.G
    Z = m * w**2 * Y / np.abs(K - m * w**2)
    for _ in range(200):
        ceq = 4.0 * F / (math.pi * w * np.maximum(Z, 1e-12))
        Kt = K + 1j * w * ceq
        Zn = m * w**2 * Y / np.abs(Kt - m * w**2)
        if np.allclose(Zn, Z, rtol=1e-10, atol=0):
            Z = Zn
            break
        Z = 0.5 * (Z + Zn)
    Kt = K + 1j * w * 4.0 * F / (math.pi * w * np.maximum(Z, 1e-12))
    return transmissibility_of(Kt, m, w)
