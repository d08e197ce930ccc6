"""Skyhook damping: a force proportional to the absolute platform velocity."""

from __future__ import annotations


import numpy as np

from ..._validate import check_nonneg, check_positive
from .._plants import Plant
from ._base import LinearController
from ._force_law import compose_force_law, leaky_integrator

def skyhook(plant: Plant, c: float | None = None, *, leak_hz: float = 0.3, servo_hz: float = 25.0
            ) -> LinearController:
    """Skyhook damping ``F = -c v0`` with ``v0`` the leaky integral of the measured acceleration.

    Karnopp's skyhook: a damper to an inertial reference. The absolute velocity is not
    measurable, so ``v0`` is integrated from the platform accelerometer with a leak at
    ``leak_hz`` (a high-pass; 0.3 Hz costs 17 degrees of phase at 1 Hz). For the valve the
    force demand goes through a pressure servo of bandwidth ``servo_hz``.

    Parameters
    ----------
    plant : Plant
    c : float, optional
        Skyhook gain (N s/m); default 7000 (force) or 1200 (valve), chosen for a phase
        margin of about 35 degrees with the one-sample delay (force) or the 5 ms valve lag.
        With a compliant payload mount the force loop crosses over on the light platform
        alone (``plant.m``): the default force gain is then 1500 (gain margin about 1.6; the
        loop goes unstable near 2300).
    leak_hz : float
        Corner of the integrator leak (Hz).
    servo_hz : float
        Valve only: bandwidth of the pressure servo (Hz).
    """
    if c is None:
        c = (1500.0 if plant.has_mount else 7000.0) if plant.actuator.sealed else 1200.0
    else:
        c = check_nonneg("c", c, unit="N*s/m")
    a, b = leaky_integrator(plant.Ts, check_positive("leak_hz", leak_hz, unit="Hz"))
    # v+ = a v + Ts a0 ; F = -c (a v + Ts a0) (uses the newest sample)
    A1 = np.array([[a]])
    B1 = np.array([[b, 0.0, 0.0, 0.0]])
    C1 = np.array([[-c * a]])
    D1 = np.array([[-c * b, 0.0, 0.0, 0.0]])
    ctl = compose_force_law(plant, A1, B1, C1, D1, "skyhook", servo_hz)
    return ctl
