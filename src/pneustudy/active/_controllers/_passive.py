"""The passive spring (no actuation) and the valve's slow pressure hold."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._validate import check_positive
from .._plants import Plant
from ._base import LinearController, with_settings

@dataclass(frozen=True)
class PassiveSettings:
    """Settings of :class:`Passive`: none (``u = 0`` has no parameter); taken so that every
    built-in controller is made the same way (``make_controller(name, plant, settings=...)``).
    """


class Passive(LinearController):
    """No actuation: ``u = 0`` (the valve stays shut, the voice coil idle): the passive spring.

    Parameters
    ----------
    plant : Plant
    settings : PassiveSettings, optional
        Default ``PassiveSettings()`` (it has no fields).
    """

    Settings = PassiveSettings

    def __init__(self, plant: Plant, settings: PassiveSettings | None = None) -> None:
        super().__init__(plant, np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)), np.zeros((1, 4)),
                         name="passive")
        self.settings = with_settings(PassiveSettings, settings)


def pressure_hold(plant: Plant, bandwidth_hz: float = 0.5) -> LinearController:
    """Valve: a slow proportional loop that holds the chamber at its static (tared) pressure.

    ``mdot = -(V_eq / (lambda R T)) 2 pi f_p (P - P_0)``: the chamber pressure returns to
    ``P_0`` with the time constant ``1 / (2 pi f_p)``, which keeps the mean pressure (and
    the platform's height) from drifting when the valve's capacity clips the flow
    asymmetrically; well above ``f_p`` the sealed spring is unchanged.

    Parameters
    ----------
    plant : Plant
        Valve plant.
    bandwidth_hz : float
        ``f_p`` (Hz).
    """
    if plant.actuator.sealed:
        raise ValueError(f"plant: pressure_hold needs an actuator that drives the chamber pressure (the valve), "
                         f"not {plant.actuator.name!r}")
    kp = 2 * math.pi * check_positive("bandwidth_hz", bandwidth_hz, unit="Hz") / plant.gas_gain
    return LinearController(plant, np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)),
                            np.array([[0.0, 0.0, 0.0, -kp]]), name="pressure_hold")
