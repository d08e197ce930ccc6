"""Force laws through the actuator: the leaky integrator, the valve pressure servo, composition."""

from __future__ import annotations

import math

import numpy as np

from .._plants import Plant
from ._base import LinearController

def leaky_integrator(Ts: float, leak_hz: float) -> tuple[float, float]:
    """``v+ = a v + Ts x`` (Euler) with ``a = exp(-2 pi leak_hz Ts)``."""
    return math.exp(-2 * math.pi * leak_hz * Ts), Ts


def pressure_servo(plant: Plant, bandwidth_hz: float, zdot_hz: float):
    """Discrete servo from ``[y, F*]`` to the valve flow command for a force demand ``F*``.

    ``mdot = (V_eq / (lambda R T)) omega_p (P* - P) + (P_eq V_slope / (R T)) z'_f``: a
    proportional pressure loop of bandwidth ``omega_p`` on the pressure that makes the gas
    force equal ``F*`` (``P* = P_eq + F* / (n A_ef)``), plus the flow that keeps the
    pressure constant while the volume changes (it cancels the gas stiffness); ``z'_f`` is
    the rate of the measured ``z`` through a first-order filter at ``zdot_hz``.

    Returns ``(A, B, C, D)`` with 5 inputs ``[a0, ai, z, dp, F*]``.
    """
    Ts = plant.Ts
    wp = 2 * math.pi * bandwidth_hz
    gain = plant.gas_gain  # lambda R T / V_eq (the rig's)
    kp = wp / gain
    kv = plant.lam * plant.P_eq * plant.V_slope / plant.V_eq / gain
    # filtered derivative: zf+ = a zf + (1-a) z ; z'_f = (z - zf) * (1 - a) / Ts ... use a
    # first-order "dirty derivative": d = wd (z - zf), zf+ = zf + Ts wd (z - zf) (stable for wd Ts < 2)
    wd = 2 * math.pi * zdot_hz
    A = np.array([[1.0 - Ts * wd]])
    B = np.array([[0.0, 0.0, Ts * wd, 0.0, 0.0]])
    C = np.array([[-kv * wd]])
    D = np.array([[0.0, 0.0, kv * wd, -kp, kp / (plant.n * plant.A_ef)]])
    return A, B, C, D


def compose_force_law(plant: Plant, A1, B1, C1, D1, name: str, servo_hz: float = 25.0,
                       zdot_hz: float = 80.0) -> LinearController:
    """A force law ``y -> F*`` directly (an actuator that is a force) or through the pressure servo (a flow)."""
    if plant.actuator.sealed:
        return LinearController(plant, A1, B1, C1, D1, name=name)
    As, Bs, Cs, Ds = pressure_servo(plant, servo_hz, zdot_hz)
    n1, n2 = A1.shape[0], As.shape[0]
    # servo input [y, F*], F* = C1 x1 + D1 y
    Bs_y, Bs_f = Bs[:, :4], Bs[:, 4:5]
    Ds_y, Ds_f = Ds[:, :4], Ds[:, 4:5]
    A = np.zeros((n1 + n2, n1 + n2))
    A[:n1, :n1] = A1
    A[n1:, :n1] = Bs_f @ C1
    A[n1:, n1:] = As
    B = np.vstack([B1, Bs_y + Bs_f @ D1])
    C = np.hstack([Ds_f @ C1, Cs])
    D = Ds_y + Ds_f @ D1
    return LinearController(plant, A, B, C, D, name=name)
