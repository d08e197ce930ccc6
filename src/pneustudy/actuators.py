"""Actuators of the active spring as objects, and the one registry of them by name.

An actuator is the rig's add-on (:class:`pneustudy.rig.ForceActuator`, :class:`pneustudy.rig.Valve`:
the numbers the compiled step packs) with everything that depends on which actuator it is:

* ``name`` (the registry key, what ``make_plant("valve")`` and ``--actuator`` take),
  ``options`` (its limits by the plant's names: ``tau_force`` is the force actuator's ``tau``),
  validation of its limits (on construction, and against the rig in :meth:`Actuator.check`);
* ``limit`` (the command limit), ``slew_limit``, :meth:`Actuator.command_bounds` and
  :meth:`Actuator.capacity` (what it can deliver at a chamber pressure), the same bounds on
  casadi symbols (:meth:`Actuator.command_bounds_casadi`);
* :meth:`Actuator.response` (command to force on the platform at a fixed deflection) and its
  :meth:`Actuator.inverse` at a frequency;
* :meth:`Actuator.linear_block`: a :class:`control.StateSpace` with named signals (inputs
  ``u``, ``z``, ``w``: the command, the deflection ``z = X0 - Xi`` and its rate; outputs ``F``,
  the force on the platform, N, and ``p``, the chamber pressure's deviation, Pa), which the
  active design model interconnects with :func:`pneustudy.linear.plant_model`;
* the casadi update of its states in the nonlinear design step (:meth:`Actuator.casadi_rhs`,
  :meth:`Actuator.casadi_step`);
* :meth:`Actuator.limit_hits` (the samples of a closed-loop trace outside its limits).

``sealed`` says whether the chamber stays sealed (the command is a force in parallel with the
spring, the gas is a spring of the rig) or the command is a flow that makes the chamber
pressure a state; ``family`` names the built-in tunings of the controllers it takes (a new
actuator that subclasses :class:`Force` takes the force actuator's). The registry
(:data:`ACTUATORS`, :func:`get`, :func:`register`) feeds :func:`pneustudy.active.make_plant` and
the command line.

Examples
--------
>>> from pneustudy import actuators
>>> act = actuators.get("force")(f_max=50.0)
>>> act.name, act.limit, act.option("tau_force")
('force', 50.0, 0.0003)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from . import laws
from ._validate import check_range
from .rig import ForceActuator as _ForceAddOn, RigModel, Valve as _ValveAddOn

__all__ = ["Actuator", "Force", "Valve", "ACTUATORS", "get", "register", "resolve", "names", "option_names"]


class Actuator:
    """The interface every actuator has (a mix-in of the rig's add-on dataclass).

    Class attributes: ``name``, ``family``, ``sealed``, ``options`` (plant option name to
    field name), ``limit_option`` (the option that is the command limit), ``unit`` (of the
    command), ``command_text`` (what the command is, in words), ``states`` (its design-model states) and ``force_state`` (the one that carries
    its force on the platform).
    """

    name: ClassVar[str]
    family: ClassVar[str]
    sealed: ClassVar[bool]
    options: ClassVar[dict[str, str]]
    limit_option: ClassVar[str]
    unit: ClassVar[str]
    command_text: ClassVar[str]
    states: ClassVar[tuple[str, ...]]
    force_state: ClassVar[str]

    def __str__(self) -> str:
        return self.name

    # --- options ------------------------------------------------------------------------
    @classmethod
    def from_options(cls, **options: Any) -> "Actuator":
        """Build from plant option names (``f_max``, ``tau_force`` ...), refusing others.

        Parameters
        ----------
        **options
            Any of ``options``.
        """
        cls._check_names(options)
        return cls(**{cls.options[k]: v for k, v in options.items()})

    @classmethod
    def _check_names(cls, options: dict) -> None:
        for k in options:
            if k not in cls.options:
                raise ValueError(f"{k}: not a limit of the {cls.name} actuator; allowed: {', '.join(cls.options)}")

    def with_options(self, **options: Any) -> "Actuator":
        """A copy with options (plant names) replaced, validated.

        Parameters
        ----------
        **options
            Any of ``options``.
        """
        self._check_names(options)
        return replace(self, **{self.options[k]: v for k, v in options.items()})

    def option(self, name: str) -> float:
        """The value of the option ``name`` (a plant name, e.g. ``'tau_valve'``).

        Parameters
        ----------
        name : str
        """
        return getattr(self, self.options[name])

    def as_options(self) -> dict[str, float]:
        """All options by their plant names."""
        return {k: getattr(self, f) for k, f in self.options.items()}

    @property
    def limit(self) -> float:
        """The command limit (``unit``)."""
        return self.option(self.limit_option)

    @property
    def slew_limit(self) -> float:
        """Largest rate of the command (``unit`` per s); ``inf`` without one."""
        return math.inf

    # --- physics ------------------------------------------------------------------------
    def check(self, rig: RigModel) -> None:
        """Validate the limits that depend on the rig (e.g. a supply above the chamber pressure).

        Parameters
        ----------
        rig : RigModel
        """

    def capacity(self, rig: RigModel, p: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Largest command it can deliver up and down at the chamber pressure ``p`` (Pa, abs).

        Parameters
        ----------
        rig : RigModel
        p : float or array
        """
        lim = np.full(np.shape(p), self.limit)
        return lim, lim.copy()

    def command_bounds(self, rig: RigModel, p: float) -> tuple[float, float]:
        """``(lo, hi)`` of the command at the chamber pressure ``p`` (Pa, abs).

        Parameters
        ----------
        rig : RigModel
        p : float
        """
        return -self.limit, self.limit

    def command_bounds_casadi(self, rig: RigModel, p, ca):
        """:meth:`command_bounds` as casadi expressions of the pressure symbol ``p``.

        Parameters
        ----------
        rig : RigModel
        p : casadi expression
        ca : module
            ``casadi``.
        """
        return -self.limit, self.limit

    def response(self, rig: RigModel, s: complex) -> complex:
        """Force on the platform per unit command at a fixed deflection, at ``s`` (rad/s).

        Parameters
        ----------
        rig : RigModel
        s : complex
        """
        raise NotImplementedError

    def inverse(self, rig: RigModel, omega: float) -> complex:
        """The command per newton on the platform at ``omega`` (rad/s): ``1 / response(j omega)``.

        Parameters
        ----------
        rig : RigModel
        omega : float
        """
        return 1.0 / self.response(rig, 1j * omega)

    def linear_block(self, rig: RigModel):
        """The actuator's linear model at equilibrium (:class:`control.StateSpace`, named signals).

        Inputs ``['u', 'z', 'w']`` (command, deflection ``z = X0 - Xi`` in m, its rate in m/s),
        states ``states``, outputs ``['F', 'p']`` (force on the platform, N; chamber pressure's
        deviation from ``P_eq``, Pa).

        Parameters
        ----------
        rig : RigModel
        """
        import control

        A, B, C, D = self._abcd(rig)
        return control.ss(A, B, C, D, inputs=["u", "z", "w"], outputs=["F", "p"], states=list(self.states),
                          name="actuator")

    def _abcd(self, rig: RigModel):
        raise NotImplementedError

    def casadi_rhs(self, rig: RigModel, x, idx: dict, w, V, drive):
        """The gas and actuator force on the platform and the derivatives of its states (casadi).

        Parameters
        ----------
        rig : RigModel
        x, w, V, drive : casadi expressions
            The design state, ``z'`` (m/s), the chamber volume (m^3) and what
            :meth:`casadi_step` drives the actuator with.
        idx : dict
            State name to index.

        Returns
        -------
        force, derivatives
            The force (N) and ``{state index: derivative}``.
        """
        raise NotImplementedError

    def casadi_step(self, f, x, up, Ts: float, idx: dict):
        """One RK4 step of ``x' = f(x, drive)`` over ``Ts`` with the command ``up`` held.

        Parameters
        ----------
        f, x, up, Ts, idx
            ``f(x, drive)``, the state and command (casadi), the sample (s), state name to index.
        """
        k1 = f(x, up)
        k2 = f(x + Ts / 2 * k1, up)
        k3 = f(x + Ts / 2 * k2, up)
        k4 = f(x + Ts * k3, up)
        return x + Ts / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def trace_flow_force(self, rig: RigModel, z, p, ua, md) -> tuple[np.ndarray, np.ndarray]:
        """The delivered mass flow (kg/s) and the actuator's force on the platform (N) along a trace.

        Parameters
        ----------
        rig : RigModel
        z, p, ua, md : numpy.ndarray
            Deflection (m), chamber pressure (Pa, abs) and the add-on states of the compiled
            step (force, N; spool flow, kg/s) at each sample.
        """
        raise NotImplementedError

    def limit_hits(self, rig: RigModel, force, p) -> dict[str, int]:
        """Samples of a closed-loop trace outside the actuator's limits, by the limit's name.

        Parameters
        ----------
        rig : RigModel
        force, p : numpy.ndarray
            The actuator's force on the platform (N) and the chamber pressure (Pa, abs).
        """
        raise NotImplementedError

    def describe_limits(self) -> str:
        """One sentence of its limits (for the README of an exported controller)."""
        raise NotImplementedError


@dataclass(frozen=True)
class Force(_ForceAddOn, Actuator):
    """A force actuator (voice coil) in parallel with the spring; the chamber stays sealed.

    The force follows the command through a current loop (first order, ``tau``), limited to
    ``|u| <= f_max`` and ``|u'| <= rate_max`` (fields of :class:`pneustudy.rig.ForceActuator`).

    Attributes
    ----------
    f_max, rate_max, tau : float
        Force limit (N), slew-rate limit (N/s), current-loop time constant (s).
    """

    name: ClassVar[str] = "force"
    family: ClassVar[str] = "force"
    sealed: ClassVar[bool] = True
    options: ClassVar[dict[str, str]] = {"f_max": "f_max", "rate_max": "rate_max", "tau_force": "tau"}
    limit_option: ClassVar[str] = "f_max"
    unit: ClassVar[str] = "N"
    command_text: ClassVar[str] = "force command to the voice coil"
    states: ClassVar[tuple[str, ...]] = ("ua",)
    force_state: ClassVar[str] = "ua"

    def __post_init__(self) -> None:
        check_range("f_max", self.f_max, 0, 1e5, lo_open=True, unit="N")
        check_range("rate_max", self.rate_max, 0, 1e9, lo_open=True, unit="N/s")
        check_range("tau_force", self.tau, 1e-6, 0.1, unit="s")

    @property
    def slew_limit(self) -> float:
        """``rate_max`` (N/s)."""
        return self.rate_max

    def response(self, rig: RigModel, s: complex) -> complex:
        """The current loop: ``1 / (1 + s tau)``.

        Parameters
        ----------
        rig : RigModel
        s : complex
        """
        return 1.0 / (self.tau * s + 1.0)

    def _abcd(self, rig: RigModel):
        # ua' = (u - ua) / tau; F = ua; the sealed chamber: p = -(k_gas / (n A_ef)) z
        A = np.array([[-1.0 / self.tau]])
        B = np.array([[1.0 / self.tau, 0.0, 0.0]])
        C = np.array([[1.0], [0.0]])
        D = np.array([[0.0, 0.0, 0.0], [0.0, -rig.k_gas / (rig.n * rig.A_ef), 0.0]])
        return A, B, C, D

    def casadi_rhs(self, rig: RigModel, x, idx: dict, w, V, drive):
        """The nonlinear sealed gas force plus the actuator force ``drive`` (its state is stepped exactly).

        Parameters
        ----------
        rig, x, idx, w, V, drive
            As :meth:`Actuator.casadi_rhs`.
        """
        Fg = rig.n * laws.gas_force(laws.polytropic_pressure(rig.P_eq, rig.V_eq, V, rig.lam), rig.P_eq, rig.A_ef)
        return Fg + drive, {idx["ua"]: 0.0}

    def casadi_step(self, f, x, up, Ts: float, idx: dict):
        """RK4 with the current loop's force exact (``ua(t) = up + (ua - up) e^(-t/tau)``).

        Parameters
        ----------
        f, x, up, Ts, idx
            As :meth:`Actuator.casadi_step`.
        """
        iua = idx["ua"]
        ua0 = x[iua]

        def ua_at(t):
            return up + (ua0 - up) * math.exp(-t / self.tau)

        k1 = f(x, ua_at(0.0))
        k2 = f(x + Ts / 2 * k1, ua_at(Ts / 2))
        k3 = f(x + Ts / 2 * k2, ua_at(Ts / 2))
        k4 = f(x + Ts * k3, ua_at(Ts))
        xn = x + Ts / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xn[iua] = ua_at(Ts)
        return xn

    def trace_flow_force(self, rig: RigModel, z, p, ua, md) -> tuple[np.ndarray, np.ndarray]:
        """No flow; the force is the current loop's state ``ua``.

        Parameters
        ----------
        rig, z, p, ua, md
            As :meth:`Actuator.trace_flow_force`.
        """
        return np.zeros(len(ua)), ua

    def limit_hits(self, rig: RigModel, force, p) -> dict[str, int]:
        """Samples with ``|force| > f_max``.

        Parameters
        ----------
        rig, force, p
            As :meth:`Actuator.limit_hits`.
        """
        return {"force": int(np.sum(np.abs(np.asarray(force)) > self.f_max * (1 + 1e-9)))}

    def describe_limits(self) -> str:
        """The force and slew limits."""
        return f"+-{self.f_max:g} N (slew {self.rate_max:g} N/s)"


@dataclass(frozen=True)
class Valve(_ValveAddOn, Actuator):
    """A proportional flow valve on the chamber; the chamber pressure becomes a state.

    The commanded mass flow is clipped to ``mdot_max``, follows the spool lag ``tau`` and is
    limited by the ISO 6358 flow from ``p_supply`` in or to the ambient out (fields of
    :class:`pneustudy.rig.Valve`).

    Attributes
    ----------
    mdot_max, tau, C_valve, b_valve, p_supply, RT, rho_anr : float
        As :class:`pneustudy.rig.Valve`: flow limit (kg/s), spool lag (s), sonic conductance
        (m^3/(s Pa)), critical ratio, supply (Pa, abs), ``R T`` (J/kg), ANR density (kg/m^3).
    """

    name: ClassVar[str] = "valve"
    family: ClassVar[str] = "valve"
    sealed: ClassVar[bool] = False
    options: ClassVar[dict[str, str]] = {"mdot_max": "mdot_max", "tau_valve": "tau", "C_valve": "C_valve",
                                         "b_valve": "b_valve", "p_supply": "p_supply"}
    limit_option: ClassVar[str] = "mdot_max"
    unit: ClassVar[str] = "kg/s"
    command_text: ClassVar[str] = "mass-flow command to the proportional valve"
    states: ClassVar[tuple[str, ...]] = ("dP", "md")
    force_state: ClassVar[str] = "dP"

    def __post_init__(self) -> None:
        check_range("mdot_max", self.mdot_max, 0, 1.0, lo_open=True, unit="kg/s")
        check_range("tau_valve", self.tau, 1e-5, 1.0, unit="s")
        check_range("C_valve", self.C_valve, 0, 1e-5, lo_open=True, unit="m^3/(s Pa)")
        check_range("b_valve", self.b_valve, 0, 1, hi_open=True)
        check_range("p_supply", self.p_supply, 0, 1e7, lo_open=True, unit="Pa (absolute)")

    def check(self, rig: RigModel) -> None:
        """The supply must exceed the chamber's static pressure.

        Parameters
        ----------
        rig
            As :meth:`Actuator.check`.
        """
        check_range("p_supply", self.p_supply, rig.P_eq, 1e7, lo_open=True, unit="Pa (absolute)")

    def capacity(self, rig: RigModel, p: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ISO 6358 flow of the fully open valve into and out of the chamber (:func:`pneustudy.laws.valve_capacity`).

        Parameters
        ----------
        rig, p
            As :meth:`Actuator.capacity`.
        """
        P = np.asarray(p, dtype=float)
        q_in, q_out = laws.valve_capacity(P, self.p_supply, rig.p_atm, self.C_valve, self.rho_anr, self.b_valve)
        return np.asarray(q_in, dtype=float), np.asarray(q_out, dtype=float)

    def command_bounds(self, rig: RigModel, p: float) -> tuple[float, float]:
        """``mdot_max`` and 90 % of the flow the valve can pass at ``p``.

        Parameters
        ----------
        rig, p
            As :meth:`Actuator.command_bounds`.
        """
        q_in, q_out = self.capacity(rig, p)
        lim = self.limit
        return -min(lim, 0.9 * float(q_out)), min(lim, 0.9 * float(q_in))

    def command_bounds_casadi(self, rig: RigModel, p, ca):
        """:meth:`command_bounds` on a casadi pressure symbol.

        Parameters
        ----------
        rig, p, ca
            As :meth:`Actuator.command_bounds_casadi`.
        """
        b = self.b_valve

        def psi(r):
            r = ca.fmin(ca.fmax(r, 0.0), 1.0)
            x = ca.fmin(ca.fmax((r - b) / (1.0 - b), 0.0), 1.0)
            return ca.sqrt(1.0 - x * x)

        k = self.C_valve * self.rho_anr
        q_in = ca.if_else(p < self.p_supply, k * self.p_supply * psi(p / self.p_supply), 0.0)
        q_out = ca.if_else(p > rig.p_atm, k * p * psi(rig.p_atm / ca.fmax(p, 1.0)), 0.0)
        lim = self.limit
        return -ca.fmin(lim, 0.9 * q_out), ca.fmin(lim, 0.9 * q_in)

    def gas_gain(self, rig: RigModel) -> float:
        """``lambda R T / V_eq``: pressure rate per unit mass flow of its supply air at equilibrium (Pa/kg).

        Parameters
        ----------
        rig
            As ``Actuator.gas_gain``.
        """
        return rig.lam * self.RT / rig.V_eq

    def response(self, rig: RigModel, s: complex) -> complex:
        """Flow through the spool lag into the chamber: ``n A_ef (lambda R T / V_eq) / (s (1 + s tau))``.

        Parameters
        ----------
        rig, s
            As :meth:`Actuator.response`.
        """
        return rig.n * rig.A_ef * self.gas_gain(rig) / (s * (self.tau * s + 1.0))

    def _abcd(self, rig: RigModel):
        # dP' = (lambda / V_eq)(R T md - P_eq V_slope w), md' = (u - md) / tau; F = n A_ef dP, p = dP
        A = np.array([[0.0, self.gas_gain(rig)], [0.0, -1.0 / self.tau]])
        B = np.array([[0.0, 0.0, -rig.lam * rig.P_eq * rig.V_slope / rig.V_eq], [1.0 / self.tau, 0.0, 0.0]])
        C = np.array([[rig.n * rig.A_ef, 0.0], [1.0, 0.0]])
        return A, B, C, np.zeros((2, 3))

    def casadi_rhs(self, rig: RigModel, x, idx: dict, w, V, drive):
        """The pressure state's force; the polytropic energy balance and the spool driven by ``drive``.

        Parameters
        ----------
        rig, x, idx, w, V, drive
            As :meth:`Actuator.casadi_rhs`.
        """
        idp, imd = idx["dP"], idx["md"]
        gain = self.gas_gain(rig)
        dP = rig.lam / V * (gain * rig.V_eq / rig.lam * x[imd] - (rig.P_eq + x[idp]) * rig.V_slope * w)
        return rig.n * rig.A_ef * x[idp], {idp: dP, imd: (drive - x[imd]) / self.tau}

    def trace_flow_force(self, rig: RigModel, z, p, ua, md) -> tuple[np.ndarray, np.ndarray]:
        """The spool flow limited by the ISO 6358 capacity; the force of the pressure above the sealed law.

        Parameters
        ----------
        rig, z, p, ua, md
            As :meth:`Actuator.trace_flow_force`.
        """
        flow = np.asarray(laws.delivered_flow(md, p, self.p_supply, rig.p_atm, self.C_valve, self.rho_anr,
                                              self.b_valve), dtype=float)
        V = rig.V_con + rig.V_slope * (rig.L2 + z)
        force = rig.n * rig.A_ef * (p - laws.polytropic_pressure(rig.P_eq, rig.V_eq, V, rig.lam))
        return flow, force

    def limit_hits(self, rig: RigModel, force, p) -> dict[str, int]:
        """Samples with the chamber at or below ambient or at or above the supply.

        Parameters
        ----------
        rig, force, p
            As :meth:`Actuator.limit_hits`.
        """
        p = np.asarray(p)
        return {"pressure": int(np.sum((p <= rig.p_atm) | (p >= self.p_supply)))}

    def describe_limits(self) -> str:
        """The flow limit and the ISO 6358 capacity."""
        return (f"+-{self.mdot_max * 1e3:g} g/s and the ISO 6358 flow the valve can pass at the "
                f"measured pressure (supply {self.p_supply / 1e5:g} bar, exhaust to ambient)")


#: The actuators by name.
ACTUATORS: dict[str, type] = {}


def register(cls: type) -> type:
    """Add an actuator class to :data:`ACTUATORS` under its ``name`` (usable as a decorator).

    Parameters
    ----------
    cls : type
        A frozen dataclass that subclasses :class:`Actuator` and a rig add-on
        (:class:`pneustudy.rig.ForceActuator` or :class:`pneustudy.rig.Valve`).
    """
    if not (isinstance(cls, type) and issubclass(cls, Actuator) and issubclass(cls, (_ForceAddOn, _ValveAddOn))):
        raise ValueError(f"actuator: {cls!r} is not an Actuator on a rig add-on (ForceActuator or Valve)")
    ACTUATORS[cls.name] = cls
    return cls


register(Force)
register(Valve)


def names() -> tuple[str, ...]:
    """Names of the registered actuators (the ``--actuator`` choices)."""
    return tuple(ACTUATORS)


def get(name: str) -> type:
    """The actuator class registered under ``name``.

    Parameters
    ----------
    name : str
    """
    try:
        return ACTUATORS[name]
    except (KeyError, TypeError):
        raise ValueError(f"actuator: {name!r} is not allowed; allowed: {', '.join(ACTUATORS)}") from None


def resolve(actuator: "str | type | Actuator", **options: Any) -> Actuator:
    """An actuator object from a name, a class or an object, with options (plant names) replaced.

    Parameters
    ----------
    actuator : str, type or Actuator
    **options
        Its options (``f_max``, ``tau_valve`` ...).
    """
    if isinstance(actuator, Actuator):
        return actuator.with_options(**options) if options else actuator
    cls = actuator if isinstance(actuator, type) and issubclass(actuator, Actuator) else get(actuator)
    return cls.from_options(**options)


def option_names() -> tuple[str, ...]:
    """Every option of every registered actuator (plant names)."""
    out: list[str] = []
    for cls in ACTUATORS.values():
        out += [k for k in cls.options if k not in out]
    return tuple(out)
