"""Design optimisation of the passive spring with casadi and IPOPT.

:func:`optimise` chooses the geometry (``D1, D2, L1, L2, eps2, lm``), the chamber pressure
and the rig's supports -- a spring of stiffness ``k_s`` and a viscous damper ``c_s`` between
bogie and platform, the parallel path ``-k_s z - c_s z'`` of Eq 25 (:mod:`pneustudy.rig`:
``rig.support_stiffness``, the linear damping on ``z'``) -- to minimise the **band-averaged
transmissibility**, the mean of ``|T|`` on a log-spaced grid over a band (default 5-100 Hz),
for one payload, under the constraints of :class:`Constraints` (read from
``data/design/constraints.toml``, one note per value):

* envelope: ``D1, D2, L1, L2`` within the reference spring's values ``x (1 -+ envelope)``,
  ``eps2_min <= eps2 <= eps2_max``, ``0 <= lm <= L1``; ``support_stiffness_min <= k_s <=
  support_stiffness_max``, ``0 <= c_s <= support_damping_max``;
* the connector fits the bogie: ``D2 - D1 >= 2 clearance``;
* static equilibrium at ``H = L2``: ``n ((P - P0) A_ef + F_rub(L2)) + s W = W`` with the
  moving weight ``W = (m0 + M_p) g`` (Eq 10, 21); the support share ``s`` in
  ``[support_share_min, support_share_max]``, and the supports are springs: their preload
  ``s W`` is at most ``k_s support_travel`` (a spring carries a load only by being
  compressed, so carrying weight on the supports costs stiffness);
* static stroke: a payload change of ``payload_change m0`` sags the platform by
  ``payload_change m0 g / k_iso <= stroke``, with ``k_iso = n (k_g,iso + k_x) + k_s`` the
  static stiffness with isothermal gas (Eq 11 with ``lambda = 1``, Eq 17, Eq 27);
* resonance peak: ``|T| <= peak_max`` on a log grid of :data:`N_PEAK` frequencies over
  ``[peak_f_min, peak_f_max]`` (the suspension resonance below the band included);
* chamber volume positive over the working stroke: ``V(L2 - working_stroke) >= min_volume
  V(L2)`` (Eq 6), the upper end stop ``L1 >= working_stroke`` and the connector taut over it,
  ``L2 - working_stroke >= h0`` (Eq 21), so that the linear model stays valid;
* pressure ``pressure_min <= P <= pressure_max`` (absolute).

The transmissibility is the **exact fractional frequency response** of
:mod:`pneustudy.linear` with the support damper added, ``K = k + b_n (j w)^a + j w c_s``,
written in real arithmetic for casadi so that IPOPT gets exact derivatives: ``(j w)^a = w^a
cos(a pi/2) + j w^a sin(a pi/2)``, and ``|T|^2`` from the real and imaginary parts of ``K``
and, with a compliant payload mount, of ``T = K (Z_c - m w^2) / ((K - M_p w^2)(Z_c - m w^2) -
m w^2 Z_c)``. The stiffnesses ``k_g`` (Eq 11, corrected), ``k_x`` (Eq 17, corrected) and the
volume (Eq 6) are the laws of :mod:`pneustudy.laws`; a test checks that
:func:`transmissibility` (this casadi expression) equals :func:`linear_transmissibility`
(:func:`pneustudy.linear.k_eff` of :func:`design_params` plus ``j w c_s`` through
:func:`pneustudy.linear.body_transfer`, and :func:`pneustudy.linear.transmissibility`
itself when ``c_s = 0``) to 1e-9 at random points. With ``rubber_damping = 1`` the connector's
damping coefficient scales with the geometric factor of its elastic stiffness (a fractional
Kelvin-Voigt rubber ``sigma = E eps + eta D^a eps`` in the same connector: ``b / k_x`` is a
material constant), so that a smaller connector is also a less damped one.

**A family of sets** (``base`` a list of sets or names): the geometry, pressure and supports
are shared, every member must meet its constraints, and the objective is the worst member's
band average (an epigraph variable ``t >= band_T_j``).

**Starts**: the paper's spring (:func:`paper_design`, clipped into the box), then seeded
uniform draws in the box; the best converged feasible optimum wins. Where the paper's spring
is feasible it is also a candidate, so the optimum is never worse than it. :func:`confirm`
re-evaluates designs with the nonlinear simulator (:func:`pneustudy.simulate.sweep`, the
damper as its ``inlet_damping``, the same ``-c z'`` term of Eq 25) on the same band grid.
When no start is feasible, :func:`optimise` solves the elastic problem (every inequality
relaxed by a slack in its own units, the scaled sum of slacks minimised) and raises
:class:`DesignInfeasible` naming the constraint that must be relaxed most and by how much.

Examples
--------
>>> from pneustudy import design
>>> res = design.optimise(10.0, starts=2)                         # doctest: +SKIP
>>> res.band_T, res.T_peak, res.constraints_ok, res.paper_breaks   # doctest: +SKIP
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from types import SimpleNamespace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import laws, units
from ._files import check_keys, read_toml
from ._validate import check_positive, check_range
from .params import DATA_DIR, ParameterSet

__all__ = ["Constraints", "DesignResult", "DesignInfeasible", "VARIABLES", "CONSTRAINTS_FILE",
           "load_constraints", "band_grid", "peak_grid", "reference_design", "design_params",
           "transmissibility", "linear_transmissibility", "band_transmissibility", "peak_transmissibility",
           "evaluate_constraints", "optimise", "confirm", "paper_design", "results_frame", "COLUMNS",
           "DETAIL_COLUMNS", "N_BAND", "N_PEAK"]

#: The decision variables, SI: m, m, m, m, -, m, Pa (absolute), N/m, N s/m.
VARIABLES = ("D1", "D2", "L1", "L2", "eps2", "lm", "pressure_abs", "k_support", "c_support")
_NV = len(VARIABLES)
#: Display unit and factor from SI of each variable.
_DISPLAY = {"D1": ("mm", 1e3), "D2": ("mm", 1e3), "L1": ("mm", 1e3), "L2": ("mm", 1e3),
            "eps2": ("-", 1.0), "lm": ("mm", 1e3), "pressure_abs": ("bar", 1e-5),
            "k_support": ("N/mm", 1e-3), "c_support": ("N*s/m", 1.0)}
_SCALE = np.array([1e-3, 1e-3, 1e-3, 1e-3, 1.0, 1e-3, 1e5, 1e3, 1e2])   # internal variable = SI / scale

CONSTRAINTS_FILE = DATA_DIR / "design" / "constraints.toml"
#: Fields of the constraints file and the unit of their value in the file.
_CFIELDS = {
    "envelope": "-", "eps2_min": "-", "eps2_max": "-", "clearance": "mm", "payload_change": "-",
    "stroke": "mm", "working_stroke": "mm", "min_volume": "-", "pressure_min": "bar",
    "pressure_max": "bar", "support_share_min": "-", "support_share_max": "-",
    "support_stiffness_min": "N/mm", "support_stiffness_max": "N/mm", "support_travel": "mm",
    "support_damping_max": "N*s/m", "peak_max": "%", "peak_f_min": "Hz", "peak_f_max": "Hz",
    "rubber_damping": "-",
}

#: Number of points of the band grid (log-spaced, both ends included).
N_BAND = 40
#: Number of points of the resonance-peak grid (log-spaced over ``[peak_f_min, peak_f_max]``).
N_PEAK = 300

#: Columns of :func:`results_frame` (and of ``pneustudy design``).
COLUMNS = ["mass_kg", "band_T_paper_pct", "paper_feasible", "paper_breaks", "band_T_opt_pct",
           "band_T_opt_nonlinear_pct", "T_peak_pct", "D1_mm", "D2_mm", "L1_mm", "L2_mm", "eps2", "lm_mm",
           "pressure_bar", "k_support_N_mm", "c_support_Ns_m", "constraints_ok"]
#: Extra columns of :func:`results_frame` with ``details=True``.
DETAIL_COLUMNS = ["improvement", "T_peak_paper_pct", "sag_paper_mm", "f_peak_hz", "support_share", "sag_mm",
                  "binding"]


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
    support_stiffness_min, support_stiffness_max : float
        Bounds of the support springs' total stiffness ``k_s`` (N/m).
    support_travel : float
        Largest static compression of the support springs (m): preload ``<= k_s support_travel``.
    support_damping_max : float
        Largest viscous coefficient of the support damper (N s/m); 0: no damper.
    peak_max : float
        Largest ``|T|`` (ratio) over ``[peak_f_min, peak_f_max]``.
    peak_f_min, peak_f_max : float
        Frequency range of the peak bound (Hz).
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
    support_stiffness_min: float = 0.0
    support_stiffness_max: float = 2.0e4
    support_travel: float = 20e-3
    support_damping_max: float = 1000.0
    peak_max: float = 3.0
    peak_f_min: float = 0.5
    peak_f_max: float = 200.0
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
        check_range("support_stiffness_min", self.support_stiffness_min, 0, 1e7, unit="N/m")
        check_range("support_stiffness_max", self.support_stiffness_max, 0, 1e7, unit="N/m")
        check_range("support_travel", self.support_travel, 0, 1.0, lo_open=True, unit="m")
        check_range("support_damping_max", self.support_damping_max, 0, 1e6, unit="N*s/m")
        check_range("peak_max", self.peak_max, 1.0, 1e6, lo_open=True)
        check_range("peak_f_min", self.peak_f_min, 0.1, 1000.0, unit="Hz")
        check_range("peak_f_max", self.peak_f_max, 0.1, 1000.0, unit="Hz")
        check_range("rubber_damping", self.rubber_damping, 0, 1)
        for lo, hi in (("eps2_min", "eps2_max"), ("pressure_min", "pressure_max"),
                       ("support_share_min", "support_share_max"),
                       ("support_stiffness_min", "support_stiffness_max"), ("peak_f_min", "peak_f_max")):
            if getattr(self, lo) > getattr(self, hi):
                raise ValueError(f"constraints.{lo}: {getattr(self, lo):g} is above {hi} = "
                                 f"{getattr(self, hi):g}; need {lo} <= {hi}")
        if not self.peak_f_max > self.peak_f_min:
            raise ValueError(f"constraints.peak_f_min: {self.peak_f_min:g} Hz is not below peak_f_max = "
                             f"{self.peak_f_max:g} Hz; need peak_f_min < peak_f_max")


def load_constraints(path: str | Path | None = None, **overrides: float) -> Constraints:
    """Read a constraints TOML (default ``CONSTRAINTS_FILE``, ``data/design/constraints.toml``), then apply ``overrides`` (SI).

    Each entry of ``[constraints]`` is ``{ value, unit, note }`` with the unit of the default
    file; missing entries keep the defaults of :class:`Constraints`.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The TOML file.
    **overrides : float
        Field values in SI, e.g. ``stroke=2e-3`` or ``peak_max=3.0`` (a ratio).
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


def peak_grid(cons: Constraints, n: int = N_PEAK) -> np.ndarray:
    """The :data:`N_PEAK` log-spaced frequencies (Hz) on which the optimiser bounds ``|T|``.

    Parameters
    ----------
    cons : Constraints
        Its ``peak_f_min`` and ``peak_f_max``.
    n : int
        Number of points (>= 2).
    """
    return np.logspace(math.log10(cons.peak_f_min), math.log10(cons.peak_f_max), int(n))


# --------------------------------------------------------------------------------------------
# the physics in casadi (same definitions as spring.py and linear.py)
# --------------------------------------------------------------------------------------------

_NTH = 13   # length of _theta


def _theta(base: ParameterSet, mass_kg: float, rubber_damping: float) -> np.ndarray:
    """Fixed parameters of the design problem for one set (SI)."""
    r, g_, rg = base.rubber, base.geometry, base.rig
    G_ref = _geom_factor_np(g_.D1, g_.eps2, g_.L2)
    b_per_G = r.b / G_ref if rubber_damping else 0.0
    b_fixed = 0.0 if rubber_damping else r.b
    kc = rg.mount_stiffness if mass_kg > 0 else 0.0
    cc = 2.0 * rg.mount_damping_ratio * math.sqrt(kc * mass_kg) if kc > 0 else 0.0
    return np.array([mass_kg, rg.platform_mass, kc, cc, base.gas.polytropic_index, base.gas.p_atm,
                     r.E * r.thickness, r.alpha, r.h0, b_fixed, b_per_G, rg.n_springs, units.G])


def _geom_factor(D1, eps2, H):
    """Geometric factor ``G`` of Eq 17, ``k_x = E delta G``: the stiffness (:mod:`pneustudy.laws`)
    of a wall of unit modulus and thickness at ``H``, active (floats or casadi symbols)."""
    dm = eps2 * D1
    return -laws.rubber_elastic_dz(H, laws.rubber_constant(1.0, 1.0, eps2, dm), laws.rubber_c2(D1, dm), 0.0 * H)


def _geom_factor_np(D1: float, eps2: float, H: float) -> float:
    """:func:`_geom_factor` on floats."""
    return float(_geom_factor(D1, eps2, H))


def _spring_terms(ca, x, th):
    """Casadi expressions of the spring and supports at ``H = L2``: a dict of SI quantities
    (Eq 6, 10, 11, 17, 21, 25).

    The forces and stiffnesses are the laws of :mod:`pneustudy.laws` on casadi symbols."""
    D1, D2, L1, L2, e2, lm, P, k_s, c_s = (x[i] for i in range(_NV))
    m0, Mp, kc, cc, lam, P0, Ed, a, h0, b_fixed, b_per_G, n, g = (th[i] for i in range(_NTH))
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
            "F_rub": F_rub, "b": b, "k": k, "k_iso": k_iso, "share": share, "W": W, "k_s": k_s, "c_s": c_s}


def _T2(ca, x, th, w, mount: bool):
    """``|T(j w)|^2`` of one member: :func:`pneustudy.linear.body_transfer` in real arithmetic
    (:class:`pneustudy.linear.RealPair` on casadi symbols), the spring impedance from
    :func:`_spring_terms` plus the support damper."""
    from . import linear  # lazily: python-control is imported only when a problem is built
    s = _spring_terms(ca, x, th)
    m0, Mp, kc, cc, a = th[0], th[1], th[2], th[3], th[7]
    wa = w**a
    K = linear.RealPair(s["k"] + s["b"] * wa * ca.cos(a * math.pi / 2.0),
                        s["b"] * wa * ca.sin(a * math.pi / 2.0) + w * s["c_s"])
    bodies = SimpleNamespace(has_mount=mount, moving_mass=m0 + Mp, platform_mass=Mp, payload=m0,
                             mount_stiffness=kc, mount_damping=cc)
    return linear.body_transfer(K, bodies, linear.RealPair(0.0, w)).abs2()


def _has_mount(base: ParameterSet, mass_kg: float) -> bool:
    return base.rig.mount_stiffness > 0 and mass_kg > 0


#: Inequalities ``g >= 0`` shared by every member: name, unit, display factor.
_G_GEOM = [
    ("clearance", "mm", 1e3), ("volume over the working stroke", "-", 1.0),
    ("upper end stop (L1 >= working stroke)", "mm", 1e3), ("lm <= L1", "mm", 1e3),
    ("pressure >= pressure_min", "bar", 1e-5), ("pressure <= pressure_max", "bar", 1e-5),
]
#: Inequalities of each member (the resonance-peak row stands for the N_PEAK grid rows).
_G_MEMBER = [
    ("static stroke", "mm", 1e3), ("connector taut over the working stroke", "mm", 1e3),
    ("support share >= support_share_min", "-", 1.0), ("support share <= support_share_max", "-", 1.0),
    ("support preload <= k_s x support_travel", "N", 1.0),
]
_PEAK = ("resonance peak", "%", 100.0)
#: Slack scale (display units) of the elastic problem and of the ``ok``/``binding`` tolerances.
_UNIT_SCALE = {"mm": 1.0, "bar": 0.01, "-": 0.01, "N": 0.1, "%": 1.0}


def _geom_exprs(ca, x, cons: Constraints):
    """Member-independent inequalities, display units (:data:`_G_GEOM`)."""
    D1, D2, L1, L2, e2, lm, P = (x[i] for i in range(7))
    A = math.pi * D1**2 / 4.0
    slope = A * (1.0 + e2 + e2**2) / 3.0
    V = math.pi / 4.0 * (D1**2 * L1 + D2**2 * L2 - (e2 * D1)**2 * lm) + slope * L2
    ws = cons.working_stroke
    g_ = [D2 - D1 - 2.0 * cons.clearance, (V - slope * ws) / V - cons.min_volume, L1 - ws, L1 - lm,
          P - cons.pressure_min, cons.pressure_max - P]
    return [gi * fac for gi, (_, _, fac) in zip(g_, _G_GEOM)]


def _member_exprs(ca, x, th, cons: Constraints, w_peak, mount: bool):
    """Inequalities of one member, display units: :data:`_G_MEMBER`, then one peak row per
    frequency of ``w_peak``."""
    s = _spring_terms(ca, x, th)
    L2 = x[3]
    m0, h0, g = th[0], th[8], th[12]
    sag = cons.payload_change * m0 * g / s["k_iso"]
    g_ = [cons.stroke - sag, L2 - cons.working_stroke - h0, s["share"] - cons.support_share_min,
          cons.support_share_max - s["share"], s["k_s"] * cons.support_travel - s["share"] * s["W"]]
    out = [gi * fac for gi, (_, _, fac) in zip(g_, _G_MEMBER)]
    for i in range(w_peak.shape[0]):
        out.append(_PEAK[2] * (cons.peak_max - ca.sqrt(_T2(ca, x, th, w_peak[i], mount))))
    return out


def _band_expr(ca, x, th, w, mount: bool):
    n = w.shape[0]
    return sum(ca.sqrt(_T2(ca, x, th, w[i], mount)) for i in range(n)) / n


def _functions(mounts: tuple[bool, ...], n_grid: int, n_peak: int, cons: Constraints):
    """Casadi objects of the problem for members with these mount flags: the decision vector
    (with the epigraph variable for a family), parameters (each member's theta, the band grid,
    each member's peak grid of ``n_peak`` points), objective, constraints, their row info, and
    functions of the constraints and of the members' band means."""
    import casadi as ca

    nm = len(mounts)
    xs = ca.SX.sym("x", _NV)
    x = xs * ca.DM(_SCALE)
    ths = [ca.SX.sym(f"theta{j}", _NTH) for j in range(nm)]
    w = ca.SX.sym("w", n_grid)
    wps = [ca.SX.sym(f"wp{j}", n_peak) for j in range(nm)]
    bands = [_band_expr(ca, x, ths[j], w, mounts[j]) for j in range(nm)]
    g = _geom_exprs(ca, x, cons)
    info = [(n_, u, -1) for n_, u, _ in _G_GEOM]
    for j in range(nm):
        g += _member_exprs(ca, x, ths[j], cons, wps[j], mounts[j])
        info += [(n_, u, j) for n_, u, _ in _G_MEMBER] + [(_PEAK[0], _PEAK[1], j)] * n_peak
    n_g = len(g)
    if nm == 1:
        z, obj = xs, bands[0]
    else:   # worst member: min t subject to band_j <= t
        t = ca.SX.sym("t")
        z, obj = ca.vertcat(xs, t), t
        g += [100.0 * (t - bj) for bj in bands]
    p = ca.vertcat(*ths, w, *wps)
    fun_g = ca.Function("g", [xs, p], [ca.vertcat(*g[:n_g])])
    fun_band = ca.Function("band", [xs, p], [ca.vertcat(*bands)])
    return {"z": z, "p": p, "obj": obj, "g": ca.vertcat(*g), "info": info, "fun_g": fun_g,
            "fun_band": fun_band, "xs": xs, "nm": nm}


_FUN_CACHE: dict[tuple, Any] = {}


def _cached(mounts: tuple[bool, ...], n_grid: int, n_peak: int, cons: Constraints):
    key = (mounts, n_grid, n_peak, cons)
    if key not in _FUN_CACHE:
        _FUN_CACHE[key] = _functions(mounts, n_grid, n_peak, cons)
    return _FUN_CACHE[key]


# --------------------------------------------------------------------------------------------
# numeric helpers
# --------------------------------------------------------------------------------------------

def _members(base) -> list[ParameterSet]:
    """A set, a set name, or a non-empty sequence of them, as a list of sets."""
    from . import params as _params

    if isinstance(base, str) and base in _params.families():
        base = list(_params.load_family(base).values())  # a named family: its members
    elif isinstance(base, _params.Family):
        base = list(base.values())
    if isinstance(base, (ParameterSet, str)):
        base = [base]
    out = [_params.load(b) if isinstance(b, str) else b for b in base]
    if not out:
        raise ValueError("base: empty family; give at least one parameter set")
    for b in out:
        if not isinstance(b, ParameterSet):
            raise ValueError(f"base: {b!r} is not a ParameterSet or a set name")
    return out


def reference_design(base: ParameterSet) -> dict[str, float]:
    """The set's spring as a design dict (SI): its geometry, pressure and support stiffness, no damper.

    Parameters
    ----------
    base : ParameterSet
        Reference set (its geometry and pressure).
    """
    g_ = base.geometry
    return {"D1": g_.D1, "D2": g_.D2, "L1": g_.L1, "L2": g_.L2, "eps2": g_.eps2, "lm": g_.lm,
            "pressure_abs": base.gas.pressure_abs, "k_support": base.rig.support_stiffness, "c_support": 0.0}


def paper_design(base: ParameterSet, mass_kg: float, cons: Constraints | None = None) -> dict[str, float]:
    """The paper's spring at payload ``mass_kg``: its geometry at the paper's pressure rule, on support springs.

    The paper sets ``P = P0 + m0 g / A_ef`` (1.2 bar at 10 kg, 2.0 bar at 50 kg, Section
    5.2); the rig's supports carry the rest (the platform and the connector's pull). They
    are springs (the paper has no damper): the softest that carry that preload within
    ``cons.support_travel``, ``k_s = max(rig.support_stiffness, preload / support_travel)``.

    Parameters
    ----------
    base : ParameterSet
        Reference set.
    mass_kg : float
        Payload (kg).
    cons : Constraints, optional
        Default :func:`load_constraints`; its ``support_travel``.
    """
    import casadi as ca

    cons = cons or load_constraints()
    d = reference_design(base)
    d["pressure_abs"] = base.gas.p_atm + mass_kg * units.G / (base.rig.n_springs * base.geometry.A_ef)
    s = _spring_terms(ca, ca.DM(_as_vector(d)), ca.DM(_theta(base, mass_kg, cons.rubber_damping)))
    preload = float(s["share"] * s["W"])
    d["k_support"] = max(base.rig.support_stiffness, preload / cons.support_travel)
    return d


def _as_vector(design: Mapping[str, float]) -> np.ndarray:
    missing = [v for v in VARIABLES if v not in design]
    if missing:
        raise ValueError(f"design: missing {missing[0]!r}; required: {', '.join(VARIABLES)}")
    return np.array([float(design[v]) for v in VARIABLES])


def design_params(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                  cons: Constraints | None = None) -> ParameterSet:
    """The :class:`~pneustudy.params.ParameterSet` of a design at payload ``mass_kg`` (validated).

    Geometry, pressure and ``rig.support_stiffness`` from ``design``; with
    ``cons.rubber_damping = 1`` the rubber's ``b`` scaled by the geometric factor of Eq 17
    relative to ``base``'s spring. The support preload is implied: the simulator's balanced
    start adds ``spring.static_imbalance``. The damper ``c_support`` is not a field of a set:
    :func:`linear_transmissibility` and :func:`confirm` add it.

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
            "geometry.eps2": x[4], "geometry.lm": x[5], "gas.pressure_abs": x[6], "rig.payload": float(mass_kg),
            "rig.support_stiffness": max(0.0, x[7])}
    if cons.rubber_damping:
        g_ = base.geometry
        vals["rubber.b"] = base.rubber.b * _geom_factor_np(x[0], x[4], x[3]) / _geom_factor_np(g_.D1, g_.eps2, g_.L2)
    return base.with_values(vals, note="design")


def transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float, freq_hz,
                     cons: Constraints | None = None) -> np.ndarray:
    """``|T|`` of a design from the casadi expression (the objective's integrand).

    Equals :func:`linear_transmissibility` (tested).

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


def linear_transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float, freq_hz,
                            cons: Constraints | None = None) -> np.ndarray:
    """``|T|`` of a design from :mod:`pneustudy.linear`: ``k_eff`` of :func:`design_params` plus ``j w c_support``.

    The rig's bodies are :func:`pneustudy.linear.body_transfer`; with ``c_support = 0``
    this is :func:`pneustudy.linear.transmissibility` of :func:`design_params`.

    Parameters
    ----------
    base, design, mass_kg, freq_hz, cons
        As :func:`transmissibility`.
    """
    from . import linear

    p = design_params(base, design, mass_kg, cons)
    w = 2 * math.pi * np.atleast_1d(np.asarray(freq_hz, float))
    K = linear.k_eff(p, w) + 1j * w * float(design["c_support"])
    return np.abs(linear.body_transfer(K, p.rig, 1j * w))


def band_transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                          band: tuple[float, float] = (5.0, 100.0), n: int = N_BAND,
                          cons: Constraints | None = None) -> float:
    """Band-averaged ``|T|`` (a ratio): the mean on :func:`band_grid` of :func:`linear_transmissibility`.

    Parameters
    ----------
    base, design, mass_kg, cons
        As :func:`transmissibility`.
    band : (float, float)
        Band (Hz).
    n : int
        Grid points.
    """
    return float(np.mean(linear_transmissibility(base, design, mass_kg, band_grid(band, n), cons)))


def peak_transmissibility(base: ParameterSet, design: Mapping[str, float], mass_kg: float,
                          cons: Constraints | None = None) -> tuple[float, float]:
    """The largest ``|T|`` over ``[cons.peak_f_min, cons.peak_f_max]`` and where (ratio, Hz).

    A dense log grid (20 :data:`N_PEAK` points), then a bounded scalar search around its
    largest point, on :func:`linear_transmissibility`.

    Parameters
    ----------
    base, design, mass_kg, cons
        As :func:`transmissibility`.
    """
    from scipy.optimize import minimize_scalar

    cons = cons or load_constraints()
    f = peak_grid(cons, 20 * N_PEAK)
    T = linear_transmissibility(base, design, mass_kg, f, cons)
    i = int(np.argmax(T))
    lo, hi = math.log(f[max(i - 1, 0)]), math.log(f[min(i + 1, f.size - 1)])
    best = (float(T[i]), float(f[i]))
    if hi > lo:
        r = minimize_scalar(lambda u: -float(linear_transmissibility(base, design, mass_kg, [math.exp(u)], cons)[0]),
                            bounds=(lo, hi), method="bounded", options={"xatol": 1e-9})
        if -r.fun > best[0]:
            best = (float(-r.fun), math.exp(r.x))
    return best


#: Extra peak-grid points per member, placed around the design's exact peak by :func:`optimise`.
N_LOCAL = 25


def _pvec(members, mass_kg, cons, band, n_grid, n_peak, local=None) -> np.ndarray:
    """Parameter vector of :func:`_functions`: thetas, band grid, each member's peak grid (rad/s)
    -- ``n_peak`` points, the last ``N_LOCAL`` of them ``local[j]`` when given."""
    th = [_theta(b, mass_kg, cons.rubber_damping) for b in members]
    peaks = []
    for j in range(len(members)):
        if local is None:
            peaks.append(peak_grid(cons, n_peak))
        else:
            peaks.append(np.concatenate([peak_grid(cons, n_peak - N_LOCAL), local[j]]))
    return np.concatenate(th + [2 * math.pi * band_grid(band, n_grid)] + [2 * math.pi * f for f in peaks])


def evaluate_constraints(base, design: Mapping[str, float], mass_kg: float, cons: Constraints | None = None):
    """Every constraint of a design: value of ``g >= 0`` in its own unit, and whether it holds.

    The resonance peak is one row per member, its margin from :func:`peak_transmissibility`
    (exact, not the optimiser's grid); the bounds of the box (envelope, eps2, supports) are
    rows too.

    Parameters
    ----------
    base : ParameterSet, str or sequence of them
        The set, or the family (one row per member for the member constraints).
    design, mass_kg
        As :func:`transmissibility`.
    cons : Constraints, optional
        Default :func:`load_constraints`.

    Returns
    -------
    pandas.DataFrame
        Columns ``constraint``, ``margin`` (>= 0 when met), ``unit``, ``ok``, ``binding``
        (margin within 1e-3 of its scale).
    """
    import casadi as ca
    import pandas as pd

    cons = cons or load_constraints()
    members = _members(base)
    x = _as_vector(design)
    mounts = tuple(_has_mount(b, mass_kg) for b in members)
    F = _cached(mounts, 2, 2, cons)
    g = np.array(F["fun_g"](ca.DM(x / _SCALE), ca.DM(_pvec(members, mass_kg, cons, (5.0, 100.0), 2, 2)))).ravel()
    rows = []
    def tag(j):
        return "" if len(members) == 1 or j < 0 else f" [{members[j].name}]"

    for (name, unit, j), gi in zip(F["info"], g):
        if name == _PEAK[0]:
            continue
        rows.append({"constraint": name + tag(j), "margin": gi, "unit": unit})
    for j, b in enumerate(members):
        T_pk, f_pk = peak_transmissibility(b, design, mass_kg, cons)
        rows.append({"constraint": _PEAK[0] + tag(j), "margin": 100.0 * (cons.peak_max - T_pk), "unit": "%"})
    lo, hi = _box(members[0], cons)
    for i, v in enumerate(VARIABLES):
        unit, fac = _DISPLAY[v]
        if v in ("lm", "pressure_abs"):
            continue
        u = "" if unit == "-" else f" {unit}"
        rows.append({"constraint": f"{v} >= {lo[i] * fac:.4g}{u}", "margin": (x[i] - lo[i]) * fac, "unit": unit})
        rows.append({"constraint": f"{v} <= {hi[i] * fac:.4g}{u}", "margin": (hi[i] - x[i]) * fac, "unit": unit})
    df = pd.DataFrame(rows)
    scale = df["unit"].map(_UNIT_SCALE).fillna(1.0)
    df["ok"] = df["margin"] >= -1e-4 * scale
    df["binding"] = df["margin"].abs() <= 1e-3 * scale
    return df


def _box(base: ParameterSet, cons: Constraints) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (SI) of :data:`VARIABLES`."""
    r = reference_design(base)
    e = cons.envelope
    lo = np.array([r["D1"] * (1 - e), r["D2"] * (1 - e), r["L1"] * (1 - e), r["L2"] * (1 - e), cons.eps2_min,
                   0.0, cons.pressure_min, cons.support_stiffness_min, 0.0])
    hi = np.array([r["D1"] * (1 + e), r["D2"] * (1 + e), r["L1"] * (1 + e), r["L2"] * (1 + e), cons.eps2_max,
                   r["L1"] * (1 + e), cons.pressure_max, cons.support_stiffness_max, cons.support_damping_max])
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
        Band-averaged ``|T|`` of the optimum (linear, ratio; the worst member of a family).
    band_T_paper : float
        Same for :func:`paper_design` at this payload.
    T_peak, f_peak : float
        Largest ``|T|`` of the optimum (ratio, worst member) and its frequency (Hz).
    T_peak_paper : float
        Same for the paper's spring.
    band : (float, float)
        Band (Hz).
    params : ParameterSet
        :func:`design_params` of the optimum (first member).
    constraints : pandas.DataFrame
        :func:`evaluate_constraints` of the optimum.
    paper_constraints : pandas.DataFrame
        :func:`evaluate_constraints` of the paper's spring.
    starts : pandas.DataFrame
        One row per start: status, objective, feasible.
    support_share : float
        Share of the moving weight carried by the support springs (first member).
    base : ParameterSet
        The reference set (first member).
    cons : Constraints
        The constraints used.
    members : list of ParameterSet
        The family (one set for a single-set design).
    band_T_members : list of float
        Band-averaged ``|T|`` of the optimum per member.
    """

    mass_kg: float
    design: dict[str, float]
    band_T: float
    band_T_paper: float
    T_peak: float
    f_peak: float
    T_peak_paper: float
    band: tuple[float, float]
    params: ParameterSet
    constraints: Any
    paper_constraints: Any
    starts: Any
    support_share: float
    base: ParameterSet
    cons: Constraints
    members: list = field(default_factory=list)
    band_T_members: list = field(default_factory=list)

    @property
    def constraints_ok(self) -> bool:
        """Whether every constraint holds at the optimum."""
        return bool(self.constraints["ok"].all())

    @property
    def binding(self) -> list[str]:
        """Names of the constraints active at the optimum."""
        return list(self.constraints.loc[self.constraints["binding"], "constraint"])

    @property
    def paper_feasible(self) -> bool:
        """Whether the paper's spring meets every constraint at this payload."""
        return bool(self.paper_constraints["ok"].all())

    @property
    def paper_breaks(self) -> str:
        """The constraints the paper's spring breaks and by how much (``''`` if none)."""
        bad = self.paper_constraints[~self.paper_constraints["ok"]]
        return "; ".join(f"{r.constraint} by {-r.margin:.3g} {r.unit}" for r in bad.itertuples())

    @property
    def improvement(self) -> float:
        """``band_T_paper / band_T`` (a reference only where :attr:`paper_feasible`)."""
        return self.band_T_paper / self.band_T

    @property
    def sag(self) -> float:
        """Static sag (m) for the payload change of the stroke check (first member)."""
        return self._sag(self.constraints)

    @property
    def sag_paper(self) -> float:
        """Same for the paper's spring on its support springs."""
        return self._sag(self.paper_constraints)

    def _sag(self, tab) -> float:
        margin = float(tab.loc[tab["constraint"].str.startswith("static stroke"), "margin"].iloc[0])
        return self.cons.stroke - margin * 1e-3


def _support_share(base: ParameterSet, design: Mapping[str, float], mass_kg: float, cons: Constraints) -> float:
    import casadi as ca

    s = _spring_terms(ca, ca.DM(_as_vector(design)), ca.DM(_theta(base, mass_kg, cons.rubber_damping)))
    return float(s["share"])


def _solver(F, opts):
    import casadi as ca

    return ca.nlpsol("design", "ipopt", {"x": F["z"], "f": F["obj"], "g": F["g"], "p": F["p"]}, opts)


def optimise(mass_kg: float, band: tuple[float, float] = (5.0, 100.0), *,
             base: ParameterSet | str | Sequence[ParameterSet | str] = "adopted",
             cons: Constraints | None = None, starts: int = 6, seed: int = 0, n_grid: int = N_BAND,
             ipopt_options: Mapping[str, Any] | None = None) -> DesignResult:
    """Minimise the band-averaged transmissibility at one payload (module doc).

    Parameters
    ----------
    mass_kg : float
        Payload (kg), in (0, 1000].
    band : (float, float)
        Band (Hz), within [0.5, 200].
    base : ParameterSet, str or sequence of them
        Reference set: rubber, gas, rig and the reference spring (default ``'adopted'``); a
        sequence is a family: every member's constraints hold and the worst member's band
        average is minimised (the box follows the first member's spring).
    cons : Constraints, optional
        Default :func:`load_constraints`.
    starts : int
        Number of IPOPT starts (>= 1): the paper's spring, then seeded uniform draws.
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

    check_range("mass_kg", mass_kg, 0, 1000, lo_open=True, unit="kg")
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise ValueError(f"starts: {starts!r} is out of range; allowed integers >= 1")
    band_grid(band, n_grid)
    members = _members(base)
    b0 = members[0]
    cons = cons or load_constraints()
    mounts = tuple(_has_mount(b, mass_kg) for b in members)
    F = _cached(mounts, n_grid, N_PEAK, cons)
    fl = peak_grid(cons, N_LOCAL + 1)
    local = [np.sqrt(fl[:-1] * fl[1:])] * len(members)   # midpoints until the peak is known
    lo, hi = _box(b0, cons)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 1000,
            "ipopt.tol": 1e-10, "ipopt.acceptable_tol": 1e-8}
    opts.update({f"ipopt.{k}" if not k.startswith("ipopt.") else k: v for k, v in (ipopt_options or {}).items()})
    solver = _solver(F, opts)
    nm = F["nm"]
    ng = F["g"].shape[0]
    tol = 1e-4 * np.array([_UNIT_SCALE[u] for _, u, _ in F["info"]])   # evaluate_constraints' 'ok'
    rng = np.random.default_rng(seed)
    paper = paper_design(b0, mass_kg, cons)
    x0s = [np.clip(_as_vector(paper), lo, hi)]
    for _ in range(starts - 1):
        x0s.append(lo + (hi - lo) * rng.uniform(size=_NV))

    def solve(x0, pvec):
        """One IPOPT run: (worst band mean, x, feasible on the grid, status)."""
        pd_ = ca.DM(pvec)
        z0, lbx, ubx = x0 / _SCALE, lo / _SCALE, hi / _SCALE
        if nm > 1:
            z0 = np.append(z0, np.array(F["fun_band"](ca.DM(z0), pd_)).max())
            lbx, ubx = np.append(lbx, 0.0), np.append(ubx, np.inf)
        sol = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=np.zeros(ng), ubg=np.full(ng, np.inf), p=pvec)
        xopt = np.clip(np.array(sol["x"]).ravel()[:_NV] * _SCALE, lo, hi)   # IPOPT relaxes bounds by 1e-8
        xd = ca.DM(xopt / _SCALE)
        feas = bool(np.all(np.array(F["fun_g"](xd, pd_)).ravel() >= -tol))
        return float(np.array(F["fun_band"](xd, pd_)).max()), xopt, feas, solver.stats()["return_status"]

    pvec = _pvec(members, mass_kg, cons, band, n_grid, N_PEAK, local)
    rows, best = [], None
    for i, x0 in enumerate(x0s):
        fval, xopt, feas, status = solve(x0, pvec)
        rows.append({"start": i, "status": status, "band_T": fval, "feasible": feas,
                     **{v: xopt[j] for j, v in enumerate(VARIABLES)}})
        if feas and (best is None or fval < best[0] - 1e-12):
            best = (fval, xopt)
    # the grid may step over a narrow peak: put N_LOCAL points around each member's exact peak, re-solve
    for k in range(4 if best is not None else 0):
        d = dict(zip(VARIABLES, map(float, best[1])))
        pk = [peak_transmissibility(b, d, mass_kg, cons) for b in members]
        if all(T_ <= cons.peak_max + 1e-7 for T_, _ in pk):
            break
        local = [f_ * np.exp(np.linspace(-0.01, 0.01, N_LOCAL)) for _, f_ in pk]   # f_ itself in the middle
        pvec = _pvec(members, mass_kg, cons, band, n_grid, N_PEAK, local)
        fval, xopt, feas, status = solve(best[1], pvec)
        rows.append({"start": f"peak refinement {k + 1}", "status": status, "band_T": fval, "feasible": feas,
                     **{v: xopt[j] for j, v in enumerate(VARIABLES)}})
        if feas:
            best = (fval, xopt)
    # the paper's spring itself where it is feasible: the optimum is never worse than it
    xp = _as_vector(paper)
    paper_tab = evaluate_constraints(members, paper, mass_kg, cons)
    if bool(paper_tab["ok"].all()) and np.all(xp >= lo) and np.all(xp <= hi):
        fp = max(band_transmissibility(b, paper, mass_kg, band, n_grid, cons) for b in members)
        rows.append({"start": "paper's spring", "status": "feasible", "band_T": fp, "feasible": True,
                     **{v: xp[j] for j, v in enumerate(VARIABLES)}})
        if best is None or fp < best[0]:
            best = (fp, xp)
    start_tab = pd.DataFrame(rows)
    if best is None:
        _raise_infeasible(F, members, mass_kg, cons, pvec, lo, hi, x0s[0])
    xopt = best[1]
    d = dict(zip(VARIABLES, map(float, xopt)))
    bT = [band_transmissibility(b, d, mass_kg, band, n_grid, cons) for b in members]
    bP = [band_transmissibility(b, paper, mass_kg, band, n_grid, cons) for b in members]
    pk = [peak_transmissibility(b, d, mass_kg, cons) for b in members]
    jp = int(np.argmax([p_[0] for p_ in pk]))
    return DesignResult(mass_kg=float(mass_kg), design=d, band_T=max(bT), band_T_paper=max(bP),
                        T_peak=pk[jp][0], f_peak=pk[jp][1],
                        T_peak_paper=max(peak_transmissibility(b, paper, mass_kg, cons)[0] for b in members),
                        band=(float(band[0]), float(band[1])), params=design_params(b0, d, mass_kg, cons),
                        constraints=evaluate_constraints(members, d, mass_kg, cons), paper_constraints=paper_tab,
                        starts=start_tab, support_share=_support_share(b0, d, mass_kg, cons), base=b0, cons=cons,
                        members=members, band_T_members=bT)


def _raise_infeasible(F, members, mass_kg, cons, pvec, lo, hi, x0) -> None:
    """Elastic problem: minimise the scaled slacks; raise naming the largest one."""
    import casadi as ca

    info = [r for r in F["info"] if r[0] != "worst-member epigraph"]
    g = F["fun_g"](F["xs"], ca.DM(pvec))
    sl = ca.SX.sym("s", len(info))
    scale = np.array([_UNIT_SCALE[u] for _, u, _ in info])
    obj = ca.sum1(sl / ca.DM(scale))
    solver = ca.nlpsol("elastic", "ipopt", {"x": ca.vertcat(F["xs"], sl), "f": obj, "g": g + sl},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 1000})
    g0 = np.array(F["fun_g"](ca.DM(x0 / _SCALE), ca.DM(pvec))).ravel()
    sol = solver(x0=np.concatenate([x0 / _SCALE, np.maximum(-g0, 0.0) + scale]),
                 lbx=np.concatenate([lo / _SCALE, np.zeros(len(info))]),
                 ubx=np.concatenate([hi / _SCALE, np.full(len(info), np.inf)]),
                 lbg=np.zeros(len(info)), ubg=np.full(len(info), np.inf))
    s = np.array(sol["x"]).ravel()[_NV:]
    k = int(np.argmax(s / scale))
    name, unit, j = info[k]
    if len(members) > 1 and j >= 0:
        name = f"{name} [{members[j].name}]"
    raise DesignInfeasible(f"design: no design at {mass_kg:g} kg meets the constraints; '{name}' must be "
                           f"relaxed by {s[k]:.3g} {unit}", name, float(s[k]), unit)


def confirm(results: Sequence[DesignResult], *, n_grid: int = N_BAND, executor=None, progress: bool = False,
            **options: Any):
    """Nonlinear band average of each optimum and of the paper's design, on the optimiser's grid.

    :func:`pneustudy.simulate.sweep` over the band grid (``n_grid`` log-spaced frequencies,
    ends included; the default is the grid the optimiser averages over), one sweep per
    support damper (the simulator's ``inlet_damping``, the ``-c z'`` term of Eq 25), balanced
    start (the supports carry the preload the design gives them), on the first member of a
    family; and the linear model on the same grid.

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

    from . import simulate

    if not results:
        raise ValueError("results: empty; give at least one DesignResult")
    bands = {r.band for r in results}
    if len(bands) != 1:
        raise ValueError("results: all results must share one band")
    if "inlet_damping" in options:
        raise ValueError("inlet_damping: set by each design's c_support; do not pass it")
    f = band_grid(results[0].band, n_grid)
    keys = ["geometry." + v for v in VARIABLES[:6]] + ["gas.pressure_abs", "rig.payload", "rubber.b",
                                                     "rig.support_stiffness"]
    jobs = []   # (result index, tag, design)
    for i, r in enumerate(results):
        jobs.append((i, "paper", paper_design(r.base, r.mass_kg, r.cons)))
        jobs.append((i, "opt", r.design))
    by_c: dict[float, list[int]] = {}
    for n_, (_, _, d) in enumerate(jobs):
        by_c.setdefault(float(d["c_support"]), []).append(n_)
    Tn = np.full((len(jobs), f.size), np.nan)
    options.setdefault("on_error", "flag")
    base = results[0].base
    for c, idx in by_c.items():
        variants = []
        for n_ in idx:
            i, _, d = jobs[n_]
            p = design_params(results[i].base, d, results[i].mass_kg, results[i].cons)
            variants.append({k: p.get(k) for k in keys})
        df = simulate.sweep(f, overrides=variants, params=base, progress=progress, executor=executor,
                            inlet_damping=c, **options)
        T = df["T_pct"].to_numpy().reshape(f.size, len(variants)) / 100.0
        for col, n_ in enumerate(idx):
            Tn[n_] = T[:, col]
    rows = []
    for i, r in enumerate(results):
        out = {"mass_kg": r.mass_kg}
        for n_, (ii, tag, d) in enumerate(jobs):
            if ii != i:
                continue
            out[f"band_T_{tag}_linear"] = float(np.mean(linear_transmissibility(r.base, d, r.mass_kg, f, r.cons)))
            out[f"band_T_{tag}_nonlinear"] = float(np.mean(Tn[n_]))
        out["nonlinear_rel_diff"] = out["band_T_opt_nonlinear"] / out["band_T_opt_linear"] - 1.0
        rows.append(out)
    return pd.DataFrame(rows)


def results_frame(results: Sequence[DesignResult], check=None, *, details: bool = False):
    """One row per optimum: the paper's spring (band T, feasibility), the optimum (band T, peak, geometry, supports).

    Parameters
    ----------
    results : sequence of DesignResult
        Optima from :func:`optimise`.
    check : pandas.DataFrame, optional
        :func:`confirm` of ``results`` (same order); without it
        ``band_T_opt_nonlinear_pct`` is NaN.
    details : bool
        Add :data:`DETAIL_COLUMNS` (improvement factor, the paper's peak, the optimum's peak
        frequency, support share, sag, active constraints).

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
        rows.append({"mass_kg": r.mass_kg, "band_T_paper_pct": 100 * r.band_T_paper, "paper_feasible": r.paper_feasible,
                     "paper_breaks": r.paper_breaks, "band_T_opt_pct": 100 * r.band_T,
                     "band_T_opt_nonlinear_pct": 100 * tn, "T_peak_pct": 100 * r.T_peak,
                     "D1_mm": 1e3 * d["D1"], "D2_mm": 1e3 * d["D2"],
                     "L1_mm": 1e3 * d["L1"], "L2_mm": 1e3 * d["L2"], "eps2": d["eps2"], "lm_mm": 1e3 * d["lm"],
                     "pressure_bar": 1e-5 * d["pressure_abs"], "k_support_N_mm": 1e-3 * d["k_support"],
                     "c_support_Ns_m": d["c_support"], "constraints_ok": r.constraints_ok,
                     "improvement": r.improvement, "T_peak_paper_pct": 100 * r.T_peak_paper,
                     "sag_paper_mm": 1e3 * r.sag_paper, "f_peak_hz": r.f_peak,
                     "support_share": 0.0 if abs(r.support_share) < 1e-7 else r.support_share,
                     "sag_mm": 1e3 * r.sag, "binding": "; ".join(r.binding)})
    return pd.DataFrame(rows, columns=COLUMNS + DETAIL_COLUMNS)[COLUMNS + (DETAIL_COLUMNS if details else [])]
