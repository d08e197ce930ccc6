"""The built-in controllers (private package), one per module, and the estimator/regulator design they share.

- ``_base``: the interface (:class:`Measurement`, :class:`Controller`, :class:`LinearController`,
  :func:`as_controller`);
- ``_design``: the Kalman filter and the LQR gain on the design model (Riccati equations by
  ``pneustudy.active._riccati.solve_dare``);
- ``_force_law``: a force law composed with the actuator (directly, or through the valve's
  pressure servo);
- one module per controller, each with its frozen settings dataclass (the controller takes
  ``settings=`` or keyword overrides of its fields): ``_passive`` (and the valve's pressure
  hold), ``_skyhook``, ``_pid``, ``_lqr`` (and the observer base of the MPCs), ``_hinf``, ``_ff``,
  ``_robust`` (the feed-forward with the spring identified online), ``_mpc``, ``_nmpc`` (with
  ``_nmpc_rig``, its problem on the simulator's own rig), ``_rti`` and ``_ocp`` (the open-loop
  optimum); ``_tracker`` is the frequency tracker.

They are imported by ``pneustudy.active`` (not here, so that the MPCs' casadi imports stay out of
the light controllers); every controller is made by name through ``pneustudy.active.make_controller``,
whose registry (``pneustudy.active._registry``) is the one list of them.
"""

from ._base import (Controller, ControllerProtocol, FunctionController, LinearController, Measurement, as_controller,
                    check_int, check_keys, with_settings)
from ._design import kalman_filter, lqr_gain, meas_rows, state_scaling
from ._ff import FF_PRESSURE_HOLD_HZ, FF_SKYHOOK, BogieFeedforward, FFSettings
from ._force_law import compose_force_law, leaky_integrator, pressure_servo
from ._lqr import LQR, LQR_VALVE_GUARD, LQR_WEIGHTS, LQRSettings, ObserverController
from ._passive import Passive, PassiveSettings, pressure_hold
from ._pid import PIDSettings, pid
from ._skyhook import SkyhookSettings, skyhook
from ._tracker import HarmonicTracker

__all__ = [
    "BogieFeedforward", "Controller", "ControllerProtocol", "FF_PRESSURE_HOLD_HZ", "FF_SKYHOOK", "FFSettings",
    "LQRSettings", "PIDSettings", "PassiveSettings", "SkyhookSettings", "check_int", "check_keys",
    "FunctionController", "HarmonicTracker", "LQR", "LQR_VALVE_GUARD", "LQR_WEIGHTS", "LinearController",
    "Measurement", "ObserverController", "Passive", "as_controller", "compose_force_law", "kalman_filter",
    "leaky_integrator", "lqr_gain", "meas_rows", "pid", "pressure_hold", "pressure_servo", "skyhook",
    "state_scaling", "with_settings",
]
