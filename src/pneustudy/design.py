"""Design optimisation of the passive spring with casadi and IPOPT.

:func:`optimise` chooses the geometry (``D1, D2, L1, L2, eps2, lm``), the chamber pressure
and with it the share of the moving weight carried by the rig's support springs, to minimise
the **band-averaged transmissibility** -- the mean of ``|T|`` on a log-spaced grid over a band
(default 5-100 Hz) -- for one payload, under the constraints of :class:`Constraints` (read from
``data/design/constraints.toml``, one note per value):

* envelope: ``D1, D2, L1, L2`` within the reference spring's values ``x (1 -+ envelope)``,
  ``eps2_min <= eps2 <= eps2_max``, ``0 <= lm <= L1``;
* the connector fits the bogie: ``D2 - D1 >= 2 clearance``;
* static equilibrium at ``H = L2``: ``n ((P - P0) A_ef + F_rub(L2)) + s W = W`` with the
  moving weight ``W = (m0 + M_p) g`` (Eq 10, 21); the support share ``s`` in
  ``[support_share_min, support_share_max]``;
* static stroke: a payload change of ``payload_change m0`` sags the platform by
  ``payload_change m0 g / k_iso <= stroke``, with ``k_iso`` the static stiffness of the sealed
  chamber with isothermal gas (Eq 11 with ``lambda = 1``, Eq 17, Eq 27);
* chamber volume positive over the working stroke: ``V(L2 - working_stroke) >= min_volume
  V(L2)`` (Eq 6), the upper end stop ``L1 >= working_stroke`` and the connector taut over it,
  ``L2 - working_stroke >= h0`` (Eq 21), so that the linear model stays valid;
* pressure ``pressure_min <= P <= pressure_max`` (absolute).

The transmissibility is the **exact fractional frequency response** of
:mod:`pneustudy.linear` written in real arithmetic for casadi, so that IPOPT gets exact
derivatives: ``(j w)^a = w^a cos(a pi/2) + j w^a sin(a pi/2)``, and ``|T|^2`` from the real
and imaginary parts of ``K = k + b_n (j w)^a`` and, with a compliant payload mount, of
``T = K (Z_c - m w^2) / ((K - M_p w^2)(Z_c - m w^2) - m w^2 Z_c)``. The stiffnesses ``k_g``
(Eq 11, corrected), ``k_x`` (Eq 17, corrected) and the volume (Eq 6) follow the definitions of
:mod:`pneustudy.spring`; a test checks that :func:`transmissibility` (this casadi expression)
equals :func:`pneustudy.linear.transmissibility` of :func:`design_params` to 1e-9 at random
points. With ``rubber_damping = 1`` the connector's damping coefficient scales with the
geometric factor of its elastic stiffness (a fractional Kelvin-Voigt rubber
``sigma = E eps + eta D^a eps`` in the same connector: ``b / k_x`` is a material constant), so
that a smaller connector is also a less damped one.

Several starts: the reference spring (clipped into the box) and seeded uniform draws in the
box; the best converged feasible optimum wins. :func:`confirm` re-evaluates designs with the
nonlinear simulator (:func:`pneustudy.simulate.sweep`) on the same band grid. When no start
is feasible, :func:`optimise` solves the elastic problem (every inequality relaxed by a slack
in its own units, the scaled sum of slacks minimised) and raises :class:`DesignInfeasible`
naming the constraint that must be relaxed most and by how much.

Examples
--------
>>> from pneustudy import design
>>> res = design.optimise(10.0, starts=2)                         # doctest: +SKIP
>>> res.band_T, res.constraints_ok                                 # doctest: +SKIP
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import laws, units
from ._files import check_keys, read_toml
from ._validate import check_positive, check_range
from .params import DATA_DIR, ParameterSet

__all__ = ["Constraints", "DesignResult", "DesignInfeasible", "VARIABLES", "CONSTRAINTS_FILE",
           "load_constraints", "band_grid", "reference_design", "design_params", "transmissibility",
           "band_transmissibility", "evaluate_constraints", "optimise", "confirm", "paper_design",
           "results_frame", "COLUMNS", "DETAIL_COLUMNS"]

#: The decision variables, SI: m, m, m, m, -, m, Pa (absolute).
VARIABLES = ("D1", "D2", "L1", "L2", "eps2", "lm", "pressure_abs")
#: Display unit and factor from SI of each variable.
_DISPLAY = {"D1": ("mm", 1e3), "D2": ("mm", 1e3), "L1": ("mm", 1e3), "L2": ("mm", 1e3),
            "eps2": ("-", 1.0), "lm": ("mm", 1e3), "pressure_abs": ("bar", 1e-5)}
_SCALE = np.array([1e-3, 1e-3, 1e-3, 1e-3, 1.0, 1e-3, 1e5])   # internal variable = SI / scale

CONSTRAINTS_FILE = DATA_DIR / "design" / "constraints.toml"
#: Fields of the constraints file: (unit of the file value, SI factor).
_CFIELDS = {
    "envelope": "-", "eps2_min": "-", "eps2_max": "-", "clearance": "mm", "payload_change": "-",
    "stroke": "mm", "working_stroke": "mm", "min_volume": "-", "pressure_min": "bar",
    "pressure_max": "bar", "support_share_min": "-", "support_share_max": "-", "rubber_damping": "-",
}

#: Number of points of the band grid (log-spaced, both ends included).
N_BAND = 40

#: Columns of :func:`results_frame` (and of ``pneustudy design``).
COLUMNS = ["mass_kg", "band_T_paper_pct", "band_T_opt_pct", "band_T_opt_nonlinear_pct", "D1_mm", "D2_mm",
           "L1_mm", "L2_mm", "eps2", "lm_mm", "pressure_bar", "constraints_ok"]
#: Extra columns of :func:`results_frame` with ``details=True``.
DETAIL_COLUMNS = ["improvement", "support_share", "binding"]


@dataclass(frozen=True)
class Constraints:
    """Design constraints (SI; see the module doc and ``data/design/constraints.toml``).

    Attributes
    ----------
    envelope : float
        Relative half-width of the box of ``D1, D2, L1, L2`` around the reference spring.
    eps2_min, eps2_max : float
        Bounds of ``eps2``.
    clearance : float
        Radial gap between connector and bogie bore (m).
    payload_change : float
        Relative payload change of the static-stroke check.
    stroke : float
        Largest static sag for that change (m).
    working_stroke : float
        Dynamic stroke the chamber must allow (m).
    min_volume : float
        ``V(L2 - working_stroke) / V(L2)`` lower bound.
    pressure_min, pressure_max : float
        Absolute pressure bounds (Pa).
    support_share_min, support_share_max : float
        Bounds of the share of the moving weight carried by the support springs.
    rubber_damping : float
        1: ``b`` scales with the connector's geometric factor; 0: ``b`` fixed.
    notes : dict
        One note per field (from the file).
    """

    envelope: float = 0.5
    eps2_min: float = 0.2
    eps2_max: float = 0.9
    clearance: float = 2e-3
    payload_change: float = 0.1
    stroke: float = 5e-3
    working_stroke: float = 10e-3
    min_volume: float = 0.1
    pressure_min: float = 1.1e5
    pressure_max: float = 3.0e5
    support_share_min: float = 0.0
    support_share_max: float = 1.5
    rubber_damping: float = 1.0
    notes: Mapping[str, str] = field(default_factory=dict, compare=False)

    def table(self):
        """The constraints in the units of the constraints file, with their notes.

        Returns
        -------
        pandas.DataFrame
            ``constraint, value, unit, note``.
        """
        import pandas as pd

        rows = []
        for k, unit in _CFIELDS.items():
            rows.append({"constraint": k, "value": units.from_si(getattr(self, k), unit), "unit": unit,
                         "note": self.notes.get(k, "")})
        return pd.DataFrame(rows)

    def __post_init__(self) -> None:
        check_range("envelope", self.envelope, 0, 1, lo_open=True, hi_open=True)
        check_range("eps2_min", self.eps2_min, 0, 1, lo_open=True, hi_open=True)
        check_range("eps2_max", self.eps2_max, 0, 1, lo_open=True, hi_open=True)
        check_range("clearance", self.clearance, 0, 0.05, unit="m")
        check_range("payload_change", self.payload_change, 0, 1, lo_open=True)
        check_positive("stroke", self.stroke, unit="m")
        check_range("working_stroke", self.working_stroke, 0, 0.5, unit="m")
        check_range("min_volume", self.min_volume, 0, 1, hi_open=True)
        check_range("pressure_min", self.pressure_min, 0, 20e5, lo_open=True, unit="Pa")
        check_range("pressure_max", self.pressure_max, 0, 20e5, lo_open=True, unit="Pa")
        check_range("support_share_min", self.support_share_min, -10, 10)
        check_range("support_share_max", self.support_share_max, -10, 10)
        check_range("rubber_damping", self.rubber_damping, 0, 1)
        for lo, hi in (("eps2_min", "eps2_max"), ("pressure_min", "pressure_max"),
                       ("support_share_min", "support_share_max")):
            if getattr(self, lo) > getattr(self, hi):
                raise ValueError(f"constraints.{lo}: {getattr(self, lo):g} is above {hi} = "
                                 f"{getattr(self, hi):g}; need {lo} <= {hi}")


def load_constraints(path: str | Path | None = None, **overrides: float) -> Constraints:
    """Read a constraints TOML (default ``CONSTRAINTS_FILE``, ``data/design/constraints.toml``), then apply ``overrides`` (SI).

    Each entry of ``[constraints]`` is ``{ value, unit, note }`` with the unit of the default
    file; missing entries keep the defaults of :class:`Constraints`.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The TOML file.
    **overrides : float
        Field values in SI, e.g. ``stroke=2e-3``.
    """
    # one reader of user TOML files: a folder, FIFO, device, missing file, non-UTF-8 or malformed
    # TOML each gives one line naming the option (a FIFO no longer blocks)
    data, path = read_toml(CONSTRAINTS_FILE if path is None else path, "constraints", "a constraints")
    unknown = sorted(set(data) - {"meta", "constraints"})
    if unknown:
        raise ValueError(f"constraints: unknown table [{unknown[0][:40]}] in {path.name[:60]}; allowed: [meta], "
                         "[constraints]")
    table = data.get("constraints")
    if not isinstance(table, Mapping):
        raise ValueError(f"constraints: {path.name[:60]} needs a [constraints] table")
    values: dict[str, float] = {}
    notes: dict[str, str] = {}
    for key, entry in table.items():
        if key not in _CFIELDS:
            raise ValueError(f"constraints.{key}: unknown; allowed: {', '.join(_CFIELDS)}")
        check_keys(entry, ("value", "unit", "note"), f"constraints.{key}")
        if not isinstance(entry, Mapping) or "value" not in entry:
            raise ValueError(f"constraints.{key}: must be a table {{ value, unit, note }}")
        raw = entry["value"]
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise ValueError(f"constraints.{key}: value must be a number, got {raw!r}")
        unit = entry.get("unit", _CFIELDS[key])
        # a unit of the field's own dimension only (kg for a clearance is refused, not read as m)
        units.check_unit(unit, units.si_unit(_CFIELDS[key]), f"constraints.{key}")
        values[key] = units.to_si(float(raw), unit)
        notes[key] = str(entry.get("note", ""))
    for key in overrides:
        if key not in _CFIELDS:
            raise ValueError(f"constraints.{key}: unknown; allowed: {', '.join(_CFIELDS)}")
    values.update({k: float(v) for k, v in overrides.items()})
    return Constraints(**values, notes=notes)


def band_grid(band: tuple[float, float] = (5.0, 100.0), n: int = N_BAND) -> np.ndarray:
    """``n`` log-spaced frequencies (Hz) from ``band[0]`` to ``band[1]`` inclusive.

    Parameters
    ----------
    band : (float, float)
        Lower and upper frequency (Hz), ``0.5 <= lo < hi <= 200``.
    n : int
        Number of points (>= 2).
    """
    lo, hi = (float(v) for v in band)
    check_range("band", lo, 0.5, 200.0, unit="Hz")
    check_range("band", hi, 0.5, 200.0, unit="Hz")
    if not hi > lo:
        raise ValueError(f"band: {lo:g}:{hi:g} Hz is empty; need lo < hi within [0.5, 200] Hz")
    if int(n) < 2:
        raise ValueError(f"n: {n!r} is out of range; allowed integers >= 2")
    return np.logspace(math.log10(lo), math.log10(hi), int(n))


# --------------------------------------------------------------------------------------------
# the physics in casadi (same definitions as spring.py and linear.py)
# --------------------------------------------------------------------------------------------

def _theta(base: ParameterSet, mass_kg: float, rubber_damping: float) -> np.ndarray:
    """Fixed parameters of the design problem (SI)."""
    r, g_, rg = base.rubber, base.geometry, base.rig
    G_ref = _geom_factor_np(g_.D1, g_.eps2, g_.L2)
    b_per_G = r.b / G_ref if rubber_damping else 0.0
    b_fixed = 0.0 if rubber_damping else r.b
    kc = rg.mount_stiffness if mass_kg > 0 else 0.0
    cc = 2.0 * rg.mount_damping_ratio * math.sqrt(kc * mass_kg) if kc > 0 else 0.0
    return np.array([mass_kg, rg.platform_mass, kc, cc, base.gas.polytropic_index, base.gas.p_atm,
                     r.E * r.thickness, r.alpha, r.h0, b_fixed, b_per_G, rg.support_stiffness,
                     rg.n_springs, units.G])


def _geom_factor(D1, eps2, H):
    """Geometric factor ``G`` of Eq 17, ``k_x = E delta G``: the stiffness (:mod:`pneustudy.laws`)
    of a wall of unit modulus and thickness at ``H``, active (floats or casadi symbols)."""
    dm = eps2 * D1
    return -laws.rubber_elastic_dz(H, laws.rubber_constant(1.0, 1.0, eps2, dm), laws.rubber_c2(D1, dm), 0.0 * H)


def _geom_factor_np(D1: float, eps2: float, H: float) -> float:
    """:func:`_geom_factor` on floats."""
    return float(_geom_factor(D1, eps2, H))


def _spring_terms(ca, x, th):
    """Casadi expressions of the spring at ``H = L2``: a dict of SI quantities (Eq 6, 10, 11, 17, 21).

    The forces and stiffnesses are the laws of :mod:`pneustudy.laws` on casadi symbols."""
    D1, D2, L1, L2, e2, lm, P = (x[i] for i in range(7))
    m0, Mp, kc, cc, lam, P0, Ed, a, h0, b_fixed, b_per_G, k_s, n, g = (th[i] for i in range(14))
    A = math.pi * D1**2 / 4.0
    dm = e2 * D1
    shape = 1.0 + e2 + e2**2
    slope = A * shape / 3.0                                   # dV/dH (Eq 6)
    V_con = math.pi / 4.0 * (D1**2 * L1 + D2**2 * L2 - dm**2 * lm)   # Eq 3
    V = V_con + slope * L2                                    # Eq 6 at H = L2
    with warnings.catch_warnings():
        # numpy ufuncs of pneustudy.laws on casadi symbols: casadi's numpy mode announces itself
        warnings.filterwarnings("ignore", message="(?s).*numpy function was called on a casadi value",
                                category=FutureWarning)
        kg = -laws.gas_force_dz(P, V, lam, slope, A)             # Eq 11 (corrected)
        kg_iso = -laws.gas_force_dz(P, V, 1.0, slope, A)         # lambda = 1
        c2 = laws.rubber_c2(D1, dm)
        C = laws.rubber_constant(Ed, 1.0, e2, dm)                # Ed = E delta
        G = _geom_factor(D1, e2, L2)
        kx = -laws.rubber_elastic_dz(L2, C, c2, h0)              # Eq 17 (corrected), Eq 21
        F_rub = laws.rubber_elastic_force(L2, C, c2, h0)
        F_gas = laws.gas_force(P, P0, A)
    b = n * (b_fixed + b_per_G * G)
    W = (m0 + Mp) * g
    share = 1.0 - n * (F_gas + F_rub) / W
    k = n * (kg + kx) + k_s
    k_iso = n * (kg_iso + kx) + k_s
    return {"A": A, "V": V, "V_con": V_con, "slope": slope, "kg": kg, "kg_iso": kg_iso, "kx": kx,
            "F_rub": F_rub, "b": b, "k": k, "k_iso": k_iso, "share": share, "W": W}


def _cmul(a, b):
    return (a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


def _T2(ca, x, th, w, mount: bool):
    """``|T(j w)|^2`` in real arithmetic (linear.transmissibility_complex)."""
    s = _spring_terms(ca, x, th)
    m0, Mp, kc, cc, a = th[0], th[1], th[2], th[3], th[7]
    wa = w**a
    K = (s["k"] + s["b"] * wa * ca.cos(a * math.pi / 2.0), s["b"] * wa * ca.sin(a * math.pi / 2.0))
    if not mount:
        m = m0 + Mp
        return (K[0]**2 + K[1]**2) / ((K[0] - m * w**2) ** 2 + K[1] ** 2)
    Zc = (kc, w * cc)
    D = (kc - m0 * w**2, w * cc)
    num = _cmul(K, D)
    left = _cmul((K[0] - Mp * w**2, K[1]), D)
    den = (left[0] - m0 * w**2 * Zc[0], left[1] - m0 * w**2 * Zc[1])
    return (num[0]**2 + num[1]**2) / (den[0]**2 + den[1]**2)


def _has_mount(base: ParameterSet, mass_kg: float) -> bool:
    return base.rig.mount_stiffness > 0 and mass_kg > 0


def _functions(mount: bool, n_grid: int, cons: Constraints):
    """Casadi functions: band mean of |T| and the constraint vector, of (x_scaled, theta, w)."""
    import casadi as ca

    xs = ca.SX.sym("x", 7)
    th = ca.SX.sym("theta", 14)
    w = ca.SX.sym("w", n_grid)
    x = xs * ca.DM(_SCALE)
    Tsum = 0
    for i in range(n_grid):
        Tsum = Tsum + ca.sqrt(_T2(ca, x, th, w[i], mount))
    obj = Tsum / n_grid
    g, names = _constraint_exprs(ca, x, th, cons)
    return (ca.Function("band_T", [xs, th, w], [obj]), ca.Function("g", [xs, th], [g]), names, xs, th, w,
            obj, g)


#: Name, unit and display factor of each inequality ``g >= 0`` (in its own units).
_G_INFO = [
    ("clearance", "mm", 1e3), ("static stroke", "mm", 1e3), ("volume over the working stroke", "-", 1.0),
    ("upper end stop (L1 >= working stroke)", "mm", 1e3), ("connector taut over the working stroke", "mm", 1e3),
    ("lm <= L1", "mm", 1e3), ("pressure >= pressure_min", "bar", 1e-5), ("pressure <= pressure_max", "bar", 1e-5),
    ("support share >= support_share_min", "-", 1.0), ("support share <= support_share_max", "-", 1.0),
]


def _constraint_exprs(ca, x, th, cons: Constraints):
    """Inequalities ``g_i >= 0`` in display units, one per entry of :data:`_G_INFO`."""
    s = _spring_terms(ca, x, th)
    D1, D2, L1, L2, lm, P = x[0], x[1], x[2], x[3], x[5], x[6]
    m0, h0, g = th[0], th[8], th[13]
    ws = cons.working_stroke
    sag = cons.payload_change * m0 * g / s["k_iso"]
    V_low = s["V"] - s["slope"] * ws
    g_ = [D2 - D1 - 2.0 * cons.clearance,
          cons.stroke - sag,
          V_low / s["V"] - cons.min_volume,
          L1 - ws,
          L2 - ws - h0,
          L1 - lm,
          P - cons.pressure_min,
          cons.pressure_max - P,
          s["share"] - cons.support_share_min,
          cons.support_share_max - s["share"]]
    # in display units (mm, bar, -), so that IPOPT's tolerances mean the same for every row
    return ca.vertcat(*[gi * fac for gi, (_, _, fac) in zip(g_, _G_INFO)]), [n for n, _, _ in _G_INFO]


# --------------------------------------------------------------------------------------------
# numeric helpers
# --------------------------------------------------------------------------------------------

def reference_design(base: ParameterSet) -> dict[str, float]:
    """The set's spring as a design dict (SI), pressure from the set.

    Parameters
    ----------
    base : ParameterSet
        Reference set (its geometry and pressure).
    """
    g_ = base.geometry
    return {"D1": g_.D1, "D2": g_.D2, "L1": g_.L1, "L2": g_.L2, "eps2": g_.eps2, "lm": g_.lm,
            "pressure_abs": base.gas.pressure_abs}


def paper_design(base: ParameterSet, mass_kg: float) -> dict[str, float]:
    """The paper's spring at payload ``mass_kg``: its geometry at the paper's pressure rule.

    The paper sets ``P = P0 + m0 g / A_ef`` (1.2 bar at 10 kg, 2.0 bar at 50 kg, Section
    5.2); the rig's supports carry the rest (the platform and the connector's pull), as in
    every chapter of the study.

    Parameters
    ----------
    base : ParameterSet
        Reference set.
    mass_kg : float
        Payload (kg).
    """
    d = reference_design(base)
    d["pressure_abs"] = base.gas.p_atm + mass_kg * units.G / (base.rig.n_springs * base.geometry.A_ef)
    return d


def _as_vector(design: Mapping[str, float]) -> np.ndarray:
    missing = [v for v in VARIABLES if v not in design]
    if missing:
        raise ValueError(f"design: missing {missing[0]!r}; required: {', '.join(VARIABLES)}")
    return np.array([float(design[v]) for v in VARIABLES])


def design_params(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                  cons: Constraints | None = None) -> ParameterSet:
    """The :class:`~pneustudy.params.ParameterSet` of a design at payload ``mass_kg`` (validated).

    Geometry and pressure from ``design``; with ``cons.rubber_damping = 1`` the rubber's
    ``b`` scaled by the geometric factor of Eq 17 relative to ``base``'s spring. The support
    share is implied: the simulator's balanced start adds ``spring.static_imbalance``.

    Parameters
    ----------
    base : ParameterSet
        Reference set (rubber, gas, rig).
    design : mapping
        Values of :data:`VARIABLES` (SI).
    mass_kg : float
        Payload (kg).
    cons : Constraints, optional
        Default :func:`load_constraints`.
    """
    cons = cons or load_constraints()
    x = _as_vector(design)
    if x[5] > x[2] and x[5] - x[2] <= 1e-6 * x[2]:   # lm = L1 up to the solver's rounding
        x[5] = x[2]
    vals = {"geometry.D1": x[0], "geometry.D2": x[1], "geometry.L1": x[2], "geometry.L2": x[3],
            "geometry.eps2": x[4], "geometry.lm": x[5], "gas.pressure_abs": x[6], "rig.payload": float(mass_kg)}
    if cons.rubber_damping:
        g_ = base.geometry
        vals["rubber.b"] = base.rubber.b * _geom_factor_np(x[0], x[4], x[3]) / _geom_factor_np(g_.D1, g_.eps2, g_.L2)
    return base.with_values(vals, note="design")


_FUN_CACHE: dict[tuple, Any] = {}


def _cached(mount: bool, n_grid: int, cons: Constraints):
    key = (mount, n_grid, cons)
    if key not in _FUN_CACHE:
        _FUN_CACHE[key] = _functions(mount, n_grid, cons)
    return _FUN_CACHE[key]


def transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float, freq_hz,
                     cons: Constraints | None = None) -> np.ndarray:
    """``|T|`` of a design from the casadi expression (the objective's integrand).

    Equals :func:`pneustudy.linear.transmissibility` of :func:`design_params` (tested).

    Parameters
    ----------
    base : ParameterSet
        Reference set.
    design : mapping
        Values of :data:`VARIABLES` (SI).
    mass_kg : float
        Payload (kg).
    freq_hz : array_like
        Frequencies (Hz), > 0.
    cons : Constraints, optional
        Only ``rubber_damping`` matters here.
    """
    import casadi as ca

    cons = cons or load_constraints()
    f = np.atleast_1d(np.asarray(freq_hz, float))
    x = ca.DM(_as_vector(design))
    th = ca.DM(_theta(base, mass_kg, cons.rubber_damping))
    mount = _has_mount(base, mass_kg)
    return np.array([math.sqrt(float(_T2(ca, x, th, 2 * math.pi * fi, mount))) for fi in f])


def band_transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                          band: tuple[float, float] = (5.0, 100.0), n: int = N_BAND,
                          cons: Constraints | None = None) -> float:
    """Band-averaged ``|T|`` (a ratio): the mean on :func:`band_grid` of the exact linear model.

    Parameters
    ----------
    base, design, mass_kg, cons
        As :func:`transmissibility`.
    band : (float, float)
        Band (Hz).
    n : int
        Grid points.
    """
    from . import linear

    p = design_params(base, design, mass_kg, cons)
    return float(np.mean(linear.transmissibility(p, band_grid(band, n))))


def evaluate_constraints(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                         cons: Constraints | None = None):
    """Every constraint of a design: value of ``g >= 0`` in its own unit, and whether it holds.

    Bounds of the box (envelope, eps2) are included as rows too.

    Parameters
    ----------
    base, design, mass_kg
        As :func:`transmissibility`.
    cons : Constraints, optional
        Default :func:`load_constraints`.

    Returns
    -------
    pandas.DataFrame
        Columns ``constraint``, ``margin`` (>= 0 when met), ``unit``, ``ok``, ``binding``
        (margin within 1e-4 of its scale).
    """
    import casadi as ca
    import pandas as pd

    cons = cons or load_constraints()
    x = _as_vector(design)
    gfun = _cached(_has_mount(base, mass_kg), N_BAND, cons)[1]
    g = np.array(gfun(ca.DM(x / _SCALE), ca.DM(_theta(base, mass_kg, cons.rubber_damping)))).ravel()
    rows = []
    for (name, unit, _), gi in zip(_G_INFO, g):
        rows.append({"constraint": name, "margin": gi, "unit": unit})
    lo, hi = _box(base, cons)
    for i, v in enumerate(VARIABLES):
        unit, fac = _DISPLAY[v]
        if v in ("lm", "pressure_abs"):
            continue
        u = "" if unit == "-" else f" {unit}"
        rows.append({"constraint": f"{v} >= {lo[i] * fac:.4g}{u}", "margin": (x[i] - lo[i]) * fac, "unit": unit})
        rows.append({"constraint": f"{v} <= {hi[i] * fac:.4g}{u}", "margin": (hi[i] - x[i]) * fac, "unit": unit})
    df = pd.DataFrame(rows)
    scale = df["unit"].map({"mm": 1.0, "bar": 0.01, "-": 0.01}).fillna(1.0)
    df["ok"] = df["margin"] >= -1e-6 * scale
    df["binding"] = df["margin"].abs() <= 1e-3 * scale
    return df


def _box(base: ParameterSet, cons: Constraints) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (SI) of :data:`VARIABLES`."""
    r = reference_design(base)
    e = cons.envelope
    lo = np.array([r["D1"] * (1 - e), r["D2"] * (1 - e), r["L1"] * (1 - e), r["L2"] * (1 - e), cons.eps2_min,
                   0.0, cons.pressure_min])
    hi = np.array([r["D1"] * (1 + e), r["D2"] * (1 + e), r["L1"] * (1 + e), r["L2"] * (1 + e), cons.eps2_max,
                   r["L1"] * (1 + e), cons.pressure_max])
    return lo, hi


class DesignInfeasible(RuntimeError):
    """No design meets the constraints; ``constraint`` and ``violation`` say which and by how much."""

    def __init__(self, message: str, constraint: str, violation: float, unit: str):
        super().__init__(message)
        self.constraint = constraint
        self.violation = violation
        self.unit = unit


@dataclass
class DesignResult:
    """Outcome of :func:`optimise` for one payload.

    Attributes
    ----------
    mass_kg : float
        Payload (kg).
    design : dict
        Optimal values of :data:`VARIABLES` (SI).
    band_T : float
        Band-averaged ``|T|`` of the optimum (linear, ratio).
    band_T_paper : float
        Same for :func:`paper_design` at this payload.
    band : (float, float)
        Band (Hz).
    params : ParameterSet
        :func:`design_params` of the optimum.
    constraints : pandas.DataFrame
        :func:`evaluate_constraints` of the optimum.
    starts : pandas.DataFrame
        One row per start: status, objective, feasible.
    support_share : float
        Share of the moving weight carried by the support springs.
    base : ParameterSet
        The reference set.
    cons : Constraints
        The constraints used.
    """

    mass_kg: float
    design: dict[str, float]
    band_T: float
    band_T_paper: float
    band: tuple[float, float]
    params: ParameterSet
    constraints: Any
    starts: Any
    support_share: float
    base: ParameterSet
    cons: Constraints

    @property
    def constraints_ok(self) -> bool:
        """Whether every constraint holds at the optimum."""
        return bool(self.constraints["ok"].all())

    @property
    def binding(self) -> list[str]:
        """Names of the constraints active at the optimum."""
        return list(self.constraints.loc[self.constraints["binding"], "constraint"])

    @property
    def improvement(self) -> float:
        """``band_T_paper / band_T``."""
        return self.band_T_paper / self.band_T


def _support_share(base: ParameterSet, design: Mapping[str, float], mass_kg: float, cons: Constraints) -> float:
    import casadi as ca

    s = _spring_terms(ca, ca.DM(_as_vector(design)), ca.DM(_theta(base, mass_kg, cons.rubber_damping)))
    return float(s["share"])


def optimise(mass_kg: float, band: tuple[float, float] = (5.0, 100.0), *, base: ParameterSet | str = "adopted",
             cons: Constraints | None = None, starts: int = 6, seed: int = 0, n_grid: int = N_BAND,
             ipopt_options: Mapping[str, Any] | None = None) -> DesignResult:
    """Minimise the band-averaged transmissibility at one payload (module doc).

    Parameters
    ----------
    mass_kg : float
        Payload (kg), in (0, 1000].
    band : (float, float)
        Band (Hz), within [0.5, 200].
    base : ParameterSet or str
        Reference set: rubber, gas, rig and the reference spring (default ``'adopted'``).
    cons : Constraints, optional
        Default :func:`load_constraints`.
    starts : int
        Number of IPOPT starts (>= 1): the reference spring, then seeded uniform draws.
    seed : int
        Seed of the draws.
    n_grid : int
        Points of the band grid.
    ipopt_options : mapping, optional
        Extra IPOPT options.

    Raises
    ------
    DesignInfeasible
        When no start converges to a feasible point; names the constraint and by how much.
    """
    import casadi as ca
    import pandas as pd

    from . import params as _params

    check_range("mass_kg", mass_kg, 0, 1000, lo_open=True, unit="kg")
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise ValueError(f"starts: {starts!r} is out of range; allowed integers >= 1")
    freqs = band_grid(band, n_grid)
    base = _params.load(base) if isinstance(base, str) else base
    cons = cons or load_constraints()
    mount = _has_mount(base, mass_kg)
    fobj, fg, names, xs, th, w, obj, g = _cached(mount, n_grid, cons)
    theta = _theta(base, mass_kg, cons.rubber_damping)
    omega = 2 * math.pi * freqs
    lo, hi = _box(base, cons)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 500,
            "ipopt.tol": 1e-10, "ipopt.acceptable_tol": 1e-8}
    opts.update({f"ipopt.{k}" if not k.startswith("ipopt.") else k: v for k, v in (ipopt_options or {}).items()})
    p_sym = ca.vertcat(th, w)
    solver = ca.nlpsol("design", "ipopt", {"x": xs, "f": obj, "g": g, "p": p_sym}, opts)
    pvec = np.concatenate([theta, omega])
    rng = np.random.default_rng(seed)
    x0s = [np.clip(_as_vector(paper_design(base, mass_kg)), lo, hi)]
    for _ in range(starts - 1):
        x0s.append(lo + (hi - lo) * rng.uniform(size=7))
    lbg = np.zeros(len(names))
    ubg = np.full(len(names), np.inf)
    rows, best = [], None
    for i, x0 in enumerate(x0s):
        sol = solver(x0=x0 / _SCALE, lbx=lo / _SCALE, ubx=hi / _SCALE, lbg=lbg, ubg=ubg, p=pvec)
        st = solver.stats()
        xopt = np.clip(np.array(sol["x"]).ravel() * _SCALE, lo, hi)   # IPOPT relaxes bounds by 1e-8
        gval = np.array(fg(ca.DM(xopt / _SCALE), ca.DM(theta))).ravel()
        feas = bool(np.all(gval >= -1e-6))
        fval = float(sol["f"])
        rows.append({"start": i, "status": st["return_status"], "band_T": fval, "feasible": feas,
                     **{v: xopt[j] for j, v in enumerate(VARIABLES)}})
        if feas and st["success"] and (best is None or fval < best[0] - 1e-12):
            best = (fval, xopt)
    start_tab = pd.DataFrame(rows)
    if best is None:
        feas_rows = start_tab[start_tab["feasible"]]
        if len(feas_rows):   # converged to a feasible point but IPOPT complained: keep the best
            r = feas_rows.sort_values("band_T").iloc[0]
            best = (float(r["band_T"]), np.array([r[v] for v in VARIABLES], float))
        else:
            _raise_infeasible(base, mass_kg, cons, theta, lo, hi, x0s[0])
    xopt = best[1]
    d = dict(zip(VARIABLES, map(float, xopt)))
    pset = design_params(base, d, mass_kg, cons)
    res = DesignResult(mass_kg=float(mass_kg), design=d, band_T=band_transmissibility(base, d, mass_kg, band, n_grid, cons),
                       band_T_paper=band_transmissibility(base, paper_design(base, mass_kg), mass_kg, band, n_grid, cons),
                       band=(float(band[0]), float(band[1])), params=pset,
                       constraints=evaluate_constraints(base, d, mass_kg, cons), starts=start_tab,
                       support_share=_support_share(base, d, mass_kg, cons), base=base, cons=cons)
    return res


def _raise_infeasible(base, mass_kg, cons, theta, lo, hi, x0) -> None:
    """Elastic problem: minimise the scaled slacks; raise naming the largest one."""
    import casadi as ca

    mount = _has_mount(base, mass_kg)
    xs = ca.SX.sym("x", 7)
    sl = ca.SX.sym("s", len(_G_INFO))
    g, _ = _constraint_exprs(ca, xs * ca.DM(_SCALE), ca.DM(theta), cons)
    # slack scale (display units): 1 mm for lengths, 0.01 bar, 0.01 for ratios
    scale = np.array([{"mm": 1.0, "bar": 0.01, "-": 0.01}[u] for _, u, _ in _G_INFO])
    obj = ca.sum1(sl / ca.DM(scale))
    solver = ca.nlpsol("elastic", "ipopt", {"x": ca.vertcat(xs, sl), "f": obj, "g": g + sl},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 1000})
    del mount
    sol = solver(x0=np.concatenate([x0 / _SCALE, np.ones(len(_G_INFO)) * scale]),
                 lbx=np.concatenate([lo / _SCALE, np.zeros(len(_G_INFO))]),
                 ubx=np.concatenate([hi / _SCALE, np.full(len(_G_INFO), np.inf)]),
                 lbg=np.zeros(len(_G_INFO)), ubg=np.full(len(_G_INFO), np.inf))
    s = np.array(sol["x"]).ravel()[7:]
    k = int(np.argmax(s / scale))
    name, unit, _ = _G_INFO[k]
    amount = s[k]
    raise DesignInfeasible(f"design: no design at {mass_kg:g} kg meets the constraints; '{name}' must be "
                           f"relaxed by {amount:.3g} {unit}", name, float(amount), unit)


def confirm(results: Sequence[DesignResult], *, n_grid: int = N_BAND, executor=None, progress: bool = False,
            **options: Any):
    """Nonlinear band average of each optimum and of the paper's design, on the optimiser's grid.

    One :func:`pneustudy.simulate.sweep` over the band grid (``n_grid`` log-spaced
    frequencies, ends included; the default is the grid the optimiser averages over) and
    every design (balanced start: the supports carry the share of the weight the design gives
    them), and the exact linear model on the same grid.

    Parameters
    ----------
    results : sequence of DesignResult
        Optima from :func:`optimise` (same band).
    n_grid : int
        Frequencies of the check.
    executor : concurrent.futures.Executor, optional
        Passed to :func:`pneustudy.simulate.sweep`.
    progress : bool
        Progress bar.
    **options
        Passed to :func:`pneustudy.simulate.sweep`.

    Returns
    -------
    pandas.DataFrame
        One row per result: ``mass_kg``, ``band_T_paper_linear``, ``band_T_paper_nonlinear``,
        ``band_T_opt_linear``, ``band_T_opt_nonlinear`` (ratios) and ``nonlinear_rel_diff``
        (opt nonlinear / linear - 1). A design whose run hits an end stop of the rig at some
        frequency of the band has no nonlinear band average (NaN), not an error.
    """
    import pandas as pd

    from . import linear, simulate

    if not results:
        raise ValueError("results: empty; give at least one DesignResult")
    bands = {r.band for r in results}
    if len(bands) != 1:
        raise ValueError("results: all results must share one band")
    f = band_grid(results[0].band, n_grid)
    variants, psets = [], []
    keys = ["geometry." + v for v in VARIABLES[:6]] + ["gas.pressure_abs", "rig.payload", "rubber.b"]
    for r in results:
        for p in (design_params(r.base, paper_design(r.base, r.mass_kg), r.mass_kg, r.cons), r.params):
            psets.append(p)
            variants.append({k: p.get(k) for k in keys})
    base = results[0].base
    options.setdefault("on_error", "flag")
    df = simulate.sweep(f, overrides=variants, params=base, progress=progress, executor=executor, **options)
    Tn = df["T_pct"].to_numpy().reshape(len(f), len(variants)) / 100.0
    rows = []
    for i, r in enumerate(results):
        out = {"mass_kg": r.mass_kg}
        for j, tag in ((2 * i, "paper"), (2 * i + 1, "opt")):
            out[f"band_T_{tag}_linear"] = float(np.mean(linear.transmissibility(psets[j], f)))
            out[f"band_T_{tag}_nonlinear"] = float(np.mean(Tn[:, j]))
        out["nonlinear_rel_diff"] = out["band_T_opt_nonlinear"] / out["band_T_opt_linear"] - 1.0
        rows.append(out)
    return pd.DataFrame(rows)


def results_frame(results: Sequence[DesignResult], check=None, *, details: bool = False):
    """One row per optimum: band-averaged T (%), geometry (mm), pressure (bar), constraints met.

    Parameters
    ----------
    results : sequence of DesignResult
        Optima from :func:`optimise`.
    check : pandas.DataFrame, optional
        :func:`confirm` of ``results`` (same order); without it
        ``band_T_opt_nonlinear_pct`` is NaN.
    details : bool
        Add :data:`DETAIL_COLUMNS` (improvement factor, support share, active constraints).

    Returns
    -------
    pandas.DataFrame
        :data:`COLUMNS` (and :data:`DETAIL_COLUMNS`).
    """
    import pandas as pd

    nl = [math.nan] * len(results) if check is None else list(check["band_T_opt_nonlinear"])
    rows = []
    for r, tn in zip(results, nl):
        d = r.design
        rows.append({"mass_kg": r.mass_kg, "band_T_paper_pct": 100 * r.band_T_paper, "band_T_opt_pct": 100 * r.band_T,
                     "band_T_opt_nonlinear_pct": 100 * tn, "D1_mm": 1e3 * d["D1"], "D2_mm": 1e3 * d["D2"],
                     "L1_mm": 1e3 * d["L1"], "L2_mm": 1e3 * d["L2"], "eps2": d["eps2"], "lm_mm": 1e3 * d["lm"],
                     "pressure_bar": 1e-5 * d["pressure_abs"], "constraints_ok": r.constraints_ok,
                     "improvement": r.improvement, "support_share": 0.0 if abs(r.support_share) < 1e-7 else r.support_share, "binding": "; ".join(r.binding)})
    return pd.DataFrame(rows, columns=COLUMNS + DETAIL_COLUMNS)[COLUMNS + (DETAIL_COLUMNS if details else [])]
