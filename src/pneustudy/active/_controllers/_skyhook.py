"""Skyhook damping: a force proportional to the absolute platform velocity."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._validate import check_nonneg, check_positive
from .._plants import Plant
from ._base import LinearController, with_settings
from ._force_law import compose_force_law, leaky_integrator

@dataclass(frozen=True)
class SkyhookSettings:
    """Settings of :func:`skyhook` (``skyhook(plant, SkyhookSettings(c=5000))`` or ``c=5000``).

    Attributes
    ----------
    c : float, optional
        Skyhook gain (N s/m), ``>= 0``; default (None) 7000 (force actuator), 1500 (force
        actuator, compliant payload mount) or 1200 (valve).
    leak_hz : float
        Corner of the velocity integrator's leak (Hz), ``> 0``.
    servo_hz : float
        Valve only: bandwidth of the pressure servo (Hz), ``> 0``.
    """

    c: float | None = None
    leak_hz: float = 0.3
    servo_hz: float = 25.0

    def __post_init__(self) -> None:
        if self.c is not None:
            object.__setattr__(self, "c", check_nonneg("c", self.c, unit="N*s/m"))
        object.__setattr__(self, "leak_hz", check_positive("leak_hz", self.leak_hz, unit="Hz"))
        object.__setattr__(self, "servo_hz", check_positive("servo_hz", self.servo_hz, unit="Hz"))


def skyhook(plant: Plant, c: float | None = None, /, *, settings: SkyhookSettings | None = None,
            **overrides) -> LinearController:
    """Skyhook damping ``F = -c v0`` with ``v0`` the leaky integral of the measured acceleration.

    Karnopp's skyhook: a damper to an inertial reference. The absolute velocity is not
    measurable, so ``v0`` is integrated from the platform accelerometer with a leak at
    ``leak_hz`` (a high-pass; 0.3 Hz costs 17 degrees of phase at 1 Hz). For the valve the
    force demand goes through a pressure servo of bandwidth ``servo_hz``. The default force
    gain is chosen for a phase margin of about 35 degrees with the one-sample delay (force)
    or the 5 ms valve lag; with a compliant payload mount the force loop crosses over on the
    light platform alone (``plant.m``), hence its lower default (gain margin about 1.6; the
    loop goes unstable near 2300 N s/m).

    Parameters
    ----------
    plant : Plant
    c : float, optional
        Skyhook gain (N s/m) by position (None: the settings'); ``c=`` is an override of the
        field ``c`` of :class:`SkyhookSettings`, as the other fields.
    settings : SkyhookSettings, optional
        Default ``SkyhookSettings()``.
    **overrides
        Fields of :class:`SkyhookSettings` (``c``, ``leak_hz``, ``servo_hz``).

    Returns
    -------
    LinearController
        Named ``'skyhook'``, its ``settings`` attribute the settings used.
    """
    if c is not None:
        overrides["c"] = c
    st = with_settings(SkyhookSettings, settings, overrides)
    c = st.c
    if c is None:
        c = (1500.0 if plant.has_mount else 7000.0) if plant.actuator.sealed else 1200.0
    a, b = leaky_integrator(plant.Ts, st.leak_hz)
    # v+ = a v + Ts a0 ; F = -c (a v + Ts a0) (uses the newest sample)
    A1 = np.array([[a]])
    B1 = np.array([[b, 0.0, 0.0, 0.0]])
    C1 = np.array([[-c * a]])
    D1 = np.array([[-c * b, 0.0, 0.0, 0.0]])
    ctl = compose_force_law(plant, A1, B1, C1, D1, "skyhook", st.servo_hz)
    ctl.settings = st
    return ctl


skyhook.Settings = SkyhookSettings
