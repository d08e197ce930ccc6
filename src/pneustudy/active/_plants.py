"""Actuated plants: the rig with a force actuator or a proportional valve (private module).

Both plants are the nonlinear rig of Eq 18-25 with an actuator added, resolved into SI numbers
from a :class:`~pneustudy.params.ParameterSet` at a payload and an absolute pressure:

``m X0'' = n [(P - P0) A_ef + F_rub,el(H)] - n b D^a z - k_s z + F_pre - m g + F_c + u + F_m``

with ``z = X0 - Xi``, ``H = L2 + z``, ``V(H) = V_con + V_slope H`` (Eq 3-6) and the chamber
pressure ``P`` a state of the polytropic energy balance

``P' = (lambda / V) (R T mdot - P V_slope z')``,

which for ``mdot = 0`` integrates to the sealed law ``P V^lambda = const`` of Eq 2 (the passive
spring). The actuator is either

* ``'force'``: a voice coil in parallel with the spring, force ``u`` following the command
  through a current loop (first order, ``tau_force``), limited to ``|u| <= f_max`` and
  ``|u'| <= rate_max``; the valve is closed (``mdot = 0``);
* ``'valve'``: a proportional flow valve feeding the chamber: the commanded mass flow is
  clipped to ``|mdot_cmd| <= mdot_max``, follows a first-order spool lag ``tau_valve``, and is
  limited by what the valve can pass (ISO 6358 with sonic conductance ``C_valve`` and
  critical ratio ``b_valve``) from the supply ``p_supply`` into the chamber or from the
  chamber to the ambient exhaust; ``u = 0``.

With a compliant payload mount (``rig.mount_stiffness = k_c > 0``, the adopted set) ``m`` is
the platform's own mass ``M_p`` (it carries the sensors, the spring and the actuator) and the
payload ``m0`` is a second body on the mount: ``F_m = k_c q + c_c (v_p - X0')`` with ``q``
the mount deflection from its static sag and ``v_p`` the payload velocity,
``m0 v_p' = -F_m``; gravity on the payload is carried statically through the mount, so
``F_pre`` and the ``m g`` term use the whole moving mass. ``k_c = 0`` is the rigid one-mass rig.

The plant that closed-loop evaluation integrates is the one rig model of
:mod:`pneustudy.rig` (its conventions: moving mass, mount deflection, Coulomb friction,
fractional history) stepped by the simulator's compiled step with the actuator as an
add-on (:meth:`Plant.rig_model`, :class:`pneustudy.rig.ForceActuator`,
:class:`pneustudy.rig.Valve`): under the passive controller it is the simulator (a test
checks it for every parameter set). For controller design the fractional term ``b D^a z``
(``0 < a < 2``) is realised by Oustaloup states (:func:`pneustudy.fractional.oustaloup_zpk`):
for ``1 < a < 2`` as ``b D^(a-1) z'`` (the filter of ``s^(a-1)`` driven by ``z'``), for
``0 < a < 1`` as ``b D^a z`` (the filter of ``s^a`` driven by ``z``), and ``a = 1`` is a plain
dashpot ``b z'`` (no filter states): ``truth_order``/``truth_band`` for the linear closed
loop, a narrow, low-order band for the design models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import scipy.linalg

from .. import fractional, params as _params, units
from .._validate import check_positive, check_range
from .._packing import pack_rig
from ..params import ParameterSet
from ..rig import R_AIR, RHO_ANR, T_SUPPLY, ForceActuator, RigModel, Valve


ACTUATORS = ("force", "valve")
#: Parameter set the plants start from when none is given (:data:`pneustudy.params.DEFAULT_SET`).
DEFAULT_PARAMS = _params.DEFAULT_SET


@dataclass(frozen=True)
class Sensors:
    """Sensor noise (white, one sample per control period) and the control timing.

    Attributes
    ----------
    acc_noise : float
        Standard deviation of each accelerometer (m/s^2); default 0.01 m/s^2, the order of a
        piezoelectric accelerometer over a 500 Hz band (about 1 mg).
    z_noise : float
        Standard deviation of the relative displacement sensor (m); default 2 um (an LVDT or
        an eddy-current probe on a 20 mm range, 0.01 % FS).
    p_noise : float
        Standard deviation of the chamber pressure sensor (Pa); default 100 Pa (0.05 % of a
        0-2 bar gauge transducer).
    Ts : float
        Control (sampling) period (s); default 1 ms (1 kHz).
    delay_steps : int
        Samples between a measurement and the command computed from it taking effect;
        default 1 (the computation takes one period).
    """

    acc_noise: float = 0.01
    z_noise: float = 2e-6
    p_noise: float = 100.0
    Ts: float = 1e-3
    delay_steps: int = 1

    def __post_init__(self) -> None:
        check_range("acc_noise", self.acc_noise, 0, 100, unit="m/s^2")
        check_range("z_noise", self.z_noise, 0, 1e-2, unit="m")
        check_range("p_noise", self.p_noise, 0, 1e5, unit="Pa")
        check_range("Ts", self.Ts, 1e-5, 0.1, unit="s")
        if self.delay_steps not in (0, 1, 2, 3):
            raise ValueError(f"delay_steps: {self.delay_steps!r} is not allowed; allowed 0, 1, 2, 3")


#: Plant options that belong to the force actuator (``tau_force`` is its ``tau``) or to the
#: valve (``tau_valve`` is its ``tau``), by the name the plant reads them under.
_FORCE_FIELDS = {"f_max": "f_max", "rate_max": "rate_max", "tau_force": "tau"}
_VALVE_FIELDS = {"mdot_max": "mdot_max", "tau_valve": "tau", "C_valve": "C_valve", "b_valve": "b_valve",
                 "p_supply": "p_supply"}
#: Physics the plant reads from its rig (:class:`pneustudy.rig.RigModel`), by name.
_RIG_FIELDS = ("n", "L2", "A_ef", "V_con", "V_slope", "P_eq", "V_eq", "lam", "p_atm", "C_rub", "c2_rub",
               "h0", "b", "alpha", "k_support", "F_fric", "F_pre", "g", "v_smooth", "k_mount", "c_mount")


def _rig_property(name: str) -> property:
    return property(lambda self: getattr(self.rig, name), doc=f"``rig.{name}`` (see :class:`pneustudy.rig.RigModel`).")


def _actuator_property(name: str, fields: dict[str, str], klass) -> property:
    attr = fields[name]

    def get(self):
        act = self.rig.actuator
        # the limits of an actuator the plant does not have read as that actuator's defaults
        return getattr(act if isinstance(act, klass) else klass(), attr)

    return property(get, doc=f"{klass.__name__} ``{attr}`` of the plant's actuator add-on.")


@dataclass(frozen=True)
class Plant:
    """An actuated rig at one operating point: the rig itself, its actuator and its sensors.

    Build it with :func:`force_plant` or :func:`valve_plant`; change a field with
    :meth:`with_`. All quantities SI; pressures absolute. The plant holds the one rig model
    (:class:`pneustudy.rig.RigModel`, with the actuator as its add-on) and copies none of its
    numbers: ``plant.P_eq``, ``plant.alpha``, ``plant.f_max`` ... read ``plant.rig`` and
    ``plant.rig.actuator``.

    Attributes
    ----------
    rig : RigModel
        The rig at the operating point with its actuator add-on (:class:`pneustudy.rig.ForceActuator`
        or :class:`pneustudy.rig.Valve`): what the closed loop steps.
    params : ParameterSet
        The operating point (payload and pressure already set) the rig was resolved from.
    stroke : float
        Largest allowed ``|z|`` (m): the end-stop margin that controllers must respect.
    sensors : Sensors
        Noise and timing of the measurement.
    truth_order, truth_band : int, tuple of float
        Oustaloup order and band (rad/s) of the fractional term in the linear closed loop
        (:func:`pneustudy.active.linear_loop`).

    Notes
    -----
    Read-only views of the rig (SI): ``actuator`` (``'force'`` or ``'valve'``, the add-on's
    name); ``m`` the mass in the platform equation (the moving mass for a rigid mount, the
    platform's own with a compliant one) and ``m_payload`` the mounted payload (0 when rigid);
    ``n, L2, A_ef, V_con, V_slope, P_eq, V_eq, lam, p_atm, C_rub, c2_rub, h0, b, alpha,
    k_support, F_fric, F_pre, g, v_smooth, k_mount, c_mount`` as in the rig; the force actuator's
    ``f_max, rate_max, tau_force`` and the valve's ``mdot_max, tau_valve, C_valve, b_valve,
    p_supply`` (those of an actuator the plant does not have read as that actuator's defaults).
    """

    rig: RigModel
    params: ParameterSet
    stroke: float = 15e-3
    sensors: Sensors = field(default_factory=Sensors)
    truth_order: int = 5
    truth_band: tuple[float, float] = (2 * math.pi * 0.005, 4.0e4)

    def __post_init__(self) -> None:
        if not isinstance(self.rig, RigModel):
            raise ValueError(f"rig: expected a RigModel, got {type(self.rig).__name__}")
        act = self.rig.actuator
        if not isinstance(act, (ForceActuator, Valve)):
            raise ValueError(f"rig.actuator: expected a ForceActuator or a Valve, got {type(act).__name__}")
        if isinstance(act, ForceActuator):
            check_range("f_max", act.f_max, 0, 1e5, lo_open=True, unit="N")
            check_range("rate_max", act.rate_max, 0, 1e9, lo_open=True, unit="N/s")
            check_range("tau_force", act.tau, 1e-6, 0.1, unit="s")
        else:
            check_range("mdot_max", act.mdot_max, 0, 1.0, lo_open=True, unit="kg/s")
            check_range("tau_valve", act.tau, 1e-5, 1.0, unit="s")
            check_range("C_valve", act.C_valve, 0, 1e-5, lo_open=True, unit="m^3/(s Pa)")
            check_range("b_valve", act.b_valve, 0, 1, hi_open=True)
            check_range("p_supply", act.p_supply, self.rig.P_eq, 1e7, lo_open=True, unit="Pa (absolute)")
        check_range("stroke", self.stroke, 0, self.L2, lo_open=True, hi_open=True, unit="m")
        if not 0.0 < self.alpha < 2.0:
            raise ValueError(f"alpha: {self.alpha:g} is out of range for the active plants; allowed (0, 2)")
        check_range("k_mount", self.k_mount, 0, 1e10, unit="N/m")
        check_range("c_mount", self.c_mount, 0, 1e8, unit="N*s/m")
        if self.k_mount > 0 and not self.m_payload > 0:
            raise ValueError(f"m_payload: {self.m_payload:g} kg is out of range with a compliant mount; "
                             "allowed (0, 1000] kg")
        if not isinstance(self.sensors, Sensors):
            raise ValueError("sensors: expected a Sensors instance")
        if isinstance(self.truth_order, bool) or self.truth_order not in range(1, 13):
            raise ValueError(f"truth_order: {self.truth_order!r} is out of range; allowed 1..12")
        # the linear loop's filter must stay resolved by the sub-step
        if self.truth_band[1] * self.dt_sub > 2.5:
            raise ValueError(f"truth_band: upper edge {self.truth_band[1]:g} rad/s is too fast for "
                             f"the integration sub-step {self.dt_sub:g} s; allowed <= {2.5 / self.dt_sub:g}")

    for _name in _RIG_FIELDS:
        locals()[_name] = _rig_property(_name)
    for _name in _FORCE_FIELDS:
        locals()[_name] = _actuator_property(_name, _FORCE_FIELDS, ForceActuator)
    for _name in _VALVE_FIELDS:
        locals()[_name] = _actuator_property(_name, _VALVE_FIELDS, Valve)
    del _name

    @property
    def actuator(self) -> str:
        """Name of the actuator add-on: ``'force'`` (:class:`~pneustudy.rig.ForceActuator`) or ``'valve'``."""
        return "force" if isinstance(self.rig.actuator, ForceActuator) else "valve"

    @property
    def m(self) -> float:
        """Mass in the platform equation (kg): ``rig.m_plat``."""
        return self.rig.m_plat

    @property
    def m_payload(self) -> float:
        """The payload on a compliant mount (kg, ``rig.m0``); 0 for a rigid mount."""
        return self.rig.m0 if self.rig.has_mount else 0.0

    # ---------------------------------------------------------------------------------------
    @property
    def Ts(self) -> float:
        """Control period (s)."""
        return self.sensors.Ts

    @property
    def substeps(self) -> int:
        """Steps of the compiled rig step per control period (sub-step 50 us or shorter)."""
        return max(1, int(math.ceil(self.Ts / 5e-5 - 1e-9)))

    @property
    def dt_sub(self) -> float:
        """Integration sub-step (s)."""
        return self.Ts / self.substeps

    @property
    def has_mount(self) -> bool:
        """Whether the payload rides on a compliant mount (a second body, ``k_mount > 0``)."""
        return self.k_mount > 0.0

    @property
    def m_total(self) -> float:
        """Whole moving mass carried by the spring, platform + payload (kg)."""
        return self.m + self.m_payload

    @property
    def frac_input(self) -> int:
        """Derivative of ``z`` that drives the rubber filter: 0 (``z``, ``alpha < 1``) or 1 (``z'``)."""
        return 0 if self.alpha < 1.0 else 1

    @property
    def k_gas(self) -> float:
        """Linearised gas stiffness of the ``n`` sealed chambers (N/m), Eq 11 corrected."""
        return self.n * self.lam * self.P_eq * self.V_slope * self.A_ef / self.V_eq

    @property
    def k_rubber(self) -> float:
        """Linearised elastic rubber stiffness of the ``n`` connectors (N/m), Eq 17."""
        H = self.L2
        return self.n * self.C_rub * H / (H * H + self.c2_rub) if H > self.h0 else 0.0

    @property
    def k_static(self) -> float:
        """Total static stiffness ``k_gas + k_rubber + k_support`` (N/m), Eq 27."""
        return self.k_gas + self.k_rubber + self.k_support

    @property
    def gas_gain(self) -> float:
        """``lambda R T / V_eq``: pressure rate per unit mass flow at equilibrium (Pa/kg)."""
        return self.lam * R_AIR * T_SUPPLY / self.V_eq

    @property
    def limit(self) -> float:
        """Command limit of the actuator: ``f_max`` (N) or ``mdot_max`` (kg/s)."""
        return self.f_max if self.actuator == "force" else self.mdot_max

    @property
    def mass_kg(self) -> float:
        """Payload (kg)."""
        return self.params.rig.payload

    @property
    def mount_hz(self) -> float:
        """Natural frequency of the payload on its mount with the platform held (Hz); nan if rigid."""
        return math.sqrt(self.k_mount / self.m_payload) / (2 * math.pi) if self.has_mount else math.nan

    @property
    def pressure_bar(self) -> float:
        """Equilibrium chamber pressure (bar, absolute)."""
        return self.P_eq / units.BAR

    def with_(self, **changes) -> "Plant":
        """Copy with fields replaced (validated); e.g. ``plant.with_(f_max=50.0)``.

        Parameters
        ----------
        **changes
            Plant fields (``stroke``, ``sensors``, ``truth_order``, ``truth_band``), the
            actuator's limits by their plant names (``f_max``, ``tau_valve`` ...) or fields of the
            rig (``alpha``, ``b``, ...: :class:`pneustudy.rig.RigModel`).
        """
        own = {k: changes.pop(k) for k in list(changes) if k in ("stroke", "sensors", "truth_order", "truth_band")}
        fields = _FORCE_FIELDS if self.actuator == "force" else _VALVE_FIELDS
        act = {fields[k]: changes.pop(k) for k in list(changes) if k in fields}
        other = _VALVE_FIELDS if self.actuator == "force" else _FORCE_FIELDS
        for k in changes:
            if k in other:
                raise ValueError(f"{k}: not a limit of the {self.actuator} actuator; allowed: {', '.join(fields)}")
            if k in ("rig", "params") or k not in RigModel.__dataclass_fields__:
                raise ValueError(f"{k}: unknown plant field")
        rig = replace(self.rig, **changes) if changes else self.rig
        if act:
            rig = rig.with_actuator(replace(rig.actuator, **act))
        return replace(self, rig=rig, **own)

    def at(self, mass_kg: float, pressure_bar: float) -> "Plant":
        """The same actuator, limits and sensors at another payload (kg) and absolute pressure (bar).

        Parameters
        ----------
        mass_kg, pressure_bar : float
            Operating point.
        """
        fields = _FORCE_FIELDS if self.actuator == "force" else _VALVE_FIELDS
        return make_plant(self.actuator, mass_kg, pressure_bar, params=self.params,
                          v_smooth=self.v_smooth, stroke=self.stroke, sensors=self.sensors,
                          truth_order=self.truth_order, truth_band=self.truth_band,
                          **{k: getattr(self, k) for k in fields})

    # ---------------------------------------------------------------------------------------
    def truth_filter(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Zeros, poles and gain of the evaluated plant's filter (``s^(a-1)`` on ``z'`` or ``s^a`` on ``z``).

        Returns
        -------
        zeros, poles : numpy.ndarray
            Real, negative (rad/s).
        gain : float
        """
        return _filter_zpk(self.alpha, self.truth_order, self.truth_band)

    def actuator_model(self) -> ForceActuator | Valve:
        """The actuator add-on of the rig (``plant.rig.actuator``)."""
        return self.rig.actuator

    def rig_model(self) -> RigModel:
        """The rig this plant is (``plant.rig``): what the closed loop steps."""
        return self.rig

    def kernel_params(self) -> np.ndarray:
        """Packed rig vector of the compiled step (:func:`pneustudy._packing.pack_rig`)."""
        return pack_rig(self.rig_model())

    def describe(self) -> dict[str, float | str]:
        """The plant's headline numbers (SI) as a dict: stiffnesses, natural frequency, limits."""
        return {
            "actuator": self.actuator, "mass_kg": self.mass_kg, "pressure_bar": self.pressure_bar,
            "k_gas_N_per_m": self.k_gas, "k_rubber_N_per_m": self.k_rubber,
            "f_n_Hz": math.sqrt(self.k_static / self.m_total) / (2 * math.pi),
            "mount_Hz": self.mount_hz,
            "limit": self.limit, "stroke_m": self.stroke, "Ts_s": self.Ts,
        }


_ACTUATOR_FIELDS = tuple(_FORCE_FIELDS) + tuple(_VALVE_FIELDS) + ("stroke", "sensors", "truth_order",
                                                                     "truth_band", "v_smooth")


def _filter_zpk(alpha: float, order: int, band: tuple[float, float]) -> tuple[np.ndarray, np.ndarray, float]:
    """Oustaloup zpk of ``s^(a-1)`` (``1 <= a < 2``, driven by ``z'``) or ``s^a`` (``a < 1``, on ``z``).

    ``a = 1`` gives no zeros or poles and gain 1: a dashpot on ``z'``.
    """
    if not 0.0 < alpha < 2.0:
        raise ValueError(f"alpha: {alpha:g} is out of range for the active plants; allowed (0, 2)")
    z, p, g, k = fractional.oustaloup_zpk(alpha, band[0], band[1], order)
    assert k == (0 if alpha < 1.0 else 1)
    return np.real(np.asarray(z, complex)), np.real(np.asarray(p, complex)), float(g)


def make_plant(actuator: Literal["force", "valve"], mass_kg: float = 10.0, pressure_bar: float = 1.2,
               *, params: ParameterSet | str | None = None, **limits) -> Plant:
    """Build the actuated rig at a payload and absolute pressure from a parameter set.

    Parameters
    ----------
    actuator : {'force', 'valve'}
    mass_kg : float
        Payload (kg), ``(0, 1000]``.
    pressure_bar : float
        Equilibrium chamber pressure (bar, absolute), above ambient.
    params : ParameterSet or str, optional
        A parameter set or the name of one in ``data/params``; default :data:`pneustudy.params.DEFAULT_SET`
        (``"adopted"``), the passive set the study adopted (two-mass rig, ``alpha ~ 0.91``); ``"baseline"`` is the
        rigid one-mass set with ``alpha = 1.45``.
    **limits
        Any :class:`Plant` actuator field: ``f_max``, ``rate_max``, ``tau_force``,
        ``mdot_max``, ``tau_valve``, ``C_valve``, ``b_valve``, ``p_supply``, ``stroke``,
        ``sensors``, ``truth_order``, ``truth_band``, ``v_smooth``.

    Returns
    -------
    Plant
    """
    if actuator not in ACTUATORS:
        raise ValueError(f"actuator: {actuator!r} is not allowed; allowed: {', '.join(ACTUATORS)}")
    bad = set(limits) - set(_ACTUATOR_FIELDS)
    if bad:
        raise ValueError(f"{sorted(bad)[0]}: unknown plant option; allowed: {', '.join(_ACTUATOR_FIELDS)}")
    check_range("mass_kg", mass_kg, 0, 1000, lo_open=True, unit="kg")
    if params is None:
        params = DEFAULT_PARAMS
    if isinstance(params, str):
        base = _params.load(params)
    elif isinstance(params, ParameterSet):
        base = params
    else:
        raise ValueError(f"params: expected a ParameterSet or a set name, got {type(params).__name__}")
    p = base.operating_point(mass_kg=mass_kg, pressure_bar=pressure_bar)
    if p.rig.has_mount and not p.rig.platform_mass > 0:
        raise ValueError("params: rig.platform_mass must be > 0 with a compliant mount "
                         "(rig.mount_stiffness > 0); allowed (0, 1000] kg")
    fields, klass = (_FORCE_FIELDS, ForceActuator) if actuator == "force" else (_VALVE_FIELDS, Valve)
    act = klass(**{fields[k]: limits.pop(k) for k in list(limits) if k in fields})
    other = _VALVE_FIELDS if actuator == "force" else _FORCE_FIELDS
    for k in limits:
        if k in other:
            raise ValueError(f"{k}: not a limit of the {actuator} actuator; allowed: {', '.join(fields)}")
    v_smooth = limits.pop("v_smooth", 1e-3)
    # the one resolution of the physics (pneustudy.rig), with the actuator as its add-on
    rm = RigModel.from_params(p, v_smooth=v_smooth).with_actuator(act)
    return Plant(rig=rm, params=p, **limits)


def force_plant(mass_kg: float = 10.0, pressure_bar: float = 1.2, *, params: ParameterSet | str | None = None,
                **limits) -> Plant:
    """The rig with a force actuator (voice coil) in parallel with the spring; see :func:`make_plant`.

    Parameters
    ----------
    mass_kg, pressure_bar : float
        Payload (kg) and absolute pressure (bar).
    params : ParameterSet or str, optional
        Default :data:`pneustudy.params.DEFAULT_SET` (see :func:`make_plant`).
    **limits
        Plant fields, e.g. ``f_max=100.0`` (N), ``rate_max=5e4`` (N/s).
    """
    return make_plant("force", mass_kg, pressure_bar, params=params, **limits)


def valve_plant(mass_kg: float = 10.0, pressure_bar: float = 1.2, *, params: ParameterSet | str | None = None,
                **limits) -> Plant:
    """The rig with a proportional flow valve on the chamber; see :func:`make_plant`.

    Parameters
    ----------
    mass_kg, pressure_bar : float
        Payload (kg) and absolute pressure (bar).
    params : ParameterSet or str, optional
        Default :data:`pneustudy.params.DEFAULT_SET` (see :func:`make_plant`).
    **limits
        Plant fields, e.g. ``mdot_max=3e-3`` (kg/s), ``tau_valve=5e-3`` (s).
    """
    return make_plant("valve", mass_kg, pressure_bar, params=params, **limits)


def valve_capacity(plant: Plant, pressure_abs: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest mass flow (kg/s) the fully open valve passes into and out of the chamber.

    ISO 6358: ``q = C rho_ANR p_up psi(p_down / p_up)``, ``psi = 1`` when choked
    (``r <= b``), else ``sqrt(1 - ((r - b)/(1 - b))^2)``; filling from ``p_supply``,
    exhausting to ``p_atm``.

    Parameters
    ----------
    plant : Plant
    pressure_abs : float or array
        Chamber pressure (Pa, absolute).

    Returns
    -------
    q_in, q_out : numpy.ndarray
        Non-negative flows (kg/s).
    """
    P = np.asarray(pressure_abs, dtype=float)

    def psi(r):
        r = np.clip(r, 0.0, 1.0)
        x = np.clip((r - plant.b_valve) / (1.0 - plant.b_valve), 0.0, 1.0)
        return np.sqrt(1.0 - x * x)

    k = plant.C_valve * RHO_ANR
    q_in = np.where(P < plant.p_supply, k * plant.p_supply * psi(P / plant.p_supply), 0.0)
    q_out = np.where(P > plant.p_atm, k * P * psi(plant.p_atm / np.maximum(P, 1.0)), 0.0)
    return q_in, q_out


# -------------------------------------------------------------------------------------------
# linear design models
# -------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class DesignModel:
    """Discrete-time linear model of a plant for controller design, with the loop's delay.

    States (``names``): relative displacement ``z = X0 - Xi`` (m), absolute platform velocity
    ``v0`` (m/s), with a compliant mount the mount deflection ``q`` (m) and the payload
    velocity ``vp`` (m/s), the fractional filter states ``xf*``, the actuator state(s)
    (``ua``, N, for the force plant; ``dP``, Pa, and ``md``, kg/s, for the valve), the bogie
    velocity ``vi`` (m/s; integrated from the measured bogie acceleration with a slow leak,
    which makes the absolute velocities observable) and, with a one-sample delay, the
    previous command ``uprev``. ``x+ = A x + B u + G ai`` with ``ai`` the measured bogie
    acceleration (held over the sample). Output rows ``c`` (``y = c @ x``) are in ``out``.

    Attributes
    ----------
    A, B, G : numpy.ndarray
        Discrete dynamics; ``B`` and ``G`` are ``(nx, 1)``.
    names : tuple of str
        State names.
    out : dict of str to numpy.ndarray
        Output rows: ``'a0'`` (m/s^2), ``'z'`` (m), ``'p'`` (Pa, deviation from ``P_eq``),
        ``'v0'``, ``'vi'``, ``'w'`` (``z'``, m/s), ``'force'`` (actuator force on the platform,
        N) and, with a compliant mount, ``'vp'`` (payload velocity) and ``'ap'`` (payload
        acceleration).
    Ts : float
        Sample period (s).
    delay : int
        Input delay in samples (0 or 1) included in ``A, B``.
    cont : tuple of numpy.ndarray
        Continuous ``(Ac, Bc, Gc)`` of the states before ``uprev``.
    npx : int
        Number of physical plant states (before ``vi``); the last one is the actuator's.
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    names: tuple[str, ...]
    out: dict
    Ts: float
    delay: int
    cont: tuple
    npx: int

    @property
    def nx(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def index(self, name: str) -> int:
        """Index of the state ``name``.

        Parameters
        ----------
        name : str
            A state name from ``names``.
        """
        return self.names.index(name)


def design_model(plant: Plant, *, order: int = 2, band: tuple[float, float] = (1.0, 6.0e3),
                 delay: int | None = None, leak_hz: float = 0.1) -> DesignModel:
    """Linearise the plant at equilibrium and discretise it (ZOH) for controller design.

    Continuous model (states ``[z, v0, (q, vp), xf..., actuator, vi]``, input ``u`` applied
    to the actuator, measured bogie acceleration ``ai``)::

        a0  = (-k z - n b (C_f xf + D_f e) + F_act + F_m) / m       F_act = ua  or  n A_ef dP
        z'  = v0 - vi,  v0' = a0,  xf' = A_f xf + B_f e
        e   = z' (Oustaloup of s^(a-1), 1 <= a < 2)  or  z (Oustaloup of s^a, a < 1)
        F_m = k_c q + c_c (vp - v0),  q' = vp - v0,  vp' = -F_m / m0  (compliant mount only)
        ua' = (u - ua) / tau_force                                   (force)
        dP' = (lambda / V_eq)(R T md - P_eq V_slope (v0 - vi)),  md' = (u - md) / tau_valve
        vi' = ai - 2 pi leak_hz vi

    with ``m`` the mass in the platform equation (:class:`Plant`), ``k = k_gas + k_rubber +
    k_support`` for the force plant (sealed chamber) and ``k = k_rubber + k_support`` for the
    valve (the gas term is the ``dP`` state). The leak on ``vi`` stands for the high-pass that
    any integration of a real accelerometer needs. With ``delay = 1`` the state ``uprev``
    holds the command that acts during the sample.

    Parameters
    ----------
    plant : Plant
        The actuated plant.
    order : int
        Oustaloup order of the design model (``2 order + 1`` filter states; none for
        ``alpha = 1``).
    band : tuple of float
        Oustaloup band (rad/s).
    delay : int, optional
        Input delay in samples, 0 or 1; default the plant's ``sensors.delay_steps``.
    leak_hz : float
        Corner of the leak of the bogie velocity (Hz).

    Returns
    -------
    DesignModel
    """
    delay = plant.sensors.delay_steps if delay is None else delay
    if delay not in (0, 1):
        raise ValueError(f"delay: {delay!r} is not allowed for design models; allowed 0, 1")
    check_positive("leak_hz", leak_hz, unit="Hz")
    Ts = plant.Ts
    zf, pf, gf = _filter_zpk(plant.alpha, order, band)
    Af, Bf, Cf, Df = _cascade(zf, pf, gf)
    nf = len(pf)
    valve = plant.actuator == "valve"
    mount = plant.has_mount
    k = plant.k_rubber + plant.k_support + (0.0 if valve else plant.k_gas)
    nb = plant.n * plant.b
    m = plant.m
    names = ["z", "v0"] + (["q", "vp"] if mount else []) + [f"xf{i}" for i in range(nf)]
    names += ["dP", "md"] if valve else ["ua"]
    npx = len(names)
    names += ["vi"]
    nc = npx + 1
    iz, iv, ivi = 0, 1, npx
    ixf = [names.index(f"xf{i}") for i in range(nf)]
    ia = names.index("dP" if valve else "ua")
    Ac = np.zeros((nc, nc))
    Bc = np.zeros(nc)
    Gc = np.zeros(nc)
    unit = np.eye(nc)
    rel = unit[iv] - unit[ivi]  # z' = v0 - vi
    e = rel if plant.frac_input == 1 else unit[iz]
    fm = np.zeros(nc)  # mount force on the platform
    if mount:
        iq, ivp = names.index("q"), names.index("vp")
        fm = plant.k_mount * unit[iq] + plant.c_mount * (unit[ivp] - unit[iv])
    a0 = -k / m * unit[iz] - nb * Df / m * e + fm / m
    for j, i in enumerate(ixf):
        a0[i] += -nb * Cf[j] / m
    a0[ia] += plant.n * plant.A_ef / m if valve else 1.0 / m
    Ac[iz] = rel
    Ac[iv] = a0
    for j, i in enumerate(ixf):
        Ac[i, ixf] = Af[j]
        Ac[i] += Bf[j] * e
    if mount:
        Ac[iq] = unit[ivp] - unit[iv]
        Ac[ivp] = -fm / plant.m_payload
    if valve:
        Ac[ia, ia + 1] = plant.gas_gain
        Ac[ia] += -plant.lam * plant.P_eq * plant.V_slope / plant.V_eq * rel
        Ac[ia + 1, ia + 1] = -1.0 / plant.tau_valve
        Bc[ia + 1] = 1.0 / plant.tau_valve
    else:
        Ac[ia, ia] = -1.0 / plant.tau_force
        Bc[ia] = 1.0 / plant.tau_force
    Ac[ivi, ivi] = -2 * math.pi * leak_hz
    Gc[ivi] = 1.0
    M = np.zeros((nc + 2, nc + 2))
    M[:nc, :nc] = Ac
    M[:nc, nc] = Bc
    M[:nc, nc + 1] = Gc
    Md = scipy.linalg.expm(M * Ts)
    Ad, Bd, Gd = Md[:nc, :nc], Md[:nc, nc], Md[:nc, nc + 1]
    n = nc + delay
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    G = np.zeros((n, 1))
    A[:nc, :nc] = Ad
    G[:nc, 0] = Gd
    if delay:
        A[:nc, nc] = Bd
        B[nc, 0] = 1.0
    else:
        B[:nc, 0] = Bd
    names += ["uprev"] if delay else []

    def row(vec):
        r = np.zeros(n)
        r[:nc] = vec
        return r

    out = {"a0": row(a0), "z": row(unit[iz]), "v0": row(unit[iv]), "vi": row(unit[ivi]), "w": row(rel)}
    if mount:
        out["vp"] = row(unit[ivp])
        out["ap"] = row(-fm / plant.m_payload)
    if valve:
        out["p"] = row(unit[ia])
        out["force"] = row(plant.n * plant.A_ef * unit[ia])
    else:  # sealed chamber: dP = -(k_gas / (n A_ef)) z
        out["p"] = row(-plant.k_gas / (plant.n * plant.A_ef) * unit[iz])
        out["force"] = row(unit[ia])
    return DesignModel(A=A, B=B, G=G, names=tuple(names), out=out, Ts=Ts, delay=delay,
                       cont=(Ac, Bc, Gc), npx=npx)


def _cascade(zeros: np.ndarray, poles: np.ndarray, gain: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Cascade realisation of ``gain prod (s - z_i)/(s - p_i)`` (real roots), slow sections first.

    Section ``i``: ``x_i' = p_i x_i + e_i``, ``y_i = (p_i - z_i) x_i + e_i``, ``e_1 = gain e``,
    ``e_{i+1} = y_i``; the output is ``y_N``. Returns ``(A, B, C, D)`` with 1-D ``B``, ``C``.
    """
    idx = np.argsort(poles)[::-1]
    z, p = zeros[idx], poles[idx]
    n = len(p)
    A = np.zeros((n, n))
    B = np.zeros(n)
    # e_i = gain e + sum_{j<i} (p_j - z_j) x_j
    d = p - z
    for i in range(n):
        A[i, i] = p[i]
        A[i, :i] = d[:i]
        B[i] = gain
    C = d.copy()
    return A, B, C, float(gain)


def cascade_filter(plant: Plant, *, order: int | None = None, band: tuple[float, float] | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Continuous ``(A, B, C, D)`` of the plant's Oustaloup filter (``s^(a-1)`` on ``z'``, ``s^a`` on ``z``).

    Parameters
    ----------
    plant : Plant
    order, band : optional
        Default: the plant's truth order and band.
    """
    zf, pf, gf = _filter_zpk(plant.alpha, plant.truth_order if order is None else order,
                             plant.truth_band if band is None else band)
    return _cascade(zf, pf, gf)
