"""Reconciling Table 2: its inconsistencies, candidate explanations, and the regenerated table.

Table 2 of the paper lists 11 transmission rates (simulated and experimental). This module

* quantifies the three inconsistencies of Table 2 with a spring-mass isolator
  (:func:`mass_ratio_check`, :func:`alpha_needed`, :func:`low_frequency_bound`);
* defines candidate models (:data:`CANDIDATES`, each a :class:`pneustudy.calibrate.ModelSpec`
  plus the free parameters it fits) and fits and compares them (:func:`compare`);
* regenerates Table 2 for any parameter set (:func:`table2_frame`) and draws the parity plot
  (:func:`parity_plot`).

Candidates (all keep Table 1 geometry and the gas model; all fit the rubber's ``alpha``,
``b`` and wall thickness):

``paper``
    The paper's model linearised (:mod:`pneustudy.linear`), free ``alpha``, ``b``, thickness.
``mass``
    The payload is not the moving mass: ``m_moving = platform_mass + c * payload`` with the
    platform mass and the coupling fraction ``c`` free.
``parallel``
    A parallel flanking path between bogie and platform: support-spring stiffness
    ``rig.support_stiffness`` and a viscous dashpot ``c_par`` (N s/m) added to ``k_eff``.
``two_mass`` / ``two_mass_phys``
    The payload sits on a compliant mount (stiffness ``k_c = rig.mount_stiffness``, damping
    ratio ``zeta_c = rig.mount_damping_ratio``) on a platform of mass ``platform_mass``; the
    sensor is on the platform. Below the mount resonance the payload moves with the platform,
    above it the platform alone moves, which makes T at 40-100 Hz nearly independent of the
    payload. The model is :mod:`pneustudy.linear` itself (the mount is a field of
    :class:`~pneustudy.params.Rig`, so the nonlinear simulator runs the same model).
    ``two_mass`` fits inside the physical bounds, ``two_mass_phys`` inside the plausible
    ranges (:data:`PLAUSIBLE`).
``floor``
    A measurement floor (sensor noise or cross-talk, uncorrelated with the platform motion):
    ``T_meas = sqrt(T^2 + T_fl(f)^2)``, ``T_fl = T_fl40 (f / 40 Hz)^(-beta)``.
``friction``
    Coulomb friction of the two linear bearings acting on the *relative* velocity (the guide
    rods move with the bogie), ``F = 2 mu m0 g``, by its describing function
    (equivalent viscous damping ``4 F / (pi w Z)`` at relative amplitude ``Z``, solved by
    fixed-point iteration), with the source amplitude read as a velocity-limited exciter:
    ``Y(f) = min(5 mm, V_max / w)``, ``V_max`` = the mean of the quoted 40/100 Hz source
    maxima (1.462, 1.475 m/s).
``friction_5mm``
    The same with the printed 5 mm amplitude at every frequency (the other amplitude reading).
``h0_slack``
    An amplitude-dependent nonlinearity on top of the adopted set: the rubber's activation
    length ``h0`` near ``L2`` makes the connector go slack (no elastic force, Eq 21 as read in
    :mod:`pneustudy.rig`) on large compression strokes, which softens the spring on the
    large-stroke rows only. Fitted with the nonlinear simulator (:data:`NONLINEAR`), free
    ``rubber.h0`` and the bearing friction ``rig.friction``; slow (minutes), so
    :func:`compare` leaves it out unless asked for.

New model ingredients (coupling fraction, floor, parallel dashpot, relative friction) live
here, not in :mod:`pneustudy.linear`, whose ``T`` is mass, stiffness and the payload mount
only.

The nonlinear Table 2 (:data:`NONLINEAR`, ``table2_frame(..., model="nonlinear")``) drives
each row as the experiments chapter does: the measured source peak velocity at 40 and
100 Hz (1.462 and 1.475 m/s, ``data/paper/experiments.csv``), the printed 5 mm amplitude at
3, 7 and 10 Hz, where the paper quotes no source velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .. import calibrate, units
from ..calibrate import Extra, ModelSpec
from ..params import ParameterSet

__all__ = [
    "Candidate",
    "CANDIDATES",
    "NONLINEAR",
    "PLAUSIBLE",
    "TABLE2_COLUMNS",
    "mass_ratio_check",
    "alpha_needed",
    "low_frequency_bound",
    "fit_candidate",
    "compare",
    "h0_profile",
    "plausibility",
    "table2_frame",
    "parity_plot",
    "source_vmax",
]

#: Columns of the regenerated Table 2.
TABLE2_COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "paper_sim_pct", "paper_exp_pct", "model_pct",
                  "err_vs_sim_pct", "err_vs_exp_pct"]

#: Printed displacement amplitude of the exciter (Section 5.1), m.
AMPLITUDE_PRINTED = 5e-3

#: The rubber parameters every candidate fits.
BASE_FREE = ("rubber.alpha", "rubber.b", "rubber.thickness")

#: Bounds of the fits narrower than :data:`pneustudy.calibrate.PHYSICAL_BOUNDS` (SI): a rubber
#: wall between 0.5 and 10 mm (with the assumed E = 2 MPa).
BASE_BOUNDS = {"rubber.thickness": (0.5e-3, 10e-3)}

#: Plausible ranges (SI) of fitted values, with the reason; outside means implausible.
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    "rubber.alpha": (0.0, 1.0, "a fractional Kelvin-Voigt solid is thermodynamically admissible "
                     "for 0 < a <= 1 (Bagley and Torvik), a > 1 gives a storage stiffness falling with frequency"),
    "rubber.b": (0.0, 1e4, "fractional damping of a small rubber cone, b <= 1e4 N s^a/m"),
    "rubber.thickness": (0.5e-3, 10e-3, "rubber wall of a 80 mm connector, 0.5-10 mm"),
    "rig.platform_mass": (0.0, 20.0, "a bench isolation platform with bearings weighs well under 20 kg"),
    "mass_coupling": (0.8, 1.0, "payload plates bolted to the platform move with it (c near 1)"),
    "rig.support_stiffness": (0.0, 2e4, "four soft support springs, below ~20 kN/m in total"),
    "rig.mount_stiffness": (1e5, 1e9, "payload plates on a mount sagging at most 5 mm under 50 kg"),
    "rig.mount_damping_ratio": (0.02, 0.5, "a rubber-padded mount: damping ratio 2-50 %"),
    "rubber.h0": (0.0, 0.056, "an activation length inside the cavity, 0 <= h0 <= L2"),
    "rig.friction": (0.0, 0.1, "linear ball bearing friction coefficient 0.002-0.1"),
    "c_par": (0.0, 500.0, "no viscous element is described; a parasitic dashpot below 500 N s/m"),
    "floor_t40": (0.0, 0.25, "accelerometer floor or cross-talk; 25 % is the largest credible"),
    "floor_beta": (0.0, 2.0, "floor falling no faster than 1/f^2 (acceleration-type)"),
    "friction_rel": (0.0, 0.1, "linear ball bearing friction coefficient 0.002-0.1"),
}


def source_vmax() -> float:
    """Velocity limit of the exciter (m/s): mean of the quoted 40 and 100 Hz source maxima.

    Returns
    -------
    float
        From :func:`pneustudy.paperdata.experiments` (1.462 and 1.475 m/s).
    """
    from .. import paperdata

    ex = paperdata.experiments()
    return float(ex.groupby("freq_hz")["source_peak_velocity_m_s"].first().mean())


# --------------------------------------------------------------------------------------------
# model ingredients
# --------------------------------------------------------------------------------------------

def _op_groups(pset: ParameterSet, rows: pd.DataFrame):
    """Yield ``(p, idx, w)`` per operating point: the set at that payload/pressure, row indices,
    angular frequencies."""
    f = rows["freq_hz"].to_numpy(float)
    keys = list(zip(rows["mass_kg"].astype(float), rows["pressure_bar"].astype(float)))
    groups: dict[tuple[float, float], list[int]] = {}
    for i, k in enumerate(keys):
        groups.setdefault(k, []).append(i)
    for (m, pb), idx in groups.items():
        p = pset.operating_point(mass_kg=m, pressure_bar=pb)
        yield p, np.asarray(idx), 2.0 * math.pi * f[idx]


def _T_from(K: np.ndarray, m: float, w: np.ndarray) -> np.ndarray:
    return np.abs(K / (K - m * w**2))


def _predict_paper(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    from .. import linear

    T = np.empty(len(rows))
    for p, idx, w in _op_groups(pset, rows):
        T[idx] = linear.transmissibility(p, w / (2.0 * math.pi))
    return T


def _predict_mass(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Moving mass ``platform_mass + c * payload`` (the payload's coupling fraction ``c``)."""
    from .. import linear

    T = np.empty(len(rows))
    c = ex["mass_coupling"]
    for p, idx, w in _op_groups(pset, rows):
        K = linear.k_eff(p, w)
        T[idx] = _T_from(K, p.rig.platform_mass + c * p.rig.payload, w)
    return T


def _row_excitation(p: ParameterSet, freq_hz: float) -> ParameterSet:
    """The row's bogie drive: the measured source peak velocity at 40/100 Hz, else 5 mm."""
    vmax = _measured_vmax()
    key = float(freq_hz)
    if key in vmax:
        return p.with_values({"excitation.amplitude": 0.0, "excitation.peak_velocity": vmax[key]},
                             source="paper", note="measured source peak velocity (Section 5.2)")
    return p.with_values({"excitation.amplitude": AMPLITUDE_PRINTED, "excitation.peak_velocity": 0.0},
                         source="paper", note="printed 5 mm amplitude (Section 5.1)")


_VMAX_BY_F: dict[float, float] = {}


def _measured_vmax() -> dict[float, float]:
    if not _VMAX_BY_F:
        from .. import paperdata

        ex = paperdata.experiments()
        _VMAX_BY_F.update({float(f): float(v) for f, v in
                           ex.groupby("freq_hz")["source_peak_velocity_m_s"].first().items()})
    return _VMAX_BY_F


def _predict_nonlinear(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Eq 28 from the nonlinear simulator, each row driven as :func:`_row_excitation` says."""
    from .. import simulate

    T = np.empty(len(rows))
    for i, r in enumerate(rows.itertuples(index=False)):
        p = _row_excitation(pset.operating_point(mass_kg=float(r.mass_kg), pressure_bar=float(r.pressure_bar)),
                            float(r.freq_hz))
        T[i] = simulate.simulate(p, float(r.freq_hz), timeseries=False).summary["T_pct"] / 100.0
    return T


#: The nonlinear rig (Eq 18-25, with the payload mount if the set has one) on the Table 2
#: rows: measured source velocity at 40/100 Hz, 5 mm at 3/7/10 Hz (module doc).
NONLINEAR = ModelSpec("nonlinear", _predict_nonlinear, {},
                      "nonlinear rig simulated in time (Eq 18-25, 28); 40/100 Hz rows driven by the measured "
                      "source peak velocity, 3/7/10 Hz rows by the printed 5 mm")


def _predict_parallel(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """``k_eff`` (which includes ``rig.support_stiffness``) plus a parallel dashpot ``j w c_par``."""
    from .. import linear

    T = np.empty(len(rows))
    for p, idx, w in _op_groups(pset, rows):
        K = linear.k_eff(p, w) + 1j * w * ex["c_par"]
        T[idx] = _T_from(K, p.rig.moving_mass, w)
    return T


def _predict_floor(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """``sqrt(T^2 + (T_fl40 (f/40)^-beta)^2)``: an additive floor uncorrelated with the motion."""
    T = _predict_paper(pset, ex, rows)
    f = rows["freq_hz"].to_numpy(float)
    floor = ex["floor_t40"] * (f / 40.0) ** (-ex["floor_beta"])
    return np.sqrt(T**2 + floor**2)


def _friction_T(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame, vmax: float | None
                ) -> np.ndarray:
    """Describing-function transmissibility with Coulomb friction on the relative velocity.

    ``m X0'' = -K (X0 - Xi) - F sign(X0' - Xi')``, ``F = 2 mu m g``; friction replaced by the
    equivalent dashpot ``c_eq = 4 F / (pi w Z)`` at the relative amplitude ``Z``:
    ``Z = m w^2 Y / |K + j w c_eq - m w^2|``, iterated to a fixed point (damped, 200 steps).
    """
    from .. import linear

    mu = ex["friction_rel"]
    T = np.empty(len(rows))
    for p, idx, w in _op_groups(pset, rows):
        m = p.rig.moving_mass
        K = linear.k_eff(p, w)
        Y = np.full_like(w, AMPLITUDE_PRINTED) if vmax is None else np.minimum(AMPLITUDE_PRINTED, vmax / w)
        F = 2.0 * mu * p.rig.payload * units.G
        Z = m * w**2 * Y / np.abs(K - m * w**2)
        for _ in range(200):
            ceq = 4.0 * F / (math.pi * w * np.maximum(Z, 1e-12))
            Kt = K + 1j * w * ceq
            Zn = m * w**2 * Y / np.abs(Kt - m * w**2)
            if np.allclose(Zn, Z, rtol=1e-10, atol=0):
                Z = Zn
                break
            Z = 0.5 * (Z + Zn)
        Kt = K + 1j * w * 4.0 * F / (math.pi * w * np.maximum(Z, 1e-12))
        T[idx] = _T_from(Kt, m, w)
    return T


_VMAX_CACHE: dict[str, float] = {}


def _predict_friction(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    if "v" not in _VMAX_CACHE:
        _VMAX_CACHE["v"] = source_vmax()
    return _friction_T(pset, ex, rows, _VMAX_CACHE["v"])


def _predict_friction_5mm(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    return _friction_T(pset, ex, rows, None)


@dataclass(frozen=True)
class Candidate:
    """A candidate explanation of Table 2: a model and the parameters it fits.

    Parameters
    ----------
    key : str
        Short name (``'paper'``, ``'mass'`` ...).
    title : str
        One-line description for tables.
    model : ModelSpec
        The transmissibility model (see :mod:`pneustudy.calibrate`).
    free : tuple of str
        Free parameters (ParameterSet keys and model extras).
    bounds : mapping
        Bounds narrower than the physical defaults, ``{key: (lo, hi)}`` (SI).
    start : mapping
        Values ``{key: SI value}`` set on the base set before the fit (its start 0).
    base : str
        Name of the base set whose other values are kept (``'baseline'`` or ``'adopted'``).
    slow : bool
        The model is the nonlinear simulator: :func:`compare` skips it unless named.
    """

    key: str
    title: str
    model: ModelSpec
    free: tuple[str, ...]
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    start: Mapping[str, float] = field(default_factory=dict)
    base: str = "baseline"
    slow: bool = False


def _candidates() -> dict[str, Candidate]:
    B = dict(BASE_BOUNDS)
    two_mass = ModelSpec("two_mass", _predict_paper, {},
                         "payload on a compliant mount on the platform (rig.mount_*); sensor on the platform")
    mount_free = BASE_FREE + ("rig.platform_mass", "rig.mount_stiffness", "rig.mount_damping_ratio")
    mount_start = {"rig.mount_stiffness": 1e6, "rig.mount_damping_ratio": 0.05}
    return {
        "paper": Candidate(
            "paper", "(a) paper's model, free alpha, b, thickness",
            ModelSpec("paper", _predict_paper, {}, "linearised paper model"), BASE_FREE, B),
        "mass": Candidate(
            "mass", "(b) moving mass = platform + c x payload",
            ModelSpec("mass", _predict_mass, {
                "mass_coupling": Extra(1.0, 0.0, 1.0, "-", False, "fraction of the payload moving with the platform"),
            }, "moving mass platform_mass + mass_coupling * payload"),
            BASE_FREE + ("rig.platform_mass", "mass_coupling"), B),
        "two_mass": Candidate(
            "two_mass", "(b') payload on a compliant mount, platform mass",
            two_mass, mount_free, {**B, "rig.platform_mass": (0.0, 100.0)}, mount_start),
        "two_mass_phys": Candidate(
            "two_mass_phys", "(b') payload on a compliant mount, plausible bounds",
            ModelSpec("two_mass_phys", _predict_paper, {}, two_mass.description), mount_free,
            {**B, "rubber.alpha": (0.05, 1.0), "rig.platform_mass": (0.0, 20.0),
             "rig.mount_stiffness": (1e5, 1e8), "rig.mount_damping_ratio": (0.02, 0.5)}, mount_start),
        "parallel": Candidate(
            "parallel", "(c) parallel support spring + dashpot",
            ModelSpec("parallel", _predict_parallel, {
                "c_par": Extra(0.0, 0.0, 1e4, "N*s/m", False, "parallel viscous path bogie-platform"),
            }, "k_eff + k_support + j w c_par"),
            BASE_FREE + ("rig.support_stiffness", "c_par"), B),
        "floor": Candidate(
            "floor", "(d) measurement floor sqrt(T^2 + T_fl^2)",
            ModelSpec("floor", _predict_floor, {
                "floor_t40": Extra(0.0, 0.0, 1.0, "-", False, "floor at 40 Hz, as a ratio"),
                "floor_beta": Extra(0.5, 0.0, 3.0, "-", False, "floor ~ f^-beta"),
            }, "measured T = sqrt(T^2 + (T_fl40 (f/40 Hz)^-beta)^2)"),
            BASE_FREE + ("floor_t40", "floor_beta"), B),
        "friction": Candidate(
            "friction", "(e+f) relative Coulomb friction, velocity-limited source",
            ModelSpec("friction", _predict_friction, {
                "friction_rel": Extra(0.005, 0.0, 5.0, "-", False, "bearing friction coefficient on relative velocity"),
            }, "describing function of 2 mu m0 g sign(z'), Y = min(5 mm, Vmax/w)"),
            BASE_FREE + ("friction_rel",), B),
        "friction_5mm": Candidate(
            "friction_5mm", "(e) relative Coulomb friction, 5 mm source",
            ModelSpec("friction_5mm", _predict_friction_5mm, {
                "friction_rel": Extra(0.005, 0.0, 5.0, "-", False, "bearing friction coefficient on relative velocity"),
            }, "describing function of 2 mu m0 g sign(z'), Y = 5 mm"),
            BASE_FREE + ("friction_rel",), B),
        "h0_slack": Candidate(
            "h0_slack", "(g) adopted + rubber slack below h0 near L2, bearing friction (nonlinear)",
            ModelSpec("h0_slack", _predict_nonlinear, {}, NONLINEAR.description),
            ("rubber.h0", "rig.friction"), {"rubber.h0": (0.040, 0.056), "rig.friction": (0.0, 0.1)},
            {"rubber.h0": 0.052}, base="adopted", slow=True),
    }


#: The candidate explanations, by key.
CANDIDATES: dict[str, Candidate] = _candidates()


def _candidate(key: str | Candidate) -> Candidate:
    if isinstance(key, Candidate):
        return key
    if key not in CANDIDATES:
        raise ValueError(f"candidate: {key!r} is unknown; allowed: {', '.join(CANDIDATES)}")
    return CANDIDATES[key]


# --------------------------------------------------------------------------------------------
# the inconsistencies
# --------------------------------------------------------------------------------------------

def mass_ratio_check(pset: ParameterSet | str = "baseline") -> pd.DataFrame:
    """Inconsistency 1: T at 50 kg over T at 10 kg, paper vs a spring-mass isolator.

    Parameters
    ----------
    pset : ParameterSet or str
        Set whose linear model gives the spring-mass ratio (default ``'baseline'``).

    Returns
    -------
    pandas.DataFrame
        Per frequency (40, 100 Hz) and pressure (1.2, 2 bar): ``paper_sim_ratio``,
        ``paper_exp_ratio`` (T50/T10 in Table 2), ``model_ratio`` (linear model) and
        ``mass_law_ratio`` = 10/50 (``T ~ k/(m w^2)`` above resonance with k fixed).
    """
    from .. import paperdata

    t2 = paperdata.table2()
    hi = t2[t2["freq_hz"] >= 40]
    ps = calibrate._resolve_base(pset)
    out = []
    for (f, pb), g in hi.groupby(["freq_hz", "pressure_bar"]):
        r10 = g[g["mass_kg"] == 10].iloc[0]
        r50 = g[g["mass_kg"] == 50].iloc[0]
        rows = pd.DataFrame({"freq_hz": [f, f], "mass_kg": [10.0, 50.0], "pressure_bar": [pb, pb]})
        T = calibrate.predict_pct(ps, rows)
        out.append({"freq_hz": f, "pressure_bar": pb,
                    "paper_sim_ratio": r50.sim_pct / r10.sim_pct, "paper_exp_ratio": r50.exp_pct / r10.exp_pct,
                    "model_ratio": T[1] / T[0], "mass_law_ratio": 10.0 / 50.0})
    return pd.DataFrame(out)


def alpha_needed() -> pd.DataFrame:
    """Inconsistency 2: the fractional order that T(100 Hz)/T(40 Hz) demands.

    Far above resonance ``T ~ |k + b (j w)^a| / (m w^2)``: with the elastic term dominant
    ``T ~ w^-2`` (ratio ``(40/100)^2 = 0.16``), with the fractional term dominant
    ``T ~ w^(a-2)``, so ``a = 2 + ln(ratio) / ln(100/40)``.

    Returns
    -------
    pandas.DataFrame
        Per payload/pressure and column (sim, exp): ``ratio`` = T(100)/T(40) and ``alpha``.
    """
    from .. import paperdata

    t2 = paperdata.table2()
    out = []
    for (m, pb), g in t2[t2["freq_hz"] >= 40].groupby(["mass_kg", "pressure_bar"]):
        a40 = g[g["freq_hz"] == 40].iloc[0]
        a100 = g[g["freq_hz"] == 100].iloc[0]
        for col in ("sim", "exp"):
            ratio = a100[f"{col}_pct"] / a40[f"{col}_pct"]
            out.append({"mass_kg": m, "pressure_bar": pb, "column": col, "ratio": ratio,
                        "alpha": 2.0 + math.log(ratio) / math.log(100.0 / 40.0)})
    return pd.DataFrame(out)


def low_frequency_bound(column: str = "exp", seed: int = 0) -> pd.DataFrame:
    """Inconsistency 3: the best any single damped resonance does on the 3/7/10 Hz rows.

    For a mass ``m`` on a spring ``K(jw)`` the transmissibility ``|K/(K - m w^2)|`` depends on
    ``K/m`` only, so the payload value does not matter. Minimises the largest relative error
    over the three 10 kg / 1.2 bar rows for (i) a viscous spring ``k + j w c`` (undamped
    natural frequency ``f_n``, damping ratio ``zeta``) and (ii) a fractional Kelvin-Voigt
    spring ``k + b (j w)^a``, ``0 < a < 2``, by differential evolution (seeded) and a
    Nelder-Mead polish.

    Parameters
    ----------
    column : {'exp', 'sim'}
        Table 2 column.
    seed : int
        Seed of the global search.

    Returns
    -------
    pandas.DataFrame
        One row per spring law: fitted parameters, the three model T (%), their errors (%) and
        ``max_abs_err_pct`` (the bound: no member of that family does better).
    """
    from scipy.optimize import differential_evolution, minimize

    from .. import paperdata

    if column not in ("exp", "sim"):
        raise ValueError(f"column: {column!r} is not allowed; allowed: 'exp', 'sim'")
    t2 = paperdata.table2()
    low = t2[t2["freq_hz"] < 40].sort_values("freq_hz")
    f = low["freq_hz"].to_numpy(float)
    Tt = low[f"{column}_pct"].to_numpy(float) / 100.0
    w = 2 * math.pi * f

    def T_visc(th):
        fn, zeta = th
        r = f / fn
        return np.sqrt((1 + (2 * zeta * r) ** 2) / ((1 - r**2) ** 2 + (2 * zeta * r) ** 2))

    def T_frac(th):
        lk, lb, a = th  # per unit mass: k/m, b/m
        K = 10**lk + 10**lb * (1j * w) ** a
        return np.abs(K / (K - w**2))

    out = []
    for name, fun, box in [("viscous k + j w c", T_visc, [(0.5, 20.0), (0.0, 3.0)]),
                           ("fractional k + b (j w)^a", T_frac, [(0.0, 5.0), (-3.0, 5.0), (0.01, 1.99)])]:
        def obj(th, fun=fun, box=box):
            if any(not (lo <= v <= hi) for v, (lo, hi) in zip(th, box)):
                return 1e9
            with np.errstate(all="ignore"):
                e = np.max(np.abs(fun(th) / Tt - 1.0))
            return float(e) if np.isfinite(e) else 1e9
        de = differential_evolution(obj, box, seed=seed, tol=1e-8, maxiter=600, popsize=15, polish=False)
        nm = minimize(obj, de.x, method="Nelder-Mead", options=dict(xatol=1e-10, fatol=1e-12, maxiter=20000))
        th = nm.x if nm.fun <= de.fun else de.x
        T = fun(th)
        row: dict[str, Any] = {"spring": name}
        if fun is T_visc:
            row.update({"f_n_hz": th[0], "zeta": th[1], "alpha": np.nan})
        else:
            row.update({"f_n_hz": math.sqrt(10 ** th[0]) / (2 * math.pi), "zeta": np.nan, "alpha": th[2]})
        for fi, ti, ei in zip(f, 100 * T, 100 * (T / Tt - 1)):
            row[f"T_{fi:g}Hz_pct"] = ti
            row[f"err_{fi:g}Hz_pct"] = ei
        row["max_abs_err_pct"] = float(100 * np.max(np.abs(T / Tt - 1)))
        out.append(row)
    return pd.DataFrame(out)


# --------------------------------------------------------------------------------------------
# candidates: fit and compare
# --------------------------------------------------------------------------------------------

def fit_candidate(key: str | Candidate, target: str | pd.DataFrame = "exp", *, starts: int = 6, seed: int = 0,
                  base: ParameterSet | str | None = None, bootstrap: int = 0,
                  max_nfev: int = 2000) -> calibrate.FitResult:
    """Fit one candidate model to a Table 2 column with :func:`pneustudy.calibrate.fit`.

    Parameters
    ----------
    key : str or Candidate
        Key of :data:`CANDIDATES` or a Candidate.
    target : {'exp', 'sim'} or pandas.DataFrame
        Fit target (see :func:`pneustudy.calibrate.target_rows`).
    starts, seed : int
        Number of starts and their seed.
    base : ParameterSet or str, optional
        Base set (default the candidate's ``Candidate.base``); the candidate's
        ``Candidate.start`` values are set on it first.
    bootstrap : int
        Bootstrap resamples over rows (0: none).
    max_nfev : int
        Function evaluations per start (a nonlinear candidate costs about 0.6 s each).

    Returns
    -------
    pneustudy.calibrate.FitResult
    """
    c = _candidate(key)
    b = calibrate._resolve_base(c.base if base is None else base)
    if c.start:
        b = b.with_values(dict(c.start), note=f"start of the {c.key} fit")
    return calibrate.fit(target, list(c.free), c.bounds, c.model, starts=starts, seed=seed, base=b,
                         bootstrap=bootstrap, max_nfev=max_nfev,
                         note=f"fitted to Table 2 ({c.key} candidate, log-ratio least squares)")


def plausibility(result: calibrate.FitResult) -> tuple[bool, list[str]]:
    """Check fitted values against :data:`PLAUSIBLE`.

    Parameters
    ----------
    result : pneustudy.calibrate.FitResult

    Returns
    -------
    (bool, list of str)
        Whether every fitted value is plausible, and one line per value that is not.
    """
    bad = []
    for key, v in result.values.items():
        if key in PLAUSIBLE:
            lo, hi, why = PLAUSIBLE[key]
            if not (lo <= v <= hi):
                bad.append(f"{key} = {v:.4g} outside [{lo:g}, {hi:g}]: {why}")
    return (not bad), bad


def compare(keys: Sequence[str] | None = None, target: str = "exp", *, starts: int = 6, seed: int = 0,
            max_nfev: int = 2000) -> tuple[pd.DataFrame, dict[str, calibrate.FitResult]]:
    """Fit several candidates to one column and tabulate residuals, AIC/BIC and plausibility.

    Parameters
    ----------
    keys : sequence of str, optional
        Candidate keys (default all of :data:`CANDIDATES` except the slow, nonlinear ones).
    target : {'exp', 'sim'}
        Table 2 column fitted.
    starts, seed : int
        Starts per fit and their seed.
    max_nfev : int
        Function evaluations per start.

    Returns
    -------
    (pandas.DataFrame, dict)
        The comparison (one row per candidate: ``k``, ``rss``, ``aic``, ``aicc``, ``bic``,
        ``max_abs_err_pct``, ``within_20``, ``within_10_sim`` (rows within 10 % of the
        simulated column), ``plausible``, ``why_not``, fitted values) sorted by AIC, and the
        fits by key.
    """
    from .. import paperdata

    keys = [k for k, c in CANDIDATES.items() if not c.slow] if keys is None else list(keys)
    sim = paperdata.table2()["sim_pct"].to_numpy(float)
    fits: dict[str, calibrate.FitResult] = {}
    rows = []
    for k in keys:
        c = _candidate(k)
        r = fit_candidate(c, target, starts=starts, seed=seed, max_nfev=max_nfev)
        fits[c.key] = r
        ok, why = plausibility(r)
        s = r.summary()
        within_sim = int(np.sum(np.abs(r.rows["model_pct"].to_numpy() / sim - 1) <= 0.10 + 1e-12))
        rows.append({"candidate": c.key, "title": c.title, "k": s["k"], "rss": s["rss"], "aic": s["aic"],
                     "aicc": s["aicc"], "bic": s["bic"], "max_abs_err_pct": s["max_abs_err_pct"],
                     "within_20": s["within_20"], "within_10_sim": within_sim, "plausible": ok,
                     "why_not": "; ".join(why),
                     "values": ", ".join(f"{kk}={vv:.4g}" for kk, vv in r.values.items())})
    df = pd.DataFrame(rows).sort_values("aic", kind="stable").reset_index(drop=True)
    return df, fits


# --------------------------------------------------------------------------------------------
# regenerated Table 2
# --------------------------------------------------------------------------------------------

def _model_of(name: str) -> tuple[ModelSpec | str, dict[str, float]]:
    """Model and extras recorded in a saved set's ``[meta]`` (plain linear when none)."""
    meta = calibrate.read_meta(name)
    mname = meta.get("model", "linear")
    extras = {k[len("extra_"):]: float(v) for k, v in meta.items() if k.startswith("extra_")}
    if mname in CANDIDATES:
        return CANDIDATES[mname].model, extras
    if mname == "nonlinear":
        return NONLINEAR, extras
    if mname == "linear":
        return mname, extras
    raise ValueError(f"set {name!r}: [meta] model {mname!r} is unknown; allowed: linear, nonlinear, "
                     + ", ".join(CANDIDATES))


def table2_frame(pset_or_name: ParameterSet | str = "adopted", model: str | ModelSpec | None = None,
                 extras: Mapping[str, float] | None = None) -> pd.DataFrame:
    """Table 2 regenerated: the paper's two columns beside the model, with relative errors.

    Parameters
    ----------
    pset_or_name : ParameterSet or str
        A parameter set, or the name of one in ``data/params`` (default ``'adopted'``). A saved
        set brings its model and extra parameters from its ``[meta]`` (see
        :func:`pneustudy.calibrate.save`); a ParameterSet uses the linear model.
    model : str or ModelSpec, optional
        Override the model: ``'linear'`` (:mod:`pneustudy.linear`, which includes the payload
        mount of a set that has one), ``'nonlinear'`` (:data:`NONLINEAR`: the time-domain rig,
        40/100 Hz rows at the measured source velocity, 3/7/10 Hz at 5 mm; about 1 s), a
        candidate key or a ModelSpec.
    extras : mapping, optional
        Override the model's extra parameters.

    Returns
    -------
    pandas.DataFrame
        :data:`TABLE2_COLUMNS`, the 11 rows in the paper's order; ``paper_*`` columns are
        :func:`pneustudy.paperdata.table2` exactly; ``err = (model - paper)/paper`` in %.
    """
    from .. import paperdata

    ex: dict[str, float] = {}
    if isinstance(pset_or_name, str):
        pset = calibrate._resolve_base(pset_or_name)
        mdl, ex = _model_of(pset_or_name)
    elif isinstance(pset_or_name, ParameterSet):
        pset, mdl = pset_or_name, "linear"
    else:
        raise ValueError(f"pset_or_name: expected a ParameterSet or a set name, got {type(pset_or_name).__name__}")
    if model is not None:
        mdl = CANDIDATES[model].model if isinstance(model, str) and model in CANDIDATES else model
        if isinstance(mdl, str) and mdl == "nonlinear":
            mdl = NONLINEAR
        if not isinstance(mdl, ModelSpec) or mdl.extras.keys() != dict(ex).keys():
            ex = {k: v for k, v in ex.items() if isinstance(mdl, ModelSpec) and k in mdl.extras}
    ex.update(extras or {})
    t2 = paperdata.table2()
    rows = t2[["freq_hz", "mass_kg", "pressure_bar"]]
    T = calibrate.predict_pct(pset, rows, mdl, ex)
    out = pd.DataFrame({
        "freq_hz": t2["freq_hz"], "mass_kg": t2["mass_kg"], "pressure_bar": t2["pressure_bar"],
        "paper_sim_pct": t2["sim_pct"], "paper_exp_pct": t2["exp_pct"], "model_pct": T,
    })
    out["err_vs_sim_pct"] = 100.0 * (out["model_pct"] - out["paper_sim_pct"]) / out["paper_sim_pct"]
    out["err_vs_exp_pct"] = 100.0 * (out["model_pct"] - out["paper_exp_pct"]) / out["paper_exp_pct"]
    return out[TABLE2_COLUMNS].reset_index(drop=True)


def parity_plot(frame: pd.DataFrame, ax: Any = None, *, band_pct: float = 20.0, title: str | None = None) -> Any:
    """Parity plot of a regenerated Table 2: model T against the paper's T, log-log.

    Parameters
    ----------
    frame : pandas.DataFrame
        Output of :func:`table2_frame`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (default a new figure).
    band_pct : float
        Half-width of the shaded band around parity, in per cent.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    missing = [c for c in ("paper_sim_pct", "paper_exp_pct", "model_pct") if c not in frame.columns]
    if missing:
        raise ValueError(f"frame: lacks column {missing[0]!r}; pass the output of table2_frame")
    band = check = float(band_pct)
    if not 0 < check < 100:
        raise ValueError(f"band_pct: {band_pct!r} is out of range; allowed (0, 100)")
    if ax is None:
        _, ax = plt.subplots(figsize=(5.0, 4.6))
    lo, hi = 8.0, 400.0
    x = np.geomspace(lo, hi, 50)
    ax.fill_between(x, x * (1 - band / 100), x * (1 + band / 100), color="0.9", label=f"within {band:g} %")
    ax.plot(x, x, color="0.4", lw=1)
    ax.scatter(frame["paper_exp_pct"], frame["model_pct"], marker="o", color="C0", label="vs experiment", zorder=3)
    ax.scatter(frame["paper_sim_pct"], frame["model_pct"], marker="x", color="C3", label="vs paper simulation",
               zorder=3)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel("paper T (%)")
    ax.set_ylabel("model T (%)")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    return ax


def h0_profile(h0_m: Sequence[float], pset: ParameterSet | str = "adopted") -> pd.DataFrame:
    """The nonlinear Table 2 rows for several activation lengths ``h0`` of the rubber.

    Shows how the slack connector (Eq 21 as read) acts on each row: the rows with the largest
    relative stroke ``|z|`` go slack first.

    Parameters
    ----------
    h0_m : sequence of float
        Activation lengths (m), each in [0, L2].
    pset : ParameterSet or str
        Base set (default ``'adopted'``); rows driven as :data:`NONLINEAR`.

    Returns
    -------
    pandas.DataFrame
        One row per ``h0`` and Table 2 row: ``h0_mm, freq_hz, mass_kg, pressure_bar,
        paper_exp_pct, model_pct, err_vs_exp_pct, stroke_mm`` (largest ``|z|`` of the run).
    """
    from .. import paperdata, simulate

    base = calibrate._resolve_base(pset)
    t2 = paperdata.table2()
    out = []
    for h0 in h0_m:
        p0 = base.with_values({"rubber.h0": float(h0)}, note="h0 profile")
        for r in t2.itertuples(index=False):
            p = _row_excitation(p0.operating_point(mass_kg=float(r.mass_kg), pressure_bar=float(r.pressure_bar)),
                                float(r.freq_hz))
            s = simulate.simulate(p, float(r.freq_hz), timeseries=False).summary
            out.append({"h0_mm": 1e3 * float(h0), "freq_hz": r.freq_hz, "mass_kg": r.mass_kg,
                        "pressure_bar": r.pressure_bar, "paper_exp_pct": r.exp_pct, "model_pct": s["T_pct"],
                        "err_vs_exp_pct": 100.0 * (s["T_pct"] / r.exp_pct - 1.0), "stroke_mm": s["stroke_mm"]})
    return pd.DataFrame(out)


#: Candidate the study adopts (see the chapter "Reconciling Table 2").
ADOPTED = "two_mass_phys"


def adopt(name: str = "adopted", *, starts: int = 8, seed: int = 0) -> calibrate.FitResult:
    """Fit the adopted candidate (:data:`ADOPTED`) to the experimental column and save it.

    Parameters
    ----------
    name : str
        Set name written to ``data/params/NAME.toml`` (default ``'adopted'``).
    starts, seed : int
        Starts of the fit and their seed.

    Returns
    -------
    pneustudy.calibrate.FitResult
        The fit that was saved.
    """
    res = fit_candidate(ADOPTED, "exp", starts=starts, seed=seed)
    calibrate.save(res, name, description=(
        "adopted for Table 2: payload on a compliant mount (rig.mount_*) on a light platform (two-mass), "
        "rubber fractional Kelvin-Voigt, fitted within plausible bounds to the 11 experimental rows "
        "(linear model, log-ratio least squares); see the chapter 'Reconciling Table 2'"))
    return res
