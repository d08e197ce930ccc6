"""Active control of the pneumatic spring: actuated plants, controllers, closed-loop evaluation.

The paper stops where its users start: the passive spring amplifies vibration below about
7 Hz. This package prototypes the active spring so that controllers can be compared on the
same plant and a user can plug in their own.

Plants (:func:`force_plant`, :func:`valve_plant`)
    The nonlinear rig (Eq 18-25) with the chamber pressure as a state of the polytropic
    energy balance, plus a force actuator (voice coil, force and slew limits) or a
    proportional flow valve (spool lag, flow limit, ISO 6358 capacity from a supply).
Controllers
    One interface: ``u = controller(t, meas)`` with ``meas`` a :class:`Measurement`
    (platform and bogie acceleration, relative displacement, chamber pressure; noisy,
    sampled at 1 kHz, the command acting one sample later), ``reset()`` before a run; a
    plain function works too. Built-ins by name with :func:`make_controller`: ``passive``,
    ``skyhook``, ``pid``, ``lqr`` (+ Kalman filter), ``hinf`` (mixed sensitivity, force
    actuator), ``ff`` (adaptive feed-forward of the measured bogie motion plus feedback),
    ``mpc`` (linear MPC as a QP, casadi ``conic``), ``nmpc`` (casadi ``nlpsol``/IPOPT,
    multiple shooting), ``rti`` (the NMPC's problem, one SQP iteration per sample) and ``ocp`` (the open-loop optimum with the disturbance known: a
    lower bound, not a causal controller) and ``robust`` (the feed-forward with the spring's
    impedance identified online, :class:`RobustFeedforward`).
Across plants
    :func:`evaluate_family` (one design run on every member of a family of parameter sets and
    on the rubber's mismatch corners, in a process pool; ``evaluate(..., family=, mismatch=)``)
    and :func:`worst_case`.
Floor vibration
    :class:`FloorMotion` (broadband bogie motion from a one-third-octave velocity spectrum),
    :func:`floor_table` (band by band, passive and active, with and without friction),
    :func:`vibration_criteria` and :func:`vc_class` (VC-A ... VC-E, data/active).
Export
    :func:`export_controller` writes the MPC's or the RTI's control step as C (casadi code
    generation) with a header and a README; :func:`compile_shared` and :class:`CStep` build
    and call it (ctypes).
Timing
    :class:`Timed` (wall and thread-CPU time of each controller call) and
    :func:`timing_table` (per-step times and T of several controllers at several frequencies).
Evaluation
    :func:`closed_loop` (one run, the trace), :func:`evaluate` (a frequency sweep, the
    summary table), :func:`closed_loop_poles` and :func:`linear_transmissibility` (the
    linear closed loop).
Judging a design
    :func:`stability_margins` (the linear loop's stability without its fixed,
    controller-independent pole, gain/phase/modulus margins, :func:`gain_range`) and
    :func:`score` (one table ranking a controller against the built-ins).

Examples
--------
>>> from pneustudy import active
>>> plant = active.force_plant(mass_kg=10, pressure_bar=1.2)
>>> ctl = active.make_controller("skyhook", plant)
>>> bool(max(abs(active.closed_loop_poles(plant, ctl))) < 1)
True
"""

from __future__ import annotations

from ._controllers import (FF_PRESSURE_HOLD_HZ, FF_SKYHOOK, LQR, LQR_WEIGHTS, BogieFeedforward, Controller,
                           ControllerProtocol, FFSettings, FunctionController, HarmonicTracker, LinearController,
                           LQRSettings, Measurement, ObserverController, Passive, PassiveSettings, PIDSettings,
                           SkyhookSettings, as_controller, kalman_filter, lqr_gain, pid, pressure_hold, skyhook,
                           with_settings)
from ._evaluate import (CLOSED_LOOP_TOL, COLUMNS, EXTRA_COLUMNS, ClosedLoopResult, Sine, closed_loop, compare,
                        default_times, period_ratios, robustness, scan_row)
from ._linear_loop import closed_loop_poles, linear_loop, linear_transmissibility
from ._plants import (ACTUATORS, R_AIR, RHO_ANR, T_SUPPLY, Plant, Sensors, force_plant, make_plant, valve_capacity,
                      valve_plant)
from ._design_model import DesignModel, cascade_filter, design_model
from ._assess import (SCORE_AGAINST, SCORE_FREQS, fixed_modes, gain_range, loop_response, loop_transfer,
                      margins_from_response, score, stability_margins)
from ._controllers._hinf import HinfSettings
from ._controllers._ocp import OCPSettings, OpenLoopOCP, ocp_periodic
from ._controllers._mpc import MPCSettings
from ._controllers._nmpc import NMPCSettings
from ._controllers._rti import RTISettings
from ._registry import (CONTROLLERS, controller_names, controller_settings, make_controller, register_controller,
                        unregister_controller)
from ._controllers._robust import RobustFeedforward, RobustSettings
from ._floor import (BANDS_HZ, FLOOR_COLUMNS, FLOOR_MEASURE_S, FLOOR_SENSORS, FLOOR_SETTLE_S, FloorMotion,
                     band_edges, band_velocities, floor_table, spectrum, vc_class, vibration_criteria,
                     worst_band_db)
from ._family import (FAMILY_COLUMNS, FAMILY_SETTLE_S, MISMATCH_FIELDS, PROVISIONAL_FAMILIES, WORST_COLUMNS,
                      design_plant, evaluate, evaluate_family, family_sets, limit_report, mismatch_points, payload_T,
                      plants_for, worst_case)
from ._codegen import EXPORTABLE, CStep, compile_shared, export_controller, step_function
from ._timing import TIMING_COLUMNS, Timed, timing_table

__all__ = [
    "ACTUATORS", "BogieFeedforward", "ClosedLoopResult", "COLUMNS", "CONTROLLERS", "CStep", "EXPORTABLE", "compile_shared", "export_controller",
    "step_function", "TIMING_COLUMNS", "Timed", "timing_table", "EXTRA_COLUMNS", "FF_PRESSURE_HOLD_HZ", "FF_SKYHOOK", "HarmonicTracker", "LQR", "LQR_WEIGHTS", "R_AIR", "RHO_ANR",
    "T_SUPPLY", "Controller", "ControllerProtocol", "DesignModel", "FunctionController",
    "LinearController", "Measurement", "ObserverController", "Passive", "Plant", "Sensors", "Sine",
    "OpenLoopOCP", "as_controller", "cascade_filter", "closed_loop", "closed_loop_poles", "compare",
    "default_times", "ocp_periodic", "robustness", "scan_row", "period_ratios", "CLOSED_LOOP_TOL",
    "design_model", "evaluate", "force_plant", "kalman_filter", "linear_loop",
    "linear_transmissibility", "lqr_gain", "make_controller", "MPCSettings", "NMPCSettings", "RTISettings",
    "PassiveSettings", "SkyhookSettings", "PIDSettings", "LQRSettings", "HinfSettings", "FFSettings", "RobustSettings",
    "OCPSettings", "with_settings", "controller_settings", "controller_names", "register_controller", "unregister_controller", "make_plant", "pid", "skyhook",
    "pressure_hold", "valve_capacity", "valve_plant",
    "SCORE_AGAINST", "SCORE_FREQS", "fixed_modes", "gain_range", "loop_response", "loop_transfer",
    "margins_from_response", "score", "stability_margins",
    "RobustFeedforward", "FAMILY_COLUMNS", "FAMILY_SETTLE_S", "MISMATCH_FIELDS", "PROVISIONAL_FAMILIES",
    "WORST_COLUMNS", "design_plant", "evaluate_family", "family_sets", "limit_report", "mismatch_points",
    "payload_T", "plants_for", "worst_case",
    "BANDS_HZ", "FLOOR_COLUMNS", "FLOOR_MEASURE_S", "FLOOR_SENSORS", "FLOOR_SETTLE_S", "FloorMotion",
    "band_edges", "band_velocities", "floor_table", "spectrum", "vc_class", "vibration_criteria", "worst_band_db",
]
