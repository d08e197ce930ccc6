"""PID on the platform velocity."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._validate import check_nonneg, check_positive, check_real
from .._plants import Plant
from ._base import LinearController, with_settings
from ._force_law import compose_force_law, leaky_integrator

@dataclass(frozen=True)
class PIDSettings:
    """Settings of :func:`pid` (``pid(plant, PIDSettings(kp=3000))`` or ``kp=3000``).

    Attributes
    ----------
    kp, ki, kd : float, optional
        Gains on the platform velocity (N s/m), its leaky integral (N/m) and the filtered
        acceleration (kg), each ``>= 0``. Default (None), force actuator: 6000, 2e4, 2.0 on a
        rigid mount, 1800, 1.2e4, 0 with a compliant payload mount (the velocity loop then
        crosses over on the light platform alone and the delay caps ``kp`` near 2300; gain
        margin about 1.3); valve: 1000, 4000, 0.
    k_comp : float, optional
        Stiffness compensation (N/m), a real number; default (None) 0.6 (rigid mount) or 0.75
        (compliant mount) of the plant's static stiffness (force) or 0.8 of its rubber
        stiffness (valve; the gas stiffness is removed by the servo).
    leak_hz : float
        Integrator leak corner (Hz), ``> 0``.
    d_hz : float
        Derivative filter corner (Hz), ``> 0``.
    servo_hz : float
        Valve only: pressure servo bandwidth (Hz), ``> 0``.
    """

    kp: float | None = None
    ki: float | None = None
    kd: float | None = None
    k_comp: float | None = None
    leak_hz: float = 0.3
    d_hz: float = 60.0
    servo_hz: float = 25.0

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, check_nonneg(name, getattr(self, name)))
        if self.k_comp is not None:
            object.__setattr__(self, "k_comp", check_real("k_comp", self.k_comp))
        for name in ("leak_hz", "d_hz", "servo_hz"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name), unit="Hz"))


def pid(plant: Plant, kp: float | None = None, ki: float | None = None, kd: float | None = None,
        /, *, settings: PIDSettings | None = None, **overrides) -> LinearController:
    """PID on the platform's absolute velocity, plus a partial cancellation of the spring stiffness.

    ``F = -(kp v0 + ki x0 + kd a0_f) + k_comp z_hp``: proportional on velocity (skyhook
    damping), integral (a "sky spring" to the inertial frame, with ``x0`` the leaky integral
    of ``v0``), derivative (added inertia, ``a0_f`` the acceleration through a first-order
    filter at ``d_hz``), and a positive feedback of the high-passed relative displacement
    that removes part of the spring's stiffness (``k_comp`` below the smallest static
    stiffness on the operating grid keeps the spring stable).

    Parameters
    ----------
    plant : Plant
    kp, ki, kd : float, optional
        Gains (N s/m, N/m, kg) by position (None: the settings'); ``kp=`` ... are overrides of
        the fields of :class:`PIDSettings`, as the other fields.
    settings : PIDSettings, optional
        Default ``PIDSettings()``.
    **overrides
        Fields of :class:`PIDSettings` (``kp``, ``ki``, ``kd``, ``k_comp``, ``leak_hz``,
        ``d_hz``, ``servo_hz``).

    Returns
    -------
    LinearController
        Named ``'pid'``, its ``settings`` attribute the settings used.
    """
    overrides.update({k: v for k, v in (("kp", kp), ("ki", ki), ("kd", kd)) if v is not None})
    st = with_settings(PIDSettings, settings, overrides)
    force = plant.actuator.sealed  # a force in parallel with the spring (else through the pressure servo)
    light = force and plant.has_mount
    kp = ((1800.0 if light else 6000.0) if force else 1000.0) if st.kp is None else st.kp
    ki = ((1.2e4 if light else 2e4) if force else 4000.0) if st.ki is None else st.ki
    kd = ((0.0 if light else 2.0) if force else 0.0) if st.kd is None else st.kd
    k_comp = st.k_comp
    if k_comp is None:
        k_comp = (0.75 if light else 0.6) * plant.k_static if force else 0.8 * plant.k_rubber
    Ts = plant.Ts
    a, _ = leaky_integrator(Ts, st.leak_hz)
    ad = math.exp(-2 * math.pi * st.d_hz * Ts)
    ah = math.exp(-2 * math.pi * 0.5 * Ts)  # high-pass of z at 0.5 Hz: z_hp = z - zl
    # states: v (leaky int of a0), x (leaky int of v), af (filtered a0), zl (low-passed z)
    A1 = np.array([[a, 0, 0, 0], [Ts * a, a, 0, 0], [0, 0, ad, 0], [0, 0, 0, ah]])
    B1 = np.array([[Ts, 0, 0, 0], [Ts * Ts, 0, 0, 0], [1 - ad, 0, 0, 0], [0, 0, 1 - ah, 0]])
    # outputs from the updated states (x+ = A x + B y) to use the newest sample
    Cx = np.array([[-kp, -ki, -kd, -k_comp]])
    Dx = np.array([[0, 0, k_comp, 0]])
    C1 = Cx @ A1
    D1 = Cx @ B1 + Dx
    ctl = compose_force_law(plant, A1, B1, C1, D1, "pid", st.servo_hz)
    ctl.settings = st
    return ctl


pid.Settings = PIDSettings
