"""The nonlinear test rig, Eq 18-25: forces on the floating platform and its state derivative.

Pure functions (numpy or plain floats) and one frozen dataclass, :class:`RigModel`, holding
the resolved SI numbers an integrator needs. Time integration lives in
:mod:`pneustudy.simulate`; this module knows nothing about time steps.

This is the one model of the rig. The nonlinear simulator (:func:`pneustudy.simulate.simulate`,
:class:`~pneustudy.simulate.RigStepper`) and the active plants (:mod:`pneustudy.active`, which
step the same compiled step with an actuator add-on, :class:`ForceActuator` or
:class:`Valve`) consume :class:`RigModel`; the force laws are :mod:`pneustudy.laws` (called
here, by :mod:`pneustudy.spring`, compiled by the kernels, and by the casadi models); the
linear models (:mod:`pneustudy.linear`, the active design models) linearise the same
equations about the static equilibrium.

Conventions (one per quantity)
------------------------------
* **Moving mass**: ``m_total`` = payload + platform, everything the spring carries (Eq 25,
  26); ``m_plat`` = the mass in the platform's own equation: the platform alone with a
  compliant mount (``rig.platform_mass``), else ``m_total``. (``pneustudy.active.Plant.m``
  is ``m_plat``; ``Plant.m_total`` is ``m_total``.)
* **Mount deflection** ``q``: the payload's displacement relative to the platform, measured
  from the *unloaded* mount (at rest ``q = -m0 g / k_c``, :attr:`RigModel.q_static`), in the
  simulator, the stepper and the active plants alike; the linear and design models use its
  deviation from the static sag.
* **Deflection** ``z = X0 - Xi`` (platform minus bogie, up positive), in the simulator, the
  linear models (:func:`pneustudy.linear.plant_model`), the actuators' linear blocks
  (:mod:`pneustudy.actuators`) and the active design models alike; ``w = z'``.
* **Friction** (Eq 19): Coulomb, ``2 f m0 g``, set-valued (true stick-slip) in every time
  stepping of the rig, on the absolute platform velocity unless ``friction_on="relative"``;
  ``friction_model="tanh"`` is an explicit alternative, never a silent default. Linear and
  design models leave it out.
* **Fractional history**: ``D^a z`` with the deflection at rest before ``t = 0`` (zero
  history), discretised by the second-order weighted shifted Grunwald-Letnikov formula with
  an exponential-sum tail (:mod:`pneustudy.fractional`, :mod:`pneustudy.simulate`); rational
  (Oustaloup) approximations appear only in the linear and design models.

Coordinates and model
---------------------
The bogie displacement ``Xi(t)`` is prescribed (up positive); the platform displacement is
``X0``; the deflection is ``z = X0 - Xi`` and the floating height ``H = L2 + z`` (Eq 20, 23).
The platform equation (Eq 18, 25), with ``m = rig.moving_mass`` and ``n = rig.n_springs``::

    m X0'' = n [F_gas(H) + F_rub,el(H)] - n b D^a z - c_in z' - k_s z
             + F_pre - m g + F_c + u                                            (Eq 25)

* ``F_gas = (P(H) - P0) A_ef`` (Eq 10, 22) with ``P`` polytropic from the sealed state
  ``gas.pressure_abs`` at ``H = L2`` and the exact volume of Eq 6: nonlinear, not the
  linearised ``k_g z`` that Eq 22 writes.
* Eq 21 as printed integrates ``k_x (h - h0)`` and ``b D^a h`` over ``h`` from 0 to ``H``:
  dimensionally that is N*m (stiffness times length squared), not a force. We implement what
  the text says it means: the elastic part is inactive (slack) below the activation length
  ``h0`` and has the stiffness ``k_x(h)`` of Eq 17 above it,
  ``F_rub,el = -integral_{h0}^{H} k_x(h) dh`` (:func:`pneustudy.spring.rubber_elastic_force`),
  and the viscoelastic part is the fractional Kelvin-Voigt term ``-b D^a z`` of Eq 12 on the
  deflection (0 in the past, so the Grunwald-Letnikov history of a resting rig is 0), active
  at every height.
* Coulomb friction of the two linear bearings, Eq 19: ``F_c = -2 f m0 g sign(X0')`` with the
  payload ``m0 = rig.payload``, on the absolute platform velocity (``friction_on="absolute"``)
  or, as an alternative model, on ``z'`` (``"relative"``). With ``friction_model="coulomb"``
  the integrator treats it as set-valued (true stick-slip, the platform sticks with exactly
  zero velocity while the other forces stay within ``2 f m0 g``); ``"tanh"`` smooths it as
  ``-2 f m0 g tanh(v / v_smooth)``.
* ``c_in``: optional linear inlet damping (Eq 24), default 0 as in the paper.
* **Compliant mount** (``rig.mount_stiffness = k_c > 0``, the two-mass model of
  the family member ``mount``, set ``two_mass_phys``): the payload ``m0`` is a second body on a mount of stiffness ``k_c`` and viscous
  coefficient ``c_c = 2 zeta_c sqrt(k_c m0)`` on the platform, whose own mass
  ``M_p = rig.platform_mass`` (> 0) replaces ``m`` in Eq 25, and the sensor is on the
  platform. With ``q`` the payload displacement relative to the platform, measured from the
  unloaded mount, and ``v_p`` the payload velocity::

      M_p X0'' = (right-hand side of Eq 25 with M_p g) + k_c q + c_c (v_p - X0')
      m0 v_p'  = -k_c q - c_c (v_p - X0') - m0 g,        q' = v_p - X0'

  Gravity acts on both bodies; at rest the mount sags ``q = -m0 g / k_c`` and passes the
  payload's weight to the platform, so ``F_pre`` is the same as for a rigid mount. Friction
  (Eq 19) is still ``2 f m0 g`` on the platform velocity (the bearings carry the payload's
  weight through the platform). ``rig.mount_stiffness = 0`` is the one-mass rig above.
* ``F_pre``: the constant force of the rig's supports that makes ``z = 0`` the static
  equilibrium, ``F_pre = spring.static_imbalance(p)`` (``start="balanced"``, default). With
  ``start="settle"`` ``F_pre = 0`` and the platform is released from rest at ``H = L2``, so the
  run includes the settling transient; sensible only when ``(P - P0) A_ef ~ m g``.
* ``u``: an optional actuator force (active control).

End stops: the platform may move while ``H_min < H < H_max``; by default ``H_min = 0``
(platform on the bogie) and ``H_max = L1 + L2``; ``stroke=s`` narrows that to ``|z| < s``.
Leaving it, a non-positive chamber volume, or a non-finite state raises :class:`RigError`
saying what happened and when.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from . import laws, spring, units
from ._validate import check_nonneg, check_positive
from .params import ParameterSet

__all__ = ["RigError", "RigModel", "ForceActuator", "Valve", "spring_force", "forces", "derivative",
           "equilibrium", "check_state", "FRICTION_ON", "FRICTION_MODELS", "STARTS", "R_AIR", "T_SUPPLY",
           "RHO_ANR"]

#: Specific gas constant of air (J/(kg K)).
R_AIR = 287.05
#: Supply air temperature (K).
T_SUPPLY = 293.15
#: Density of air at ANR reference conditions (kg/m^3), ISO 8778 (20 degC, 1 bar abs).
RHO_ANR = 1.185

FRICTION_ON = ("absolute", "relative")
FRICTION_MODELS = ("coulomb", "tanh")
STARTS = ("balanced", "settle")


class RigError(RuntimeError):
    """The simulated rig left its physical range (end stop, volume, non-finite state)."""


@dataclass(frozen=True)
class RigModel:
    """Resolved SI numbers of the rig, everything an integration kernel needs.

    Build it with :meth:`from_params`. All forces in N, lengths in m, pressures in Pa (abs).

    Attributes
    ----------
    m_total, m0 : float
        Moving mass carried by the spring (payload + platform, kg) and the payload (kg);
        ``m0`` enters Eq 19 (and is the mounted body with a compliant mount). The mass in the
        platform's own equation is :attr:`m_plat`.
    n : float
        Number of springs in parallel.
    L2, A_ef : float
        Equilibrium floating height (m) and effective area (m^2, Eq 10).
    V_con, V_slope : float
        Volume ``V(H) = V_con + V_slope H`` (Eq 3, 5, 6), ``V_slope = A_ef (1+e2+e2^2)/3``.
    P_eq, V_eq, lam, p_atm : float
        Sealed state (``P_eq`` at ``V_eq = V(L2)``), polytropic index, ambient pressure P0.
    C_rub, c2_rub, h0 : float
        Eq 17 as ``k_x(h) = C_rub h / (h^2 + c2_rub)``; activation length ``h0`` (Eq 21).
    b, alpha : float
        Fractional Kelvin-Voigt coefficient (N s^a / m, per spring) and order (Eq 12).
    k_support, c_inlet : float
        Parallel support stiffness (N/m) and inlet damping (N s/m, Eq 24).
    F_fric : float
        Friction limit ``2 f m0 g`` (N, Eq 19).
    F_pre, g : float
        Support preload (N) and gravity (m/s^2).
    H_min, H_max : float
        End stops of the floating height (m).
    friction_on, friction_model : str
        ``'absolute'``/``'relative'`` and ``'coulomb'``/``'tanh'``.
    v_smooth : float
        Velocity scale of the tanh friction (m/s).
    start : str
        ``'balanced'`` or ``'settle'``.
    k_mount, c_mount : float
        Stiffness (N/m) and viscous coefficient (N s/m) of the payload's mount; ``k_mount = 0``
        is a rigid mount (one-mass rig).
    m_platform : float
        The platform's own mass (kg): the mass of Eq 25 when the mount is compliant.
    actuator : ForceActuator or Valve or None
        Actuator add-on of the active spring (None: the passive rig). The time-stepping
        kernels pack it separately (:func:`pneustudy._packing.pack_actuator`).
    """

    m_total: float
    m0: float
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
    c_inlet: float
    F_fric: float
    F_pre: float
    g: float
    H_min: float
    H_max: float
    friction_on: str = "absolute"
    friction_model: str = "coulomb"
    v_smooth: float = 1e-3
    start: str = "balanced"
    k_mount: float = 0.0
    c_mount: float = 0.0
    m_platform: float = 0.0
    actuator: "ForceActuator | Valve | None" = None

    @property
    def has_mount(self) -> bool:
        """Whether the payload rides on a compliant mount (a second degree of freedom)."""
        return self.k_mount > 0.0

    @property
    def m_plat(self) -> float:
        """Mass in the platform equation (kg): ``m_platform`` with a compliant mount, else ``m_total``."""
        return self.m_platform if self.has_mount else self.m_total

    @property
    def nb(self) -> float:
        """``n b``: the fractional coefficient of all ``n`` springs (N s^a / m)."""
        return self.n * self.b

    @property
    def relative_friction(self) -> float:
        """``1.0`` when friction acts on ``z'`` (``friction_on='relative'``), else ``0.0`` (packed flag)."""
        return 1.0 if self.friction_on == "relative" else 0.0

    @property
    def tanh_friction(self) -> float:
        """``1.0`` for the smoothed friction (``friction_model='tanh'``), else ``0.0`` (packed flag)."""
        return 1.0 if self.friction_model == "tanh" else 0.0

    @property
    def q_static(self) -> float:
        """Static mount deflection ``-m0 g / k_mount`` (m); 0 for a rigid mount."""
        return -self.m0 * self.g / self.k_mount if self.has_mount else 0.0

    @classmethod
    def from_params(cls, p: ParameterSet, *, start: Literal["balanced", "settle"] = "balanced",
                    friction_on: Literal["absolute", "relative"] = "absolute",
                    friction_model: Literal["coulomb", "tanh"] = "coulomb",
                    v_smooth: float = 1e-3, inlet_damping: float = 0.0,
                    stroke: float | None = None, g: float = units.G) -> "RigModel":
        """Resolve a :class:`~pneustudy.params.ParameterSet` into kernel numbers.

        Parameters
        ----------
        p : ParameterSet
        start : {'balanced', 'settle'}
            ``'balanced'``: supports add ``F_pre = spring.static_imbalance(p)`` so that
            ``z = 0`` is the static equilibrium. ``'settle'``: ``F_pre = 0``.
        friction_on : {'absolute', 'relative'}
            Eq 19 on ``X0'`` (paper) or on ``z'``.
        friction_model : {'coulomb', 'tanh'}
            Set-valued Coulomb (stick-slip) or tanh-smoothed with ``v_smooth`` (m/s).
        inlet_damping : float
            Linear damping on ``z'`` standing for Eq 24 (N s/m), default 0.
        stroke : float, optional
            Largest allowed ``|z|`` (m); default: ``0 < H < L1 + L2``.
        v_smooth : float
            Velocity scale of the tanh friction (m/s).
        g : float
            Gravity (m/s^2).

        Returns
        -------
        RigModel

        Raises
        ------
        ValueError
            Bad option, or a compliant mount (``rig.mount_stiffness > 0``) on a massless
            platform (``rig.platform_mass = 0``), which the simulator cannot integrate.
        """
        if start not in STARTS:
            raise ValueError(f"start: {start!r} is not allowed; allowed: {', '.join(STARTS)}")
        if friction_on not in FRICTION_ON:
            raise ValueError(f"friction_on: {friction_on!r} is not allowed; allowed: {', '.join(FRICTION_ON)}")
        if friction_model not in FRICTION_MODELS:
            raise ValueError(f"friction_model: {friction_model!r} is not allowed; allowed: "
                             f"{', '.join(FRICTION_MODELS)}")
        v_smooth = check_positive("v_smooth", v_smooth, unit="m/s")
        inlet_damping = check_nonneg("inlet_damping", inlet_damping, unit="N*s/m")
        geom, gas, rub, rig = p.geometry, p.gas, p.rubber, p.rig
        H_min, H_max = 0.0, geom.L1 + geom.L2
        if stroke is not None:
            stroke = check_positive("stroke", stroke, unit="m")
            H_min, H_max = max(H_min, geom.L2 - stroke), min(H_max, geom.L2 + stroke)
        c2 = laws.rubber_c2(geom.D1, geom.dm)
        C = laws.rubber_constant(rub.E, rub.thickness, geom.eps2, geom.dm)
        F_pre = float(spring.static_imbalance(p, g=g)) if start == "balanced" else 0.0
        if rig.has_mount and rig.platform_mass <= 0:
            raise ValueError("rig.platform_mass: must be > 0 with a compliant mount (rig.mount_stiffness > 0) "
                             "in the simulator; allowed (0, 1000] kg")
        k_mount = rig.mount_stiffness if rig.has_mount else 0.0
        return cls(
            m_total=rig.moving_mass, m0=rig.payload, n=float(rig.n_springs), L2=geom.L2, A_ef=geom.A_ef,
            V_con=spring.chamber_volume_const(geom), V_slope=spring.volume_slope(geom),
            P_eq=gas.pressure_abs, V_eq=float(spring.chamber_volume(geom)), lam=gas.polytropic_index,
            p_atm=gas.p_atm, C_rub=C, c2_rub=c2, h0=rub.h0, b=rub.b, alpha=rub.alpha,
            k_support=rig.support_stiffness, c_inlet=inlet_damping,
            F_fric=2.0 * rig.friction * rig.payload * g, F_pre=F_pre, g=g, H_min=H_min, H_max=H_max,
            friction_on=friction_on, friction_model=friction_model, v_smooth=v_smooth, start=start,
            k_mount=k_mount, c_mount=rig.mount_damping, m_platform=rig.platform_mass)

    def with_actuator(self, actuator: "ForceActuator | Valve | None") -> "RigModel":
        """This rig with an actuator add-on (see :class:`ForceActuator`, :class:`Valve`).

        Parameters
        ----------
        actuator : ForceActuator or Valve or None
            The add-on; None removes it.

        Returns
        -------
        RigModel
        """
        from dataclasses import replace

        return replace(self, actuator=actuator)

    def as_dict(self) -> dict:
        """The fields as a plain dict."""
        return asdict(self)

    @property
    def k_gas(self) -> float:
        """Linearised gas stiffness of the ``n`` sealed chambers at ``z = 0`` (N/m), Eq 11 corrected."""
        return float(-self.n * laws.gas_force_dz(self.P_eq, self.V_eq, self.lam, self.V_slope, self.A_ef))

    @property
    def k_rubber(self) -> float:
        """Linearised elastic rubber stiffness of the ``n`` connectors at ``z = 0`` (N/m), Eq 17 (0 below ``h0``)."""
        return float(-self.n * laws.rubber_elastic_dz(self.L2, self.C_rub, self.c2_rub, self.h0))

    @property
    def gas_gain(self) -> float:
        """``lambda R T / V_eq`` with supply air at ``T_SUPPLY``: pressure rate per unit mass flow (Pa/kg)."""
        return self.lam * R_AIR * T_SUPPLY / self.V_eq

    def dynamic_stiffness(self, s: complex) -> complex:
        """Linearised stiffness ``k_gas + k_rubber + k_support + n b s^alpha`` (N/m) at ``s`` (rad/s), Eq 12, 27.

        Parameters
        ----------
        s : complex
        """
        return self.k_gas + self.k_rubber + self.k_support + self.nb * s**self.alpha

    def sealed_at(self, p0: float) -> "RigModel":
        """This rig with the chamber sealed at the pressure ``p0`` (Pa, absolute) at ``z = 0``.

        Parameters
        ----------
        p0 : float
        """
        from dataclasses import replace

        return replace(self, P_eq=float(p0))

    def spring_deviation(self, z: float) -> float:
        """Gas and elastic rubber force of the ``n`` springs at ``z`` minus that at ``z = 0`` (N).

        Parameters
        ----------
        z : float
            Deflection (m).
        """
        Fg, Fr, _, _ = spring_force_scalar(float(z), *self._spring_args())
        return float(Fg + Fr - self._rest_force)

    @functools.cached_property
    def _rest_force(self) -> float:
        Fg0, Fr0, _, _ = spring_force_scalar(0.0, *self._spring_args())
        return Fg0 + Fr0

    @property
    def stiffness(self) -> float:
        """Static stiffness ``-dS/dz + k_s`` at ``z = 0`` (N/m), Eq 27 with the support."""
        return -spring_force_scalar(0.0, *self._spring_args())[2] + self.k_support

    def _spring_args(self) -> tuple:
        return (self.n, self.L2, self.V_con, self.V_slope, self.P_eq, self.V_eq, self.lam,
                self.p_atm, self.A_ef, self.C_rub, self.c2_rub, self.h0)


@dataclass(frozen=True)
class ForceActuator:
    """Add-on: a force actuator (voice coil) in parallel with the spring.

    The force ``u`` follows the command through a current loop (first order, ``tau``),
    limited to ``|u| <= f_max`` and ``|u'| <= rate_max``; it enters Eq 25 as ``u``.

    Attributes
    ----------
    f_max : float
        Force limit (N).
    rate_max : float
        Slew-rate limit (N/s).
    tau : float
        Current-loop time constant (s).
    """

    f_max: float = 100.0
    rate_max: float = 2e5
    tau: float = 3e-4


@dataclass(frozen=True)
class Valve:
    """Add-on: a proportional flow valve on the chamber; the chamber pressure becomes a state.

    The commanded mass flow is clipped to ``|mdot| <= mdot_max``, follows a first-order spool
    lag ``tau`` and is limited by what the valve passes (ISO 6358,
    :func:`pneustudy.laws.delivered_flow`) from ``p_supply`` in or to the ambient out. The gas
    law stays Eq 2 with a moving reference pressure: ``P = P_ref (V_eq / V)^lambda`` and
    ``P_ref' = lambda R T mdot / V (V / V_eq)^lambda`` (the polytropic energy balance
    ``P' = lambda / V (R T mdot - P V')``), so ``mdot = 0`` is the sealed chamber exactly.

    Attributes
    ----------
    mdot_max : float
        Commanded flow limit (kg/s).
    tau : float
        Spool time constant (s).
    C_valve : float
        ISO 6358 sonic conductance (m^3/(s Pa)).
    b_valve : float
        Critical pressure ratio.
    p_supply : float
        Supply pressure (Pa, absolute).
    RT : float
        ``R T`` of the supply air (J/kg).
    rho_anr : float
        Air density at ANR conditions (kg/m^3).
    """

    mdot_max: float = 3e-3
    tau: float = 5e-3
    C_valve: float = 2.8e-8
    b_valve: float = 0.3
    p_supply: float = 7e5
    RT: float = R_AIR * T_SUPPLY
    rho_anr: float = RHO_ANR


def spring_force_scalar(z: float, n: float, L2: float, V_con: float, V_slope: float, P_eq: float,
                        V_eq: float, lam: float, p_atm: float, A_ef: float, C_rub: float,
                        c2_rub: float, h0: float) -> tuple[float, float, float, float]:
    """Gas and elastic rubber force of ``n`` springs at deflection ``z`` (floats; numba-friendly).

    Returns
    -------
    F_gas, F_rub_el, dS_dz, P : float
        ``n F_gas(H)`` (Eq 10), ``n F_rub,el(H)`` (Eq 17, 21 as read above), the derivative of
        their sum with respect to ``z`` (``-n (k_g + k_x)``, Eq 11 corrected, Eq 17), and the
        absolute pressure ``P(H)`` (Eq 2). ``P`` is NaN when the volume is non-positive.

    Parameters
    ----------
    z : float
        Deflection ``X0 - Xi`` (m).
    n, L2, V_con, V_slope, P_eq, V_eq, lam, p_atm, A_ef, C_rub, c2_rub, h0 : float
        The :class:`RigModel` fields of the same names.
    """
    H = L2 + z
    V = V_con + V_slope * H
    if V <= 0.0:
        return math.nan, math.nan, math.nan, math.nan
    P = laws.polytropic_pressure(P_eq, V_eq, V, lam)
    Fg = laws.gas_force(P, p_atm, A_ef)
    dFg = laws.gas_force_dz(P, V, lam, V_slope, A_ef)
    Fr = float(laws.rubber_elastic_force(H, C_rub, c2_rub, h0))
    dFr = float(laws.rubber_elastic_dz(H, C_rub, c2_rub, h0))
    return n * Fg, n * Fr, n * (dFg + dFr), P


def spring_force(model: RigModel, z: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised gas and elastic rubber forces of the ``n`` springs at deflection ``z`` (m).

    Returns ``(F_gas, F_rub_el, P_abs)`` in N, N, Pa (Eq 2, 10, 21). Raises ``ValueError`` if
    the chamber volume is non-positive anywhere.

    Parameters
    ----------
    model : RigModel
    z : float or array
        Deflection (m).
    """
    z = np.asarray(z, dtype=float)
    H = model.L2 + z
    V = model.V_con + model.V_slope * H
    if np.any(V <= 0):
        raise ValueError("z: chamber volume is non-positive at this deflection")
    P = laws.polytropic_pressure(model.P_eq, model.V_eq, V, model.lam)
    Fg = model.n * laws.gas_force(P, model.p_atm, model.A_ef)
    Fr = model.n * laws.rubber_elastic_force(H, model.C_rub, model.c2_rub, model.h0)
    return Fg, Fr, P


def friction_force(model: RigModel, v: float | np.ndarray) -> np.ndarray:
    """Eq 19 for a sliding velocity ``v`` (m/s, absolute or relative as the model says).

    Coulomb: ``-F_fric sign(v)`` (0 at ``v = 0``, where the true force is set-valued and the
    integrator resolves it); tanh: ``-F_fric tanh(v / v_smooth)``.

    Parameters
    ----------
    model : RigModel
    v : float or array
        Sliding velocity (m/s).
    """
    v = np.asarray(v, dtype=float)
    if model.friction_model == "tanh":
        return laws.friction_smooth(model.F_fric, v, model.v_smooth)
    return laws.friction_coulomb(model.F_fric, v)


def forces(model: RigModel, z: float | np.ndarray, dz: float | np.ndarray, v0: float | np.ndarray,
           frac: float | np.ndarray, u: float | np.ndarray = 0.0, q: float | np.ndarray | None = None,
           dq: float | np.ndarray = 0.0) -> dict[str, np.ndarray]:
    """All forces on the platform (N, up positive), Eq 18-25, except that friction is smooth.

    Parameters
    ----------
    model : RigModel
    z, dz : float or array
        Deflection ``X0 - Xi`` (m) and its rate (m/s).
    v0 : float or array
        Absolute platform velocity (m/s).
    frac : float or array
        The fractional derivative ``D^a z`` (m/s^a), which needs the history and is supplied
        by the integrator.
    u : float or array
        Actuator force (N).
    q, dq : float or array, optional
        Mount deflection (m, payload relative to platform from the unloaded mount; default its
        static sag :attr:`RigModel.q_static`) and its rate ``v_p - X0'`` (m/s); used only with
        a compliant mount.

    Returns
    -------
    dict
        ``F_gas``, ``F_rub_el``, ``F_rub_visc`` (``-n b D^a z``), ``F_rubber`` (their sum),
        ``F_support`` (``-k_s z``), ``F_inlet``, ``F_friction`` (Eq 19 with
        :func:`friction_force`), ``F_pre``, ``F_weight`` (``-m g``, or ``-M_p g`` with a
        compliant mount), ``F_mount`` (``k_c q + c_c dq``, 0 for a rigid mount), ``u``,
        ``total`` and ``pressure_abs``.
    """
    Fg, Fr, P = spring_force(model, z)
    visc = -model.n * model.b * np.asarray(frac, dtype=float)
    slide = np.asarray(v0, float) if model.friction_on == "absolute" else np.asarray(dz, float)
    out = {
        "F_gas": Fg, "F_rub_el": Fr, "F_rub_visc": visc, "F_rubber": Fr + visc,
        "F_support": -model.k_support * np.asarray(z, float),
        "F_inlet": -model.c_inlet * np.asarray(dz, float),
        "F_friction": friction_force(model, slide) if model.F_fric > 0 else np.zeros_like(slide),
        "F_pre": np.full_like(Fg, model.F_pre), "F_weight": np.full_like(Fg, -model.m_plat * model.g),
        "u": np.asarray(u, dtype=float) + 0.0 * Fg,
    }
    if model.has_mount:
        qq = model.q_static if q is None else q
        out["F_mount"] = laws.mount_force(model.k_mount, model.c_mount, np.asarray(qq, float), np.asarray(dq, float)) + 0.0 * Fg
    else:
        out["F_mount"] = np.zeros_like(Fg)
    out["total"] = sum(out[k] for k in ("F_gas", "F_rubber", "F_support", "F_inlet", "F_friction",
                                        "F_pre", "F_weight", "F_mount", "u"))
    out["pressure_abs"] = P
    return out


def derivative(model: RigModel, state: np.ndarray, xi: float, vi: float, frac: float,
               u: float = 0.0) -> np.ndarray:
    """Time derivative of the rig state ``[X0, v0]`` (Eq 25), given the bogie ``xi, vi``.

    With a compliant mount the state is ``[X0, v0, q, v_p]`` (mount deflection from the
    unloaded mount, payload velocity) and the derivative ``[X0', v0', q', v_p']``.

    ``frac`` is ``D^a z`` at this instant (from the integrator's history). Friction is the
    smooth/sign form of :func:`friction_force`; the integrator's stick-slip treatment is not
    a derivative and lives in :mod:`pneustudy.simulate`.

    Parameters
    ----------
    model : RigModel
    state : array
        ``[X0, v0]`` (m, m/s), or ``[X0, v0, q, v_p]`` with a compliant mount.
    xi, vi : float
        Bogie displacement (m) and velocity (m/s).
    frac : float
        ``D^a z`` (m/s^a).
    u : float
        Actuator force (N).

    Returns
    -------
    numpy.ndarray
        ``[X0', v0']`` (or ``[X0', v0', q', v_p']``).
    """
    X0, v0 = float(state[0]), float(state[1])
    if not model.has_mount:
        f = forces(model, X0 - xi, v0 - vi, v0, frac, u)
        return np.array([v0, float(f["total"]) / model.m_total])
    if len(state) != 4:
        raise ValueError(f"state: expected [X0, v0, q, v_p] with a compliant mount, got {len(state)} values")
    q, vp = float(state[2]), float(state[3])
    f = forces(model, X0 - xi, v0 - vi, v0, frac, u, q=q, dq=vp - v0)
    Fm = float(f["F_mount"])
    return np.array([v0, float(f["total"]) / model.m_platform, vp - v0, (-Fm - model.m0 * model.g) / model.m0])


def equilibrium(model: RigModel, *, tol: float = 1e-12) -> dict[str, float]:
    """Static equilibrium of the rig (no motion, ``D^a z = 0``).

    Parameters
    ----------
    model : RigModel
    tol : float
        Newton tolerance on ``z`` (m).

    Returns
    -------
    dict
        ``z_eq`` (m, deflection where the net static force vanishes: 0 for a balanced model),
        ``H_eq`` (m), ``pressure_abs`` (Pa) there, ``stiffness`` (N/m, ``n(k_g + k_x) + k_s``
        at ``z_eq``), ``F_pre`` (N), ``natural_frequency_hz`` (Eq 26, undamped, elastic
        stiffness only, one-mass ``sqrt(k/m)`` whatever the mount) and ``q_mount`` (m, the
        mount's static deflection :attr:`RigModel.q_static`, 0 for a rigid mount).
    """
    args = model._spring_args()

    def net(z: float) -> tuple[float, float]:
        Fg, Fr, dS, _ = spring_force_scalar(z, *args)
        return Fg + Fr - model.k_support * z + model.F_pre - model.m_total * model.g, dS - model.k_support

    z = 0.0
    for _ in range(100):
        r, dr = net(z)
        if not math.isfinite(r):
            raise RigError("equilibrium: the chamber volume becomes non-positive before the "
                           "static forces balance")
        step = -r / dr
        z += step
        if abs(step) < tol:
            break
    else:  # pragma: no cover - Newton on a monotone function
        raise RigError("equilibrium: Newton iteration did not converge")
    Fg, Fr, dS, P = spring_force_scalar(z, *args)
    k = -dS + model.k_support
    return {"z_eq": z, "H_eq": model.L2 + z, "pressure_abs": P, "stiffness": k,
            "F_pre": model.F_pre, "natural_frequency_hz": math.sqrt(k / model.m_total) / (2 * math.pi),
            "q_mount": model.q_static}


def check_state(model: RigModel, t: float, z: float, v: float) -> None:
    """Raise :class:`RigError` if the state at time ``t`` (s) is non-physical.

    Non-finite ``z``/``v``, ``H = L2 + z`` outside ``(H_min, H_max)`` (end stop), or a
    non-positive chamber volume.

    Parameters
    ----------
    model : RigModel
    t : float
        Time (s), for the message.
    z, v : float
        Deflection (m) and platform velocity (m/s).
    """
    if not (math.isfinite(z) and math.isfinite(v)):
        raise RigError(f"state: non-finite platform state at t = {t:.6g} s (z = {z!r}, v0 = {v!r})")
    H = model.L2 + z
    if model.V_con + model.V_slope * H <= 0:
        raise RigError(f"state: chamber volume non-positive at t = {t:.6g} s (H = {1e3 * H:.3f} mm)")
    if not (model.H_min < H < model.H_max):
        raise RigError(f"state: end stop at t = {t:.6g} s: floating height H = {1e3 * H:.3f} mm left "
                       f"({1e3 * model.H_min:.3f}, {1e3 * model.H_max:.3f}) mm (z = {1e3 * z:.3f} mm)")
