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

With a compliant payload mount (``rig.mount_stiffness = k_c > 0``, set ``two_mass_phys``) ``m`` is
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

from .. import actuators, fractional, params as _params, units
from .._validate import check_positive, check_range
from .._packing import pack_rig
from ..actuators import Actuator
from ..params import ParameterSet
from ..rig import R_AIR, RHO_ANR, T_SUPPLY, RigModel


#: Names of the registered actuators (:data:`pneustudy.actuators.ACTUATORS`) at import.
ACTUATORS = actuators.names()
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


#: Physics the plant reads from its rig (:class:`pneustudy.rig.RigModel`), by name.
_RIG_FIELDS = ("n", "L2", "A_ef", "V_con", "V_slope", "P_eq", "V_eq", "lam", "p_atm", "C_rub", "c2_rub",
               "h0", "b", "alpha", "k_support", "F_fric", "F_pre", "g", "v_smooth", "k_mount", "c_mount",
               "k_gas", "k_rubber", "gas_gain", "has_mount")
#: Fields of the plant itself (not of its rig or actuator).
_OWN_FIELDS = ("stroke", "sensors", "truth_order", "truth_band")


def _rig_property(name: str) -> property:
    return property(lambda self: getattr(self.rig, name), doc=f"``rig.{name}`` (see :class:`pneustudy.rig.RigModel`).")


@dataclass(frozen=True)
class Plant:
    """An actuated rig at one operating point: the rig itself, its actuator and its sensors.

    Build it with :func:`make_plant` (:func:`force_plant`, :func:`valve_plant`); change a field
    with :meth:`with_`. All quantities SI; pressures absolute. The plant holds the one rig
    model (:class:`pneustudy.rig.RigModel`) with the actuator object
    (:mod:`pneustudy.actuators`) as its add-on and copies none of their numbers:
    ``plant.P_eq``, ``plant.k_gas``, ``plant.f_max`` ... read ``plant.rig`` and
    ``plant.actuator``, which validate themselves.

    Attributes
    ----------
    rig : RigModel
        The rig at the operating point with its actuator add-on (an
        :class:`pneustudy.actuators.Actuator`): what the closed loop steps.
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
    Read-only views (SI): ``actuator`` (``rig.actuator``; ``plant.actuator.name`` is its
    registry name); ``m`` the mass in the platform equation (``rig.m_plat``) and
    ``m_payload`` the mounted payload (0 when rigid); ``n, L2, A_ef, V_con, V_slope, P_eq,
    V_eq, lam, p_atm, C_rub, c2_rub, h0, b, alpha, k_support, F_fric, F_pre, g, v_smooth,
    k_mount, c_mount, k_gas, k_rubber, gas_gain, has_mount`` as in the rig; the actuator's
    options by their plant names (``f_max, rate_max, tau_force`` of the force actuator,
    ``mdot_max, tau_valve, C_valve, b_valve, p_supply`` of the valve; those of an actuator the
    plant does not have read as that actuator's defaults).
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
        if not isinstance(self.rig.actuator, Actuator):
            raise ValueError(f"rig.actuator: expected an actuator of pneustudy.actuators, got "
                             f"{type(self.rig.actuator).__name__}")
        self.actuator.check(self.rig)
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
    del _name

    def __getattr__(self, name: str):
        # an actuator option by its plant name (f_max, tau_valve, ...); only reached when the
        # ordinary lookup fails
        if name.startswith("_") or name not in actuators.option_names():
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        act = self.__dict__["rig"].actuator
        if name in act.options:
            return act.option(name)
        return next(cls().option(name) for cls in actuators.ACTUATORS.values() if name in cls.options)

    @property
    def actuator(self) -> Actuator:
        """The actuator object (``rig.actuator``, :mod:`pneustudy.actuators`)."""
        return self.rig.actuator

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
    def m_total(self) -> float:
        """Whole moving mass carried by the spring, platform + payload (kg)."""
        return self.m + self.m_payload

    @property
    def frac_input(self) -> int:
        """Derivative of ``z`` that drives the rubber filter: 0 (``z``, ``alpha < 1``) or 1 (``z'``)."""
        return 0 if self.alpha < 1.0 else 1

    @property
    def k_static(self) -> float:
        """Total static stiffness ``k_gas + k_rubber + k_support`` (N/m), Eq 27."""
        return self.rig.k_gas + self.rig.k_rubber + self.rig.k_support

    @property
    def limit(self) -> float:
        """Command limit of the actuator (``f_max`` in N, ``mdot_max`` in kg/s, ...)."""
        return self.actuator.limit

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
            actuator's options by their plant names (``f_max``, ``tau_valve`` ...) or fields of
            the rig (``alpha``, ``b``, ...: :class:`pneustudy.rig.RigModel`).
        """
        own = {k: changes.pop(k) for k in list(changes) if k in _OWN_FIELDS}
        act = {k: changes.pop(k) for k in list(changes) if k in actuators.option_names()}
        for k in changes:
            if k in ("rig", "params", "actuator") or k not in RigModel.__dataclass_fields__:
                raise ValueError(f"{k}: unknown plant field")
        rig = replace(self.rig, **changes) if changes else self.rig
        if act:
            rig = rig.with_actuator(rig.actuator.with_options(**act))
        return replace(self, rig=rig, **own)

    def at(self, mass_kg: float, pressure_bar: float) -> "Plant":
        """The same actuator, limits and sensors at another payload (kg) and absolute pressure (bar).

        Parameters
        ----------
        mass_kg, pressure_bar : float
            Operating point.
        """
        return make_plant(self.actuator, mass_kg, pressure_bar, params=self.params,
                          v_smooth=self.v_smooth, stroke=self.stroke, sensors=self.sensors,
                          truth_order=self.truth_order, truth_band=self.truth_band)

    # ---------------------------------------------------------------------------------------
    def truth_filter(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Zeros, poles and gain of the evaluated plant's filter (``s^(a-1)`` on ``z'`` or ``s^a`` on ``z``).

        Returns
        -------
        zeros, poles : numpy.ndarray
            Real, negative (rad/s).
        gain : float
        """
        return filter_zpk(self.alpha, self.truth_order, self.truth_band)

    def actuator_model(self) -> Actuator:
        """The actuator add-on of the rig (``plant.rig.actuator``)."""
        return self.rig.actuator

    def rig_model(self) -> RigModel:
        """The rig this plant is (``plant.rig``): what the closed loop steps."""
        return self.rig

    def kernel_params(self) -> np.ndarray:
        """Packed rig vector of the compiled step (:func:`pneustudy._packing.pack_rig`)."""
        return pack_rig(self.rig_model())

    def command_bounds(self, p: float) -> tuple[float, float]:
        """``(lo, hi)`` the actuator can deliver at the chamber pressure ``p`` (Pa, abs).

        Parameters
        ----------
        p : float
        """
        return self.actuator.command_bounds(self.rig, p)

    def describe(self) -> dict[str, float | str]:
        """The plant's headline numbers (SI) as a dict: stiffnesses, natural frequency, limits."""
        return {
            "actuator": self.actuator.name, "mass_kg": self.mass_kg, "pressure_bar": self.pressure_bar,
            "k_gas_N_per_m": self.k_gas, "k_rubber_N_per_m": self.k_rubber,
            "f_n_Hz": math.sqrt(self.k_static / self.m_total) / (2 * math.pi),
            "mount_Hz": self.mount_hz,
            "limit": self.limit, "stroke_m": self.stroke, "Ts_s": self.Ts,
        }


def filter_zpk(alpha: float, order: int, band: tuple[float, float]) -> tuple[np.ndarray, np.ndarray, float]:
    """Oustaloup zpk of ``s^(a-1)`` (``1 <= a < 2``, driven by ``z'``) or ``s^a`` (``a < 1``, on ``z``).

    ``a = 1`` gives no zeros or poles and gain 1: a dashpot on ``z'``.

    Parameters
    ----------
    alpha : float
        Fractional order, in ``(0, 2)``.
    order : int
        Oustaloup order.
    band : tuple of float
        Band (rad/s).
    """
    if not 0.0 < alpha < 2.0:
        raise ValueError(f"alpha: {alpha:g} is out of range for the active plants; allowed (0, 2)")
    z, p, g, k = fractional.oustaloup_zpk(alpha, band[0], band[1], order)
    assert k == (0 if alpha < 1.0 else 1)
    return np.real(np.asarray(z, complex)), np.real(np.asarray(p, complex)), float(g)


def _options() -> tuple[str, ...]:
    return actuators.option_names() + _OWN_FIELDS + ("v_smooth",)


def make_plant(actuator: "str | Actuator | type" = "force", mass_kg: float = 10.0, pressure_bar: float = 1.2,
               *, params: ParameterSet | str | None = None, **limits) -> Plant:
    """Build the actuated rig at a payload and absolute pressure from a parameter set.

    Parameters
    ----------
    actuator : str, Actuator or actuator class
        A name of :data:`pneustudy.actuators.ACTUATORS` (``'force'``, ``'valve'``), an actuator
        object (its options kept unless ``limits`` change them) or a registered class.
    mass_kg : float
        Payload (kg), ``(0, 1000]``.
    pressure_bar : float
        Equilibrium chamber pressure (bar, absolute), above ambient.
    params : ParameterSet or str, optional
        A parameter set or the name of one in ``data/params``; default :data:`pneustudy.params.DEFAULT_SET`
        (``"paper"``, the paper's own one-mass model); ``"two_mass_phys"`` is the two-mass rig of the family
        member ``mount`` (``alpha ~ 0.91``), ``"baseline"`` the rigid one-mass set with ``alpha = 1.45``.
    **limits
        The actuator's options (``f_max``, ``rate_max``, ``tau_force``; ``mdot_max``,
        ``tau_valve``, ``C_valve``, ``b_valve``, ``p_supply``), ``stroke``, ``sensors``,
        ``truth_order``, ``truth_band``, ``v_smooth``.

    Returns
    -------
    Plant
    """
    bad = set(limits) - set(_options())
    if bad:
        raise ValueError(f"{sorted(bad)[0]}: unknown plant option; allowed: {', '.join(_options())}")
    act = actuators.resolve(actuator, **{k: limits.pop(k) for k in list(limits) if k in actuators.option_names()})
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
    v_smooth = limits.pop("v_smooth", 1e-3)
    # the one resolution of the physics (pneustudy.rig), with the actuator as its add-on
    rm = RigModel.from_params(p, v_smooth=v_smooth).with_actuator(act)
    return Plant(rig=rm, params=p, **limits)


def force_plant(mass_kg: float = 10.0, pressure_bar: float = 1.2, *, params: ParameterSet | str | None = None,
                **limits) -> Plant:
    """``make_plant(actuators.Force, mass_kg, pressure_bar, params=params, **limits)``: a voice coil
    in parallel with the spring (limits e.g. ``f_max=100.0`` N, ``rate_max=5e4`` N/s)."""
    return make_plant(actuators.Force, mass_kg, pressure_bar, params=params, **limits)


def valve_plant(mass_kg: float = 10.0, pressure_bar: float = 1.2, *, params: ParameterSet | str | None = None,
                **limits) -> Plant:
    """``make_plant(actuators.Valve, mass_kg, pressure_bar, params=params, **limits)``: a proportional
    flow valve on the chamber (limits e.g. ``mdot_max=3e-3`` kg/s, ``tau_valve=5e-3`` s)."""
    return make_plant(actuators.Valve, mass_kg, pressure_bar, params=params, **limits)


def valve_capacity(plant: Plant, pressure_abs: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest command the plant's actuator delivers up and down at a chamber pressure.

    For the valve the mass flow (kg/s) the fully open valve passes into and out of the
    chamber (ISO 6358, :meth:`pneustudy.actuators.Valve.capacity`: ``q = C rho_ANR p_up
    psi(p_down / p_up)``, filling from ``p_supply``, exhausting to ``p_atm``).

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
    return plant.actuator.capacity(plant.rig, pressure_abs)
