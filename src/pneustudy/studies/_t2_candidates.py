"""Table 2 study: the candidate explanations (models, free parameters, bounds) and their predictors; private.

Re-exported by :mod:`pneustudy.studies.table2`; the mechanisms' physics is
:mod:`pneustudy.mechanisms`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
import pandas as pd

from .. import linear, mechanisms, paperdata
from ..calibrate import AMPLITUDE_PRINTED, NONLINEAR, Extra, ModelSpec, row_excitation  # noqa: F401 (re-exported)
from ..params import ParameterSet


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
    ex = paperdata.experiments()
    return float(ex.groupby("freq_hz")["source_peak_velocity_m_s"].first().mean())


def op_groups(pset: ParameterSet, rows: pd.DataFrame):
    """Yield ``(p, idx, w)`` per operating point of ``rows``: the set there, row indices, rad/s.

    Parameters
    ----------
    pset : ParameterSet
    rows : pandas.DataFrame
        Columns ``freq_hz``, ``mass_kg``, ``pressure_bar``.
    """
    f = rows["freq_hz"].to_numpy(float)
    groups: dict[tuple[float, float], list[int]] = {}
    for i, k in enumerate(zip(rows["mass_kg"].astype(float), rows["pressure_bar"].astype(float))):
        groups.setdefault(k, []).append(i)
    for (m, pb), idx in groups.items():
        yield pset.operating_point(mass_kg=m, pressure_bar=pb), np.asarray(idx), 2.0 * math.pi * f[idx]


def predict_linear(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """The linear rig's steady-state T of each row (:func:`pneustudy.linear.transmissibility`).

    Parameters
    ----------
    pset : ParameterSet
    ex : mapping
        Extra parameters (unused).
    rows : pandas.DataFrame
        Columns ``freq_hz``, ``mass_kg``, ``pressure_bar``.

    Returns
    -------
    numpy.ndarray
        T (ratio) per row.
    """
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        T[idx] = linear.transmissibility(p, w / (2.0 * math.pi))
    return T


def _predict_mass(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Moving mass ``platform_mass + c * payload`` (the payload's coupling fraction ``c``)."""
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        T[idx] = mechanisms.coupled_mass_transmissibility(p, w / (2.0 * math.pi), ex["mass_coupling"])
    return T


def _predict_parallel(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """``k_eff`` (which includes ``rig.support_stiffness``) plus a parallel dashpot ``j w c_par``."""
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        T[idx] = mechanisms.parallel_path_transmissibility(p, w / (2.0 * math.pi), ex["c_par"])
    return T


def _predict_floor(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """``sqrt(T^2 + (T_fl40 (f/40)^-beta)^2)``: an additive floor uncorrelated with the motion."""
    T = predict_linear(pset, ex, rows)
    return mechanisms.measurement_floor(T, rows["freq_hz"].to_numpy(float), ex["floor_t40"], ex["floor_beta"])


def _friction_T(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame, vmax: float | None
                ) -> np.ndarray:
    """:func:`pneustudy.mechanisms.relative_friction_transmissibility` per operating point, the
    source ``Y = min(5 mm, vmax / w)`` (5 mm at every row when ``vmax`` is None)."""
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        Y = np.full_like(w, AMPLITUDE_PRINTED) if vmax is None else np.minimum(AMPLITUDE_PRINTED, vmax / w)
        T[idx] = mechanisms.relative_friction_transmissibility(p, w / (2.0 * math.pi), ex["friction_rel"], Y)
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
    min_starts : int
        Fewest starts of its fit and of every refit (LOO, LOFO) in the selection; 0 keeps the
        selection's setting. A cheap candidate whose least squares has several local optima
        is given more starts.
    """

    key: str
    title: str
    model: ModelSpec
    free: tuple[str, ...]
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    start: Mapping[str, float] = field(default_factory=dict)
    base: str = "baseline"
    slow: bool = False
    min_starts: int = 0


def _candidates() -> dict[str, Candidate]:
    B = dict(BASE_BOUNDS)
    two_mass = ModelSpec("two_mass", predict_linear, {},
                         "payload on a compliant mount on the platform (rig.mount_*); sensor on the platform")
    mount_free = BASE_FREE + ("rig.platform_mass", "rig.mount_stiffness", "rig.mount_damping_ratio")
    mount_start = {"rig.mount_stiffness": 1e6, "rig.mount_damping_ratio": 0.05}
    return {
        "paper": Candidate(
            "paper", "(a) paper's model, free alpha, b, thickness",
            ModelSpec("paper", predict_linear, {}, "linearised paper model"), BASE_FREE, B),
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
            ModelSpec("two_mass_phys", predict_linear, {}, two_mass.description), mount_free,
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
            "h0_slack", "(g) two_mass_phys set + rubber slack below h0 near L2, bearing friction (nonlinear)",
            ModelSpec("h0_slack", NONLINEAR.predict, {}, NONLINEAR.description),
            ("rubber.h0", "rig.friction"), {"rubber.h0": (0.040, 0.056), "rig.friction": (0.0, 0.1)},
            {"rubber.h0": 0.052}, base="two_mass_phys", slow=True),
    }


#: The candidate explanations, by key.
CANDIDATES: dict[str, Candidate] = _candidates()


def candidate(key: str | Candidate) -> Candidate:
    """The candidate of that key (a Candidate is returned as is).

    Parameters
    ----------
    key : str or Candidate
        Key of :data:`CANDIDATES`.

    Returns
    -------
    Candidate
    """
    if isinstance(key, Candidate):
        return key
    if key not in CANDIDATES:
        raise ValueError(f"candidate: {key!r} is unknown; allowed: {', '.join(CANDIDATES)}")
    return CANDIDATES[key]
