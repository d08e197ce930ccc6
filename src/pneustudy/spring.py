"""Pneumatic spring physics: chamber volume, gas force and stiffness, rubber stiffness.

Pure functions of the parameter dataclasses, SI units throughout. Equation numbers refer to
Sun et al., *Materials* 2022, 15, 1121.

Two printed equations are wrong and are corrected here; the printed form stays available
with ``paper_form=True``:

* **Eq 11** divides by ``4V``. Differentiating Eq 6 gives
  ``dV/dH = A_ef (1 + eps2 + eps2^2) / 3``, so ``k_g = lambda P A_ef^2 (1+eps2+eps2^2) / (3 V)``.
* **Eq 17** carries a minus sign: for ``0 < eps2 < 1`` every factor is positive and
  ``log(1/eps2) > 0``, so the printed ``k_x`` is negative. The integral of Eq 16 is positive.
"""

from __future__ import annotations

import math

import numpy as np

from . import laws, units
from ._api import fill_doc as _fill_doc
from ._validate import check_nonneg, check_positive, check_range
from .params import Gas, Geometry, ParameterSet, Rubber

ArrayLike = float | np.ndarray


def _shape_factor(eps2: float) -> float:
    """1 + eps2 + eps2^2, the cone's volume factor (Eq 5, 7)."""
    return 1.0 + eps2 + eps2**2


def chamber_volume_const(geom: Geometry) -> float:
    """Constant part of the chamber volume, Eq 3 (m^3).

    ``V_con = pi/4 (D1^2 L1 + D2^2 L2 - d_m^2 l_m)``.

    Parameters
    ----------
    geom : Geometry
        Chamber and connector geometry.
    """
    return math.pi / 4.0 * (geom.D1**2 * geom.L1 + geom.D2**2 * geom.L2 - geom.dm**2 * geom.lm)


def chamber_volume_var(geom: Geometry, H: ArrayLike) -> ArrayLike:
    """Variable (conical) part of the volume, Eq 5 (m^3): ``pi H/12 (D1^2 + D1 d_m + d_m^2)``.

    Linear in the floating height ``H`` (m); negative for ``H < 0`` as Eq 4 states.

    Parameters
    ----------
    geom : Geometry
        Chamber and connector geometry.
    H : float or numpy.ndarray
        Floating height (m).
    """
    return math.pi * np.asarray(H, dtype=float) / 12.0 * (geom.D1**2 + geom.D1 * geom.dm + geom.dm**2)


def chamber_volume(geom: Geometry, H: ArrayLike | None = None, *, dimensionless: bool = False) -> ArrayLike:
    """Total chamber volume, Eq 6 (or its dimensionless form Eq 7), in m^3.

    Parameters
    ----------
    geom : Geometry
        Chamber and connector geometry.
    H : float or array, optional
        Floating height (m); default ``geom.L2`` (the equilibrium height, Eq 20 with
        ``Xi = X0``).
    dimensionless : bool
        Evaluate Eq 7, ``pi D1^2/12 (3 L1 (1 + 1/(eps1^2 eps3) - eps2^2 eps4) + H (1+eps2+eps2^2))``,
        which equals Eq 6 identically (a test checks it).
    """
    H = geom.L2 if H is None else H
    if dimensionless:
        e1, e2, e3, e4 = geom.eps1, geom.eps2, geom.eps3, geom.eps4
        return math.pi * geom.D1**2 / 12.0 * (
            3.0 * geom.L1 * (1.0 + 1.0 / (e1**2 * e3) - e2**2 * e4) + np.asarray(H, float) * _shape_factor(e2)
        )
    return chamber_volume_const(geom) + chamber_volume_var(geom, H)


def volume_slope(geom: Geometry) -> float:
    """``dV/dH = A_ef (1 + eps2 + eps2^2) / 3`` (m^2), the derivative of Eq 6.

    Parameters
    ----------
    geom : Geometry
        Chamber and connector geometry.
    """
    return geom.A_ef * _shape_factor(geom.eps2) / 3.0


def gas_pressure(geom: Geometry, gas: Gas, H: ArrayLike, H_eq: float | None = None) -> ArrayLike:
    """Absolute chamber pressure at height ``H`` (Pa) by the polytropic law, Eq 2.

    The chamber is sealed at ``gas.pressure_abs`` when ``H = H_eq`` (default ``L2``):
    ``P = P_eq (V(H_eq) / V(H))^lambda``.

    Parameters
    ----------
    geom : Geometry
        Chamber and connector geometry.
    gas : Gas
        Polytropic index and equilibrium pressure.
    H : float or numpy.ndarray
        Floating height (m).
    H_eq : float, optional
        Height (m) at which the chamber holds ``gas.pressure_abs``; default ``geom.L2``.
    """
    H_eq = geom.L2 if H_eq is None else H_eq
    V = chamber_volume(geom, H)
    if np.any(np.asarray(V) <= 0):
        raise ValueError("H: chamber volume is non-positive at this floating height")
    return laws.polytropic_pressure(gas.pressure_abs, chamber_volume(geom, H_eq), V, gas.polytropic_index)


def gas_force(geom: Geometry, gas: Gas, H: ArrayLike | None = None, H_eq: float | None = None) -> ArrayLike:
    """Pneumatic force on the platform, Eq 10: ``(P_g - P0) A_ef`` (N, upwards).

    Parameters
    ----------
    geom, gas, H_eq
        As in :func:`gas_pressure`.
    H : float or numpy.ndarray, optional
        Floating height (m); default ``geom.L2``, the equilibrium height.
    """
    H = geom.L2 if H is None else H
    return laws.gas_force(gas_pressure(geom, gas, H, H_eq), gas.p_atm, geom.A_ef)


def gas_stiffness(geom: Geometry, gas: Gas, H: ArrayLike | None = None, *, paper_form: bool = False) -> ArrayLike:
    """Gas stiffness ``k_g = -dF_g/dH`` at the sealed state (N/m), Eq 11.

    Corrected: ``lambda P A_ef^2 (1+eps2+eps2^2) / (3 V)``; ``paper_form=True`` gives the
    printed ``/(4 V)``. ``P`` is the polytropic pressure at ``H`` (default ``L2``).

    Parameters
    ----------
    geom, gas, H
        As in :func:`gas_force`.
    paper_form : bool
        Use the printed equation (see the module doc) instead of the corrected one.
    """
    H = geom.L2 if H is None else H
    P = gas_pressure(geom, gas, H)
    V = chamber_volume(geom, H)
    denom = 4.0 if paper_form else 3.0
    return gas.polytropic_index * P * geom.A_ef**2 * _shape_factor(geom.eps2) / (denom * V)


def rubber_stiffness(geom: Geometry, rubber: Rubber, H: ArrayLike | None = None, *,
                     paper_form: bool = False) -> ArrayLike:
    """Elastic stiffness of the conical rubber connector, Eq 16-17 (N/m).

    ``k_x = E delta pi (1/eps2 - 1) d_m H / ((H^2 + ((D1 - d_m)/2)^2) log(1/eps2))``.

    The printed Eq 17 has a leading minus sign, which makes ``k_x < 0`` for every physical
    ``eps2``; the default drops it. ``paper_form=True`` keeps it.

    Parameters
    ----------
    geom : Geometry
        Chamber and connector geometry.
    rubber : Rubber
        Rubber connector properties.
    H : float or numpy.ndarray, optional
        Floating height (m); default ``geom.L2``, the equilibrium height.
    paper_form : bool
        Use the printed equation (see the module doc) instead of the corrected one.
    """
    H = geom.L2 if H is None else H
    H = np.asarray(H, dtype=float)
    C, c2 = _connector(geom, rubber)
    k = C * H / (H**2 + c2)
    out = -k if paper_form else k
    return float(out) if out.ndim == 0 else out


def _connector(geom: Geometry, rubber: Rubber) -> tuple[float, float]:
    """The constants ``C = E delta pi (1/eps2 - 1) d_m / log(1/eps2)`` and ``c^2 = ((D1 - d_m)/2)^2``
    of the connector's stiffness ``k_x(h) = C h / (h^2 + c^2)`` (Eq 17, :mod:`pneustudy.laws`)."""
    return laws.rubber_constant(rubber.E, rubber.thickness, geom.eps2, geom.dm), laws.rubber_c2(geom.D1, geom.dm)


def rubber_elastic_force(geom: Geometry, rubber: Rubber, H: ArrayLike) -> ArrayLike:
    """Elastic rubber force on the platform (N, upwards positive), our reading of Eq 21.

    The connector is slack below the activation length ``h0`` and pulls the platform down
    with the stiffness of Eq 17 once stretched above it:
    ``F = -integral_{h0}^{H} k_x(h) dh`` for ``H > h0``, else 0. With
    ``k_x(h) = C h / (h^2 + c^2)`` the integral is ``C/2 log((H^2 + c^2) / (h0^2 + c^2))``.

    Parameters
    ----------
    geom, rubber : Geometry, Rubber
        As in :func:`rubber_stiffness`.
    H : float or numpy.ndarray
        Floating height (m).
    """
    H = np.asarray(H, dtype=float)
    C, c2 = _connector(geom, rubber)
    out = np.asarray(laws.rubber_elastic_force(H, C, c2, rubber.h0))
    return float(out) if out.ndim == 0 else out


def fractional_kv(kx: float, b: float, alpha: float, omega: ArrayLike) -> np.ndarray:
    """Complex dynamic stiffness ``k_x + b (j omega)^a`` of the fractional Kelvin-Voigt element (N/m).

    Eq 12 in the frequency domain; its modulus is Eq 14 and the ratio of its imaginary to
    real part is Eq 15.

    Parameters
    ----------
    kx : float
        Elastic stiffness k_x (N/m).
    b : float
        Fractional damping coefficient (N s^a / m), >= 0.
    alpha : float
        Fractional order, in (0, 2).
    omega : float or numpy.ndarray
        Angular frequency (rad/s), >= 0.
    """
    check_range("alpha", alpha, 0, 2, lo_open=True, hi_open=True)
    check_nonneg("b", b)
    w = np.asarray(omega, dtype=float)
    if np.any(w < 0):
        raise ValueError("omega: must be >= 0 rad/s")
    return kx + b * (1j * w) ** alpha


def dynamic_stiffness(kx: float, b: float, alpha: float, omega: ArrayLike) -> np.ndarray:
    """Modulus of the fractional Kelvin-Voigt stiffness, Eq 14 (N/m).

    ``sqrt((k_x + b w^a cos(a pi/2))^2 + (b w^a sin(a pi/2))^2)``; ``omega`` in rad/s
    (the paper calls it "the amplitude", it is the angular frequency).

    Parameters
    ----------
    kx, b, alpha, omega
        As in :func:`fractional_kv`.
    """
    return np.abs(fractional_kv(kx, b, alpha, omega))


def loss_tangent(kx: float, b: float, alpha: float, omega: ArrayLike) -> np.ndarray:
    """Loss tangent ``tan(phi)`` of the fractional Kelvin-Voigt element, Eq 15.

    Parameters
    ----------
    kx, b, alpha, omega
        As in :func:`fractional_kv`.
    """
    k = fractional_kv(kx, b, alpha, omega)
    return k.imag / k.real


def damping_for_loss_factor(kx: float, alpha: float, eta: float, omega: float) -> float:
    """The ``b`` of Eq 15 that gives the element the loss tangent ``eta`` at ``omega``.

    ``eta = b w^a sin(a pi/2) / (k_x + b w^a cos(a pi/2))`` solved for ``b``:
    ``b = eta k_x / (w^a (sin(a pi/2) - eta cos(a pi/2)))``. For ``0 < a <= 1`` the loss
    tangent rises with frequency, so ``eta <= 1`` at the top of a band keeps it at most ``eta``
    over the band.

    Parameters
    ----------
    kx : float
        Elastic stiffness k_x (N/m), > 0.
    alpha : float
        Fractional order, in (0, 2).
    eta : float
        Loss tangent, ``0 <= eta < tan(a pi/2)`` (for ``a < 1``).
    omega : float
        Angular frequency (rad/s), > 0.

    Raises
    ------
    ValueError
        ``eta`` is not reachable at this order.
    """
    check_positive("kx", kx)
    check_positive("omega", omega)
    check_range("alpha", alpha, 0.0, 2.0, lo_open=True, hi_open=True)
    check_nonneg("eta", eta)
    den = omega**alpha * (math.sin(alpha * math.pi / 2) - eta * math.cos(alpha * math.pi / 2))
    if den <= 0:
        raise ValueError(f"eta: {eta:g} is out of range for alpha = {alpha:g}; allowed [0, tan(a pi/2))")
    return eta * kx / den


def static_stiffness(p: ParameterSet, *, paper_form: bool = False) -> float:
    """Total static stiffness ``k = n (k_g + k_x) + k_support`` at equilibrium (N/m), Eq 27.

    ``k_x`` counts only when the connector is active at the equilibrium height
    (``L2 > h0``, Eq 21).

    Parameters
    ----------
    p : ParameterSet
        Spring, rig and operating point.
    paper_form : bool
        Use the printed equation (see the module doc) instead of the corrected one.
    """
    kg = gas_stiffness(p.geometry, p.gas, paper_form=paper_form)
    kx = rubber_stiffness(p.geometry, p.rubber, paper_form=paper_form) if p.geometry.L2 > p.rubber.h0 else 0.0
    return float(p.rig.n_springs * (kg + kx) + p.rig.support_stiffness)


def natural_frequency(p: ParameterSet, *, paper_form: bool = False) -> float:
    """Undamped natural frequency ``f_n = sqrt(k/m)/(2 pi)`` (Hz), Eq 26-27.

    Eq 26 writes ``omega`` but its ``1/(2 pi)`` makes it a frequency in Hz; ``m`` is the
    moving mass (payload + platform).

    Parameters
    ----------
    p, paper_form
        As in :func:`static_stiffness`.
    """
    return math.sqrt(static_stiffness(p, paper_form=paper_form) / p.rig.moving_mass) / (2.0 * math.pi)


#: The ``p_atm``, ``n_springs``, ``g`` entries of :func:`equilibrium_pressure` and :func:`equilibrium_payload`.
_AMBIENT_DOC = """p_atm : float
    Ambient pressure (Pa, absolute).
n_springs : int
    Number of springs in parallel.
g : float
    Gravitational acceleration (m/s^2)."""


@_fill_doc(ambient=_AMBIENT_DOC)
def equilibrium_pressure(geom: Geometry, mass_kg: float, *, p_atm: float = units.P_ATM,
                         n_springs: int = 1, g: float = units.G) -> float:
    """Absolute pressure (Pa) at which the gas alone carries ``mass_kg``: ``P0 + m g/(n A_ef)``.

    With ``A_ef = 5.03e-3 m^2`` this gives 1.195 bar for 10 kg and 1.975 bar for 50 kg,
    the two pressures of the experiments (Section 5.2).

    Parameters
    ----------
    geom : Geometry
        Chamber and connector geometry.
    mass_kg : float
        Carried mass (kg), >= 0.
    %(ambient)s
    """
    m = check_nonneg("mass_kg", mass_kg, unit="kg")
    check_positive("n_springs", n_springs)
    return p_atm + m * g / (n_springs * geom.A_ef)


@_fill_doc(ambient=_AMBIENT_DOC)
def equilibrium_payload(geom: Geometry, pressure_abs: float, *, p_atm: float = units.P_ATM,
                        n_springs: int = 1, g: float = units.G) -> float:
    """Mass (kg) that the gas alone carries at absolute pressure ``pressure_abs`` (Pa).

    Inverse of :func:`equilibrium_pressure`; raises if the pressure is below ambient.

    Parameters
    ----------
    geom : Geometry
        Chamber and connector geometry.
    pressure_abs : float
        Chamber pressure (Pa, absolute), >= ``p_atm``.
    %(ambient)s
    """
    p = check_range("pressure_abs", pressure_abs, p_atm, unit="Pa (absolute)")
    check_positive("n_springs", n_springs)
    return (p - p_atm) * n_springs * geom.A_ef / g


def static_imbalance(p: ParameterSet, g: float = units.G) -> float:
    """Force (N) that the rig's supports must add to hold the equilibrium at ``H = L2``.

    ``m g - n (F_gas(L2) + F_rubber(L2))``: positive when the spring alone would sink.

    Parameters
    ----------
    p : ParameterSet
        Spring, rig and operating point.
    g : float
        Gravitational acceleration (m/s^2).
    """
    geom = p.geometry
    f_spring = gas_force(geom, p.gas) + rubber_elastic_force(geom, p.rubber, geom.L2)
    return float(p.rig.moving_mass * g - p.rig.n_springs * f_spring)


def derived(p: ParameterSet, *, paper_form: bool = False) -> dict[str, float]:
    """Derived quantities of a parameter set at equilibrium (``H = L2``), SI units.

    Parameters
    ----------
    p : ParameterSet
        The spring, rig and operating point.
    paper_form : bool
        Use the printed Eq 11 and Eq 17 instead of the corrected forms.

    Returns
    -------
    dict
        ``dm`` (m), ``A_ef`` (m^2), ``eps1..eps4`` (-), ``V_con``, ``V_var``, ``V`` (m^3),
        ``dV_dH`` (m^2), ``k_g``, ``k_x``, ``k`` (N/m), ``f_n`` (Hz), ``P_eq_gas_only``
        (Pa absolute: the pressure at which the gas alone carries the moving mass) and
        ``F_support`` (N: the static force the rig's supports add, :func:`static_imbalance`).
    """
    g = p.geometry
    return {
        "dm": g.dm, "A_ef": g.A_ef, "eps1": g.eps1, "eps2": g.eps2, "eps3": g.eps3, "eps4": g.eps4,
        "V_con": chamber_volume_const(g), "V_var": float(chamber_volume_var(g, g.L2)),
        "V": float(chamber_volume(g)), "dV_dH": volume_slope(g),
        "k_g": float(gas_stiffness(g, p.gas, paper_form=paper_form)),
        "k_x": float(rubber_stiffness(g, p.rubber, paper_form=paper_form)),
        "k": static_stiffness(p, paper_form=paper_form),
        "f_n": natural_frequency(p) if not paper_form else float("nan"),
        "P_eq_gas_only": equilibrium_pressure(g, p.rig.moving_mass, p_atm=p.gas.p_atm,
                                              n_springs=int(p.rig.n_springs)),
        "F_support": static_imbalance(p),
    }


#: Display unit and factor from SI for each quantity of :func:`derived`.
_DERIVED_DISPLAY = {
    "dm": ("mm", 1e3), "A_ef": ("cm^2", 1e4), "eps1": ("-", 1.0), "eps2": ("-", 1.0),
    "eps3": ("-", 1.0), "eps4": ("-", 1.0), "V_con": ("cm^3", 1e6), "V_var": ("cm^3", 1e6),
    "V": ("cm^3", 1e6), "dV_dH": ("cm^2", 1e4), "k_g": ("N/mm", 1e-3), "k_x": ("N/mm", 1e-3),
    "k": ("N/mm", 1e-3), "f_n": ("Hz", 1.0), "P_eq_gas_only": ("bar", 1e-5), "F_support": ("N", 1.0),
}


def derived_frame(p: ParameterSet, *, paper_form: bool = False):
    """:func:`derived` as a :class:`pandas.DataFrame` in display units (mm, cm^3, N/mm, bar).

    Parameters
    ----------
    p : ParameterSet
        The spring, rig and operating point.
    paper_form : bool
        Use the printed Eq 11 and Eq 17.

    Returns
    -------
    pandas.DataFrame
        Columns ``quantity``, ``value``, ``unit``.
    """
    import pandas as pd

    rows = []
    for key, value in derived(p, paper_form=paper_form).items():
        unit, factor = _DERIVED_DISPLAY[key]
        rows.append({"quantity": key, "value": value * factor, "unit": unit})
    return pd.DataFrame(rows)
