"""Actuated plants: the rig with a force actuator or a proportional valve (private module).

Both plants are the nonlinear rig of Eq 18-25 with an actuator added, resolved into SI numbers
from a :class:`~pneustudy.params.ParameterSet` at a payload and an absolute pressure:

``m X0'' = n [(P - P0) A_ef + F_rub,el(H)] - n b D^a z - k_s z + F_pre - m g + F_c + u``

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

The fractional term ``b D^a z = b D^(a-1) z'`` (``1 < a < 2``) is realised by Oustaloup
states (:func:`pneustudy.fractional.oustaloup_zpk`) on ``z'``: a wide, high-order band for the
"truth" plant that closed-loop evaluation integrates, and a narrow, low-order one for the
controller design models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import scipy.linalg

from .. import fractional, params as _params, spring, units
from .._validate import check_positive, check_range
from ..params import ParameterSet

#: Specific gas constant of air (J/(kg K)).
R_AIR = 287.05
#: Supply air temperature (K).
T_SUPPLY = 293.15
#: Density of air at ANR reference conditions (kg/m^3), ISO 8778 (20 degC, 1 bar abs).
RHO_ANR = 1.185

ACTUATORS = ("force", "valve")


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


@dataclass(frozen=True)
class Plant:
    """An actuated rig at one operating point: SI numbers, actuator limits, sensors.

    Build it with :func:`force_plant` or :func:`valve_plant`; change a field with
    :meth:`with_`. All quantities SI; pressures absolute.

    Attributes
    ----------
    actuator : {'force', 'valve'}
        Which actuator drives the platform.
    params : ParameterSet
        The operating point (payload and pressure already set).
    m, n : float
        Moving mass (kg) and number of springs.
    L2, A_ef, V_con, V_slope : float
        Equilibrium height (m), effective area (m^2), volume law ``V = V_con + V_slope H``.
    P_eq, V_eq, lam, p_atm : float
        Sealed pressure at ``H = L2`` (Pa), its volume (m^3), polytropic index, ambient (Pa).
    C_rub, c2_rub, h0 : float
        Rubber elastic stiffness ``k_x(h) = C_rub h / (h^2 + c2_rub)`` above ``h0`` (Eq 17, 21).
    b, alpha : float
        Fractional Kelvin-Voigt coefficient (per spring) and order (Eq 12).
    k_support, F_fric, F_pre, g : float
        Support stiffness (N/m), Coulomb friction limit ``2 f m0 g`` (N, Eq 19), preload that
        balances the static load (N), gravity (m/s^2).
    v_smooth : float
        Velocity scale of the tanh-smoothed friction (m/s).
    f_max, rate_max, tau_force : float
        Force actuator: limit (N), slew-rate limit (N/s), current-loop time constant (s).
    mdot_max, tau_valve, C_valve, b_valve, p_supply : float
        Valve: commanded flow limit (kg/s), spool time constant (s), ISO 6358 sonic
        conductance (m^3/(s Pa)) and critical pressure ratio, supply pressure (Pa abs).
    stroke : float
        Largest allowed ``|z|`` (m): the end-stop margin that controllers must respect.
    sensors : Sensors
        Noise and timing of the measurement.
    truth_order, truth_band : int, tuple of float
        Oustaloup order and band (rad/s) of the fractional term in the evaluated plant.
    """

    actuator: str
    params: ParameterSet
    m: float
    n: float
    L2: float
    A_ef: float
    V_con: float
    V_slope: float
    P_eq: float
    V_eq: float
    lam: float
    p_atm: float
    C_rub: float
    c2_rub: float
    h0: float
    b: float
    alpha: float
    k_support: float
    F_fric: float
    F_pre: float
    g: float
    v_smooth: float = 1e-3
    f_max: float = 100.0
    rate_max: float = 2e5
    tau_force: float = 3e-4
    mdot_max: float = 3e-3
    tau_valve: float = 5e-3
    C_valve: float = 2.8e-8
    b_valve: float = 0.3
    p_supply: float = 7e5
    stroke: float = 15e-3
    sensors: Sensors = field(default_factory=Sensors)
    truth_order: int = 5
    truth_band: tuple[float, float] = (2 * math.pi * 0.005, 4.0e4)

    def __post_init__(self) -> None:
        if self.actuator not in ACTUATORS:
            raise ValueError(f"actuator: {self.actuator!r} is not allowed; allowed: {', '.join(ACTUATORS)}")
        check_range("f_max", self.f_max, 0, 1e5, lo_open=True, unit="N")
        check_range("rate_max", self.rate_max, 0, 1e9, lo_open=True, unit="N/s")
        check_range("tau_force", self.tau_force, 1e-6, 0.1, unit="s")
        check_range("mdot_max", self.mdot_max, 0, 1.0, lo_open=True, unit="kg/s")
        check_range("tau_valve", self.tau_valve, 1e-5, 1.0, unit="s")
        check_range("C_valve", self.C_valve, 0, 1e-5, lo_open=True, unit="m^3/(s Pa)")
        check_range("b_valve", self.b_valve, 0, 1, hi_open=True)
        check_range("p_supply", self.p_supply, self.P_eq, 1e7, lo_open=True, unit="Pa (absolute)")
        check_range("stroke", self.stroke, 0, self.L2, lo_open=True, hi_open=True, unit="m")
        if not 1.0 < self.alpha < 2.0:
            raise ValueError(f"alpha: {self.alpha:g} is out of range for the active plants; allowed (1, 2) "
                             "(the rubber term is realised as D^(a-1) of z')")
        if not isinstance(self.sensors, Sensors):
            raise ValueError("sensors: expected a Sensors instance")
        if isinstance(self.truth_order, bool) or self.truth_order not in range(1, 13):
            raise ValueError(f"truth_order: {self.truth_order!r} is out of range; allowed 1..12")
        # the explicit RK4 of the evaluation must be stable on the fastest filter pole
        if self.truth_band[1] * self.dt_sub > 2.5:
            raise ValueError(f"truth_band: upper edge {self.truth_band[1]:g} rad/s is too fast for "
                             f"the integration sub-step {self.dt_sub:g} s; allowed <= {2.5 / self.dt_sub:g}")

    # ---------------------------------------------------------------------------------------
    @property
    def Ts(self) -> float:
        """Control period (s)."""
        return self.sensors.Ts

    @property
    def substeps(self) -> int:
        """RK4 sub-steps per control period (sub-step 50 us or shorter)."""
        return max(1, int(math.ceil(self.Ts / 5e-5 - 1e-9)))

    @property
    def dt_sub(self) -> float:
        """Integration sub-step (s)."""
        return self.Ts / self.substeps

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
    def pressure_bar(self) -> float:
        """Equilibrium chamber pressure (bar, absolute)."""
        return self.P_eq / units.BAR

    def with_(self, **changes) -> "Plant":
        """Copy with fields replaced (validated); e.g. ``plant.with_(f_max=50.0)``.

        Parameters
        ----------
        **changes
            Field names and new values.
        """
        return replace(self, **changes)

    def at(self, mass_kg: float, pressure_bar: float) -> "Plant":
        """The same actuator, limits and sensors at another payload (kg) and absolute pressure (bar).

        Parameters
        ----------
        mass_kg, pressure_bar : float
            Operating point.
        """
        return make_plant(self.actuator, mass_kg, pressure_bar, params=self.params,
                          **{k: getattr(self, k) for k in _ACTUATOR_FIELDS})

    # ---------------------------------------------------------------------------------------
    def truth_filter(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Zeros, poles and gain of the evaluated plant's approximation of ``s^(a - 1)``.

        Returns
        -------
        zeros, poles : numpy.ndarray
            Real, negative (rad/s).
        gain : float
        """
        return _filter_zpk(self.alpha, self.truth_order, self.truth_band)

    def kernel_params(self) -> np.ndarray:
        """Packed float vector of the plant for the compiled integrator (see ``_kernel``)."""
        return np.array([
            self.m, self.n, self.L2, self.A_ef, self.V_con, self.V_slope, self.P_eq, self.V_eq,
            self.lam, self.p_atm, self.C_rub, self.c2_rub, self.h0, self.b, self.k_support,
            self.F_fric, self.F_pre, self.g, self.v_smooth, self.f_max, self.rate_max,
            self.tau_force, self.mdot_max, self.tau_valve, self.C_valve, self.b_valve,
            self.p_supply, R_AIR * T_SUPPLY, RHO_ANR, 1.0 if self.actuator == "valve" else 0.0,
        ])

    def describe(self) -> dict[str, float | str]:
        """The plant's headline numbers (SI) as a dict: stiffnesses, natural frequency, limits."""
        return {
            "actuator": self.actuator, "mass_kg": self.mass_kg, "pressure_bar": self.pressure_bar,
            "k_gas_N_per_m": self.k_gas, "k_rubber_N_per_m": self.k_rubber,
            "f_n_Hz": math.sqrt(self.k_static / self.m) / (2 * math.pi),
            "limit": self.limit, "stroke_m": self.stroke, "Ts_s": self.Ts,
        }


_ACTUATOR_FIELDS = ("f_max", "rate_max", "tau_force", "mdot_max", "tau_valve", "C_valve",
                    "b_valve", "p_supply", "stroke", "sensors", "truth_order", "truth_band",
                    "v_smooth")


def _filter_zpk(alpha: float, order: int, band: tuple[float, float]) -> tuple[np.ndarray, np.ndarray, float]:
    if not 1.0 < alpha < 2.0:
        # the plants are written for the study's 1 < a < 2 (D^a z = D^(a-1) z'); a <= 1 would
        # put the filter on z instead
        raise ValueError(f"alpha: {alpha:g} is out of range for the active plants; allowed (1, 2)")
    z, p, g, k = fractional.oustaloup_zpk(alpha, band[0], band[1], order)
    assert k == 1
    return np.real(z), np.real(p), float(g)


def make_plant(actuator: Literal["force", "valve"], mass_kg: float = 10.0, pressure_bar: float = 1.2,
               *, params: ParameterSet | None = None, **limits) -> Plant:
    """Build the actuated rig at a payload and absolute pressure from a parameter set.

    Parameters
    ----------
    actuator : {'force', 'valve'}
    mass_kg : float
        Payload (kg), ``(0, 1000]``.
    pressure_bar : float
        Equilibrium chamber pressure (bar, absolute), above ambient.
    params : ParameterSet, optional
        Default ``params.load("baseline")`` (the study's adopted passive parameters).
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
    base = _params.load("baseline") if params is None else params
    p = base.operating_point(mass_kg=mass_kg, pressure_bar=pressure_bar)
    geom, gas, rub, rig = p.geometry, p.gas, p.rubber, p.rig
    e2 = geom.eps2
    C = rub.E * rub.thickness * math.pi * (1.0 / e2 - 1.0) * geom.dm / math.log(1.0 / e2)
    return Plant(
        actuator=actuator, params=p, m=rig.moving_mass, n=float(rig.n_springs), L2=geom.L2,
        A_ef=geom.A_ef, V_con=spring.chamber_volume_const(geom), V_slope=spring.volume_slope(geom),
        P_eq=gas.pressure_abs, V_eq=float(spring.chamber_volume(geom)), lam=gas.polytropic_index,
        p_atm=gas.p_atm, C_rub=C, c2_rub=((geom.D1 - geom.dm) / 2.0) ** 2, h0=rub.h0, b=rub.b,
        alpha=rub.alpha, k_support=rig.support_stiffness,
        F_fric=2.0 * rig.friction * rig.payload * units.G, F_pre=float(spring.static_imbalance(p)),
        g=units.G, **limits)


def force_plant(mass_kg: float = 10.0, pressure_bar: float = 1.2, *, params: ParameterSet | None = None,
                **limits) -> Plant:
    """The rig with a force actuator (voice coil) in parallel with the spring; see :func:`make_plant`.

    Parameters
    ----------
    mass_kg, pressure_bar : float
        Payload (kg) and absolute pressure (bar).
    params : ParameterSet, optional
        Default: the baseline set.
    **limits
        Plant fields, e.g. ``f_max=100.0`` (N), ``rate_max=5e4`` (N/s).
    """
    return make_plant("force", mass_kg, pressure_bar, params=params, **limits)


def valve_plant(mass_kg: float = 10.0, pressure_bar: float = 1.2, *, params: ParameterSet | None = None,
                **limits) -> Plant:
    """The rig with a proportional flow valve on the chamber; see :func:`make_plant`.

    Parameters
    ----------
    mass_kg, pressure_bar : float
        Payload (kg) and absolute pressure (bar).
    params : ParameterSet, optional
        Default: the baseline set.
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
    ``v0`` (m/s), the fractional filter states ``xf*``, the actuator state(s) (``ua``, N, for
    the force plant; ``dP``, Pa, and ``md``, kg/s, for the valve), the bogie velocity ``vi``
    (m/s; integrated from the measured bogie acceleration with a slow leak, which makes the
    absolute velocities observable) and, with a one-sample delay, the previous command
    ``uprev``. ``x+ = A x + B u + G ai`` with ``ai`` the measured bogie acceleration (held
    over the sample). Output rows ``c`` (``y = c @ x``) are in ``out``.

    Attributes
    ----------
    A, B, G : numpy.ndarray
        Discrete dynamics; ``B`` and ``G`` are ``(nx, 1)``.
    names : tuple of str
        State names.
    out : dict of str to numpy.ndarray
        Output rows: ``'a0'`` (m/s^2), ``'z'`` (m), ``'p'`` (Pa, deviation from ``P_eq``),
        ``'v0'``, ``'vi'``, ``'w'`` (``z'``, m/s), ``'force'`` (actuator force on the platform, N).
    Ts : float
        Sample period (s).
    delay : int
        Input delay in samples (0 or 1) included in ``A, B``.
    cont : tuple of numpy.ndarray
        Continuous ``(Ac, Bc, Gc)`` of the states before ``uprev``.
    npx : int
        Number of physical plant states (before ``vi``).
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
        """
        return self.names.index(name)


def design_model(plant: Plant, *, order: int = 2, band: tuple[float, float] = (1.0, 6.0e3),
                 delay: int | None = None, leak_hz: float = 0.1) -> DesignModel:
    """Linearise the plant at equilibrium and discretise it (ZOH) for controller design.

    Continuous model (states ``[z, v0, xf..., actuator, vi]``, input ``u`` applied to the
    actuator, measured bogie acceleration ``ai``)::

        a0  = (-k z - n b (C_f xf + D_f (v0 - vi)) + F_act) / m     F_act = ua  or  n A_ef dP
        z'  = v0 - vi,  v0' = a0,  xf' = A_f xf + B_f (v0 - vi)      (Oustaloup of s^(a-1))
        ua' = (u - ua) / tau_force                                   (force)
        dP' = (lambda / V_eq)(R T md - P_eq V_slope (v0 - vi)),  md' = (u - md) / tau_valve
        vi' = ai - 2 pi leak_hz vi

    with ``k = k_gas + k_rubber + k_support`` for the force plant (sealed chamber) and
    ``k = k_rubber + k_support`` for the valve (the gas term is the ``dP`` state). The leak
    on ``vi`` stands for the high-pass that any integration of a real accelerometer needs.
    With ``delay = 1`` the state ``uprev`` holds the command that acts during the sample.

    Parameters
    ----------
    plant : Plant
    order : int
        Oustaloup order of the design model (``2 order + 1`` filter states).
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
    k = plant.k_rubber + plant.k_support + (0.0 if valve else plant.k_gas)
    nb = plant.n * plant.b
    na = 2 if valve else 1
    npx = 2 + nf + na
    nc = npx + 1  # + vi
    iv, ia, ivi = 1, 2 + nf, npx
    Ac = np.zeros((nc, nc))
    Bc = np.zeros(nc)
    Gc = np.zeros(nc)
    rel = np.zeros(nc)  # z' = v0 - vi
    rel[iv], rel[ivi] = 1.0, -1.0
    a0 = np.zeros(nc)
    a0[0] = -k / plant.m
    a0 += -nb * Df / plant.m * rel
    a0[2:2 + nf] = -nb * Cf / plant.m
    a0[ia] = plant.n * plant.A_ef / plant.m if valve else 1.0 / plant.m
    Ac[0] = rel
    Ac[iv] = a0
    Ac[2:2 + nf, 2:2 + nf] = Af
    Ac[2:2 + nf] += np.outer(Bf, rel)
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
    names = ["z", "v0"] + [f"xf{i}" for i in range(nf)] + (["dP", "md"] if valve else ["ua"]) + ["vi"]
    names += ["uprev"] if delay else []

    def row(vec):
        r = np.zeros(n)
        r[:nc] = vec
        return r

    unit = np.eye(nc)
    out = {"a0": row(a0), "z": row(unit[0]), "v0": row(unit[iv]), "vi": row(unit[ivi]), "w": row(rel)}
    if valve:
        out["p"] = row(unit[ia])
        out["force"] = row(plant.n * plant.A_ef * unit[ia])
    else:  # sealed chamber: dP = -(k_gas / (n A_ef)) z
        out["p"] = row(-plant.k_gas / (plant.n * plant.A_ef) * unit[0])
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
    """Continuous ``(A, B, C, D)`` of the Oustaloup filter for ``s^(a-1)`` used in the plant.

    Parameters
    ----------
    plant : Plant
    order, band : optional
        Default: the plant's truth order and band.
    """
    zf, pf, gf = _filter_zpk(plant.alpha, plant.truth_order if order is None else order,
                             plant.truth_band if band is None else band)
    return _cascade(zf, pf, gf)
