"""Calibration of the parameters the paper does not give, against Table 2 or any subset of it.

:func:`fit` adjusts a chosen list of free parameters -- fields of a
:class:`~pneustudy.params.ParameterSet` such as ``"rubber.alpha"``, or the extra parameters of
a candidate model (:class:`ModelSpec`) -- so that the model's transmissibility (Eq 28) matches
a target: the experimental or the simulated column of Table 2, or a DataFrame of rows.

Loss
----
Least squares on the **log ratio** ``r_i = ln(T_model,i / T_target,i)``: Table 2 spans
11 % to 277 %, and the log ratio weighs every row by its *relative* error, symmetrically
for over- and under-prediction (``r = 0.182`` is +20 %, ``r = -0.223`` is -20 %). The cost is
``0.5 sum r_i^2``; with ``RSS = sum r_i^2``, ``n`` rows and ``k`` free parameters,
``AIC = n ln(RSS/n) + 2k``, ``AICc = AIC + 2k(k+1)/(n-k-1)`` and ``BIC = n ln(RSS/n) + k ln n``
(Gaussian errors of unknown variance in the log ratio).

Optimiser
---------
:func:`scipy.optimize.least_squares` (trust-region reflective) inside box bounds, in internal
coordinates: ``log10`` of the parameters that span decades (``b``, thickness, stiffnesses),
the plain value otherwise. Start 0 is the base set's value (clipped into the bounds); starts
1..N-1 are uniform in the internal box from ``numpy.random.default_rng(seed)``, so a fit is
deterministic. The best start wins; all starts are reported.

Uncertainty
-----------
* Jacobian covariance ``s^2 (J^T J)^+`` in internal coordinates, ``s^2 = RSS/(n-k)``, mapped
  to SI by the delta method (a ``log10`` parameter ``x`` gets ``sigma_x = x ln(10) sigma_u``);
  correlations are invariant under that diagonal map. A parameter at a bound is flagged:
  its standard error is then a local, one-sided statement.
* Bootstrap over rows (``bootstrap=B``): the rows are resampled with replacement ``B`` times
  (seeded) and refitted from the optimum (at most :data:`BOOT_NFEV` evaluations each); the
  2.5-97.5 % percentiles are reported.

:func:`save` writes the fitted set to ``data/params/NAME.toml`` with provenance ``calibrated``
and the fit's residuals in ``[meta]``; :func:`read_meta` reads them back.

Examples
--------
>>> from pneustudy import calibrate
>>> res = calibrate.fit("exp", ["rubber.alpha", "rubber.b"], starts=2)   # doctest: +SKIP
>>> res.table()                                                         # doctest: +SKIP
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from . import linear, paperdata, params as _params, simulate
from .io import write_atomic
from ._validate import check_range
from .params import ParameterSet

__all__ = [
    "Extra",
    "ModelSpec",
    "FitResult",
    "LINEAR",
    "NONLINEAR",
    "AMPLITUDE_PRINTED",
    "row_excitation",
    "PHYSICAL_BOUNDS",
    "resolve_base",
    "target_rows",
    "predict_pct",
    "fit",
    "bootstrap",
    "save",
    "read_meta",
]

#: Function evaluations allowed to each bootstrap refit (it starts at the optimum).
BOOT_NFEV = 200

#: Physical bounds (SI) and scaling (``True``: fit ``log10``) of the parameters a fit may free.
PHYSICAL_BOUNDS: dict[str, tuple[float, float, bool]] = {
    "rubber.alpha": (0.05, 1.95, False),
    "rubber.b": (1e-2, 1e5, True),
    "rubber.thickness": (0.05e-3, 20e-3, True),
    "rubber.E": (0.1e6, 100e6, True),
    "rubber.h0": (0.0, 0.056, False),
    "rig.platform_mass": (0.0, 500.0, False),
    "rig.friction": (0.0, 1.0, False),
    "rig.support_stiffness": (1.0, 1e7, True),
    "rig.mount_stiffness": (1e2, 1e8, True),
    "rig.mount_damping_ratio": (0.0, 1.0, False),
    "gas.polytropic_index": (1.0, 1.67, False),
    "geometry.eps2": (0.2, 0.9, False),
    "geometry.lm": (0.0, 0.023, False),
}


@dataclass(frozen=True)
class Extra:
    """An extra parameter of a candidate model (not a field of a ParameterSet).

    Parameters
    ----------
    default : float
        Value used when the parameter is not free (SI).
    lo, hi : float
        Physical bounds (SI), ``lo < hi``.
    unit : str
        SI unit, for tables.
    log : bool
        Fit ``log10`` of the value (needs ``lo > 0``).
    description : str
        One line.
    """

    default: float
    lo: float
    hi: float
    unit: str = "-"
    log: bool = False
    description: str = ""


@dataclass(frozen=True)
class ModelSpec:
    """A transmissibility model that :func:`fit` can calibrate.

    Parameters
    ----------
    name : str
        Short identifier (stored in the ``[meta]`` of saved sets).
    predict : callable
        ``predict(pset, extras, rows) -> numpy.ndarray``: ``|T|`` as a ratio (not %) for each
        row of ``rows`` (columns ``freq_hz``, ``mass_kg``, ``pressure_bar`` absolute);
        ``extras`` maps every name of :attr:`extras` to its value (SI).
    extras : mapping of str to Extra
        The model's own parameters beyond the ParameterSet.
    description : str
        One line saying what the model is.
    """

    name: str
    predict: Callable[[ParameterSet, Mapping[str, float], pd.DataFrame], np.ndarray]
    extras: Mapping[str, Extra] = field(default_factory=dict)
    description: str = ""


def _groups(rows: pd.DataFrame):
    """Row indices grouped by operating point ``(mass_kg, pressure_bar)``."""
    keys = list(zip(rows["mass_kg"].astype(float), rows["pressure_bar"].astype(float)))
    out: dict[tuple[float, float], list[int]] = {}
    for i, key in enumerate(keys):
        out.setdefault(key, []).append(i)
    return out


def predict_linear(pset: ParameterSet, extras: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Steady-state linear ``|T|`` of ``pset`` at Table 2 rows (the :data:`LINEAR` model's predictor).

    Parameters
    ----------
    pset : ParameterSet
        The model (each row's payload and pressure are set on it).
    extras : mapping
        Extra fitted quantities of the model (none for the linear model).
    rows : pandas.DataFrame
        Rows with ``freq_hz``, ``mass_kg``, ``pressure_bar``.

    Returns
    -------
    numpy.ndarray
        ``|T|`` (ratio) per row.
    """
    f = rows["freq_hz"].to_numpy(float)
    T = np.empty(len(rows))
    for (m, pb), idx in _groups(rows).items():
        p = pset.operating_point(mass_kg=m, pressure_bar=pb)
        T[idx] = linear.transmissibility(p, f[idx])
    return T


#: Printed displacement amplitude of the exciter (Section 5.1), m.
AMPLITUDE_PRINTED = 5e-3

_VMAX_BY_F: dict[float, float] = {}


def _measured_vmax() -> dict[float, float]:
    if not _VMAX_BY_F:
        ex = paperdata.experiments()
        _VMAX_BY_F.update({float(f): float(v) for f, v in
                           ex.groupby("freq_hz")["source_peak_velocity_m_s"].first().items()})
    return _VMAX_BY_F


def row_excitation(p: ParameterSet, freq_hz: float) -> ParameterSet:
    """The bogie drive of a Table 2 row: the measured source peak velocity at 40/100 Hz, else 5 mm.

    At the frequencies where the paper quotes the exciter's measured peak velocity
    (:func:`pneustudy.paperdata.experiments`, Section 5.2: 40 and 100 Hz) the row is driven at
    that velocity; elsewhere (3, 7, 10 Hz) at the printed 5 mm amplitude (Section 5.1).

    Parameters
    ----------
    p : ParameterSet
        Operating point.
    freq_hz : float
        Row frequency (Hz).

    Returns
    -------
    ParameterSet
    """
    vmax = _measured_vmax()
    key = float(freq_hz)
    if key in vmax:
        return p.with_values({"excitation.amplitude": 0.0, "excitation.peak_velocity": vmax[key]},
                             source="paper", note="measured source peak velocity (Section 5.2)")
    return p.with_values({"excitation.amplitude": AMPLITUDE_PRINTED, "excitation.peak_velocity": 0.0},
                         source="paper", note="printed 5 mm amplitude (Section 5.1)")


def _predict_nonlinear(pset: ParameterSet, extras: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Eq 28 from the nonlinear simulator, each row driven as :func:`row_excitation` says."""
    T = np.empty(len(rows))
    for i, r in enumerate(rows.itertuples(index=False)):
        p = row_excitation(pset.operating_point(mass_kg=float(r.mass_kg), pressure_bar=float(r.pressure_bar)),
                           float(r.freq_hz))
        T[i] = simulate.simulate(p, float(r.freq_hz), timeseries=False).summary["T_pct"] / 100.0
    return T


#: The paper's model linearised: exact fractional frequency response (:mod:`pneustudy.linear`).
LINEAR = ModelSpec("linear", predict_linear, {},
                   "linearised rig, k_eff = n(k_g + k_x) + k_s + n b (j w)^a, mass payload + platform "
                   "(or the payload on its compliant mount)")
#: The nonlinear rig of Eq 18-25 (with the payload mount if the set has one) integrated in
#: time (:func:`pneustudy.simulate.simulate`), each row driven as in Table 2
#: (:func:`row_excitation`: the measured source velocity at 40/100 Hz, 5 mm at 3/7/10 Hz); slow.
#: The one nonlinear model of the calibration and of the Table 2 study
#: (:data:`pneustudy.studies.table2.NONLINEAR` is this object).
NONLINEAR = ModelSpec("nonlinear", _predict_nonlinear, {},
                      "nonlinear rig simulated in time (Eq 18-25, 28); 40/100 Hz rows driven by the measured "
                      "source peak velocity, 3/7/10 Hz rows by the printed 5 mm")

_MODELS = {"linear": LINEAR, "nonlinear": NONLINEAR}


def _resolve_model(model: str | ModelSpec) -> ModelSpec:
    if isinstance(model, ModelSpec):
        return model
    if model not in _MODELS:
        raise ValueError(f"model: {model!r} is not allowed; allowed: {', '.join(_MODELS)} or a ModelSpec")
    return _MODELS[model]


def resolve_base(base: ParameterSet | str | None) -> ParameterSet:
    """A parameter set, or the set of that name in ``data/params``.

    Parameters
    ----------
    base : ParameterSet or str or None
        A set or its name; None is :data:`pneustudy.params.DEFAULT_SET`.

    Returns
    -------
    ParameterSet
    """
    if isinstance(base, ParameterSet):
        return base
    if base is None:
        return _params.load()
    if not isinstance(base, str):
        raise ValueError(f"base: expected a ParameterSet or a set name, got {type(base).__name__}")
    return _params.load(base)


def target_rows(target: str | pd.DataFrame = "exp", column: str | None = None) -> pd.DataFrame:
    """The rows to fit and their target transmissibility, as a DataFrame.

    Parameters
    ----------
    target : {'exp', 'sim'} or pandas.DataFrame
        ``'exp'``/``'sim'``: the experimental / simulated column of Table 2
        (:func:`pneustudy.paperdata.table2`). A DataFrame needs ``freq_hz``, ``mass_kg``,
        ``pressure_bar`` (absolute) and the target in per cent in ``column``.
    column : str, optional
        Target column of a DataFrame; default the first of ``target_pct``, ``exp_pct``,
        ``T_pct`` that is present.

    Returns
    -------
    pandas.DataFrame
        Columns ``freq_hz, mass_kg, pressure_bar, target_pct`` (float), index reset.

    Raises
    ------
    ValueError
        Unknown target name, missing column, empty frame, or a non-positive target.
    """
    if isinstance(target, str):
        if target not in ("exp", "sim"):
            raise ValueError(f"target: {target!r} is not allowed; allowed: 'exp', 'sim' or a DataFrame")
        t2 = paperdata.table2()
        df = t2[["freq_hz", "mass_kg", "pressure_bar"]].copy()
        df["target_pct"] = t2[f"{target}_pct"].to_numpy(float)
        return df.reset_index(drop=True)
    if not isinstance(target, pd.DataFrame):
        raise ValueError(f"target: expected 'exp', 'sim' or a DataFrame, got {type(target).__name__}")
    if column is None:
        column = next((c for c in ("target_pct", "exp_pct", "T_pct") if c in target.columns), None)
        if column is None:
            raise ValueError("target: DataFrame needs a target column; give column= (e.g. 'sim_pct')")
    need = ["freq_hz", "mass_kg", "pressure_bar", column]
    missing = [c for c in need if c not in target.columns]
    if missing:
        raise ValueError(f"target: DataFrame lacks column {missing[0]!r}; required: {', '.join(need)}")
    if len(target) == 0:
        raise ValueError("target: DataFrame has no rows; needs at least 1")
    df = target[need[:3]].astype(float).copy()
    df["target_pct"] = target[column].to_numpy(float)
    if not np.all(np.isfinite(df.to_numpy())) or np.any(df["target_pct"] <= 0) or np.any(df["freq_hz"] <= 0):
        raise ValueError(f"target: {column} and freq_hz must be finite and > 0 in every row")
    return df.reset_index(drop=True)


def predict_pct(pset: ParameterSet | str, rows: pd.DataFrame, model: str | ModelSpec = "linear",
                extras: Mapping[str, float] | None = None) -> np.ndarray:
    """Model transmissibility in per cent for each row of ``rows``.

    Parameters
    ----------
    pset : ParameterSet or str
        Parameter set or the name of one in ``data/params``.
    rows : pandas.DataFrame
        Columns ``freq_hz``, ``mass_kg``, ``pressure_bar`` (absolute).
    model : str or ModelSpec
        ``'linear'`` (default), ``'nonlinear'`` or a candidate model.
    extras : mapping, optional
        Values of the model's extra parameters; missing ones take their defaults.

    Returns
    -------
    numpy.ndarray
        ``100 |T|`` per row.
    """
    spec = _resolve_model(model)
    ex = _extras_values(spec, extras)
    return 100.0 * np.asarray(spec.predict(resolve_base(pset), ex, rows), float)


def _extras_values(spec: ModelSpec, extras: Mapping[str, float] | None) -> dict[str, float]:
    vals = {k: e.default for k, e in spec.extras.items()}
    for k, v in (extras or {}).items():
        if k not in spec.extras:
            allowed = ", ".join(spec.extras) or "none"
            raise ValueError(f"extras: {k!r} is not a parameter of model {spec.name!r}; allowed: {allowed}")
        e = spec.extras[k]
        vals[k] = check_range(k, v, e.lo, e.hi, unit=e.unit)
    return vals


@dataclass(frozen=True)
class _Free:
    key: str
    is_extra: bool
    lo: float
    hi: float
    log: bool
    unit: str

    def to_u(self, x: float) -> float:
        return math.log10(x) if self.log else x

    def to_x(self, u: float) -> float:
        return 10.0**u if self.log else u


def parse_free(spec: ModelSpec, free: Sequence[str],
               bounds: Mapping[str, tuple[float, float]] | None) -> list[_Free]:
    """Validated free parameters of a fit with their bounds (what :func:`fit` refines).

    Parameters
    ----------
    spec : ModelSpec
        The model (its extras may be free too).
    free : sequence of str
        Dotted parameter keys (or the model's extras) to fit.
    bounds : mapping, optional
        ``{key: (lo, hi)}`` overriding the default bounds.

    Returns
    -------
    list
        One entry per free parameter (key, bounds, scale).
    """
    if isinstance(free, str):
        free = [free]
    free = list(free)
    if not free:
        raise ValueError("free: give at least one parameter to fit")
    if len(set(free)) != len(free):
        raise ValueError(f"free: duplicate parameter in {free}")
    bounds = dict(bounds or {})
    for k in bounds:
        if k not in free:
            raise ValueError(f"bounds: {k!r} is not a free parameter; free: {', '.join(free)}")
    out = []
    for key in free:
        if key in spec.extras:
            e = spec.extras[key]
            lo, hi, log, unit, is_extra = e.lo, e.hi, e.log, e.unit, True
        elif key in PHYSICAL_BOUNDS:
            lo, hi, log = PHYSICAL_BOUNDS[key]
            section, name = key.split(".")
            unit, is_extra = _params.SPECS[section][name].unit, False
        else:
            allowed = sorted(PHYSICAL_BOUNDS) + sorted(spec.extras)
            raise ValueError(f"free: {key!r} is not a parameter that can be fitted with model "
                             f"{spec.name!r}; allowed: {', '.join(allowed)}")
        if key in bounds:
            try:
                blo, bhi = (float(v) for v in bounds[key])
            except (TypeError, ValueError):
                raise ValueError(f"bounds: {key!r} must be a pair (lo, hi), got {bounds[key]!r}") from None
            if not (math.isfinite(blo) and math.isfinite(bhi)) or blo >= bhi:
                raise ValueError(f"bounds: {key!r} = ({blo:g}, {bhi:g}) is inverted or empty; need lo < hi")
            if blo < lo or bhi > hi:
                raise ValueError(f"bounds: {key!r} = ({blo:g}, {bhi:g}) leaves the physical range "
                                 f"[{lo:g}, {hi:g}] {unit}")
            lo, hi = blo, bhi
        if log and lo <= 0:
            log = False
        out.append(_Free(key, is_extra, lo, hi, log, unit))
    return out


@dataclass
class FitResult:
    """Outcome of :func:`fit`.

    Attributes
    ----------
    pset : ParameterSet
        The base set with the fitted fields replaced (provenance ``calibrated``).
    values : dict
        Fitted value (SI) of every free parameter, ParameterSet fields and extras alike.
    extras : dict
        All extra parameters of the model (fitted or default), SI.
    free : list of str
        The free parameters, in order.
    model : ModelSpec
        The model that was fitted.
    target : str
        ``'exp'``, ``'sim'`` or ``'custom'``.
    rows : pandas.DataFrame
        Per row: ``freq_hz, mass_kg, pressure_bar, target_pct, model_pct, err_pct`` (100
        (model/target - 1)) and ``log_resid``.
    cost, rss : float
        ``0.5 sum r^2`` and ``sum r^2`` of the log-ratio residuals.
    n, k : int
        Number of rows and of free parameters.
    aic, aicc, bic : float
        Information criteria (module doc); ``aicc`` is NaN when ``n <= k + 1``.
    stderr : dict
        Jacobian standard error (SI) of each free parameter (NaN if not identifiable).
    cov, corr : pandas.DataFrame
        Covariance (internal coordinates) and correlation matrix of the free parameters.
    at_bound : list of str
        Free parameters that ended within 1e-6 (relative to the internal range) of a bound.
    starts : pandas.DataFrame
        Cost and values of every start, best first.
    boot : pandas.DataFrame or None
        Bootstrap samples (one row per resample) when requested.
    loss : str
        ``'log'`` (the residual is ``ln(T_model/T_target)``).
    """

    pset: ParameterSet
    values: dict[str, float]
    extras: dict[str, float]
    free: list[str]
    model: ModelSpec
    target: str
    rows: pd.DataFrame
    cost: float
    rss: float
    n: int
    k: int
    aic: float
    aicc: float
    bic: float
    stderr: dict[str, float]
    cov: pd.DataFrame
    corr: pd.DataFrame
    at_bound: list[str]
    starts: pd.DataFrame
    boot: pd.DataFrame | None = None
    loss: str = "log"

    @property
    def max_abs_err_pct(self) -> float:
        """Largest ``|err_pct|`` over the rows."""
        return float(np.max(np.abs(self.rows["err_pct"])))

    def count_within(self, pct: float) -> int:
        """Number of rows with ``|err_pct| <= pct``.

        Parameters
        ----------
        pct : float
            Tolerance in per cent (e.g. 20).
        """
        return int(np.sum(np.abs(self.rows["err_pct"].to_numpy()) <= pct + 1e-9))

    def table(self) -> pd.DataFrame:
        """Fitted parameters: value, unit, Jacobian standard error, bootstrap interval, bound flag.

        Returns
        -------
        pandas.DataFrame
            One row per free parameter (SI values).
        """
        rows = []
        for key in self.free:
            r = {"parameter": key, "value": self.values[key], "unit": self._unit(key),
                 "stderr": self.stderr[key], "at_bound": key in self.at_bound}
            if self.boot is not None and len(self.boot):
                r["boot_2.5%"] = float(np.percentile(self.boot[key], 2.5))
                r["boot_97.5%"] = float(np.percentile(self.boot[key], 97.5))
            rows.append(r)
        return pd.DataFrame(rows)

    def _unit(self, key: str) -> str:
        if key in self.model.extras:
            return self.model.extras[key].unit
        s, n = key.split(".")
        return _params.SPECS[s][n].unit

    def summary(self) -> dict[str, Any]:
        """One-line summary: model, k, RSS, AIC, AICc, BIC, max error, rows within 20 % / 10 %.

        Returns
        -------
        dict
        """
        return {"model": self.model.name, "target": self.target, "k": self.k, "n": self.n,
                "rss": self.rss, "aic": self.aic, "aicc": self.aicc, "bic": self.bic,
                "max_abs_err_pct": self.max_abs_err_pct, "within_20": self.count_within(20),
                "within_10": self.count_within(10)}


def _assemble(base: ParameterSet, spec: ModelSpec, frees: list[_Free], x: np.ndarray,
              fixed_extras: Mapping[str, float], note: str) -> tuple[ParameterSet, dict[str, float]]:
    extras = dict(fixed_extras)
    pvals = {}
    for fr, xi in zip(frees, x):
        if fr.is_extra:
            extras[fr.key] = float(xi)
        else:
            pvals[fr.key] = float(xi)
    pset = base.with_values(pvals, source="calibrated", note=note) if pvals else base
    return pset, extras


def _aic(n: int, k: int, rss: float) -> tuple[float, float, float]:
    rss = max(rss, 1e-300)
    base = n * math.log(rss / n)
    aic = base + 2 * k
    aicc = aic + 2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.nan
    return aic, aicc, base + k * math.log(n)


def fit(target: str | pd.DataFrame = "exp", free: Sequence[str] = ("rubber.alpha", "rubber.b", "rubber.thickness"),
        bounds: Mapping[str, tuple[float, float]] | None = None, model: str | ModelSpec = "linear", *,
        starts: int = 8, seed: int = 0, base: ParameterSet | str | None = None,
        extras: Mapping[str, float] | None = None, column: str | None = None, bootstrap: int = 0,
        note: str | None = None, max_nfev: int = 2000) -> FitResult:
    """Fit free parameters to a Table 2 target by least squares on the log ratio.

    Parameters
    ----------
    target : {'exp', 'sim'} or pandas.DataFrame
        Experimental or simulated column of Table 2, or rows (see :func:`target_rows`).
    free : sequence of str
        Parameters to fit: keys of :data:`PHYSICAL_BOUNDS` (``'rubber.alpha'``, ...) and/or
        names of the model's :attr:`ModelSpec.extras`.
    bounds : mapping, optional
        ``{key: (lo, hi)}`` (SI) narrowing the physical bounds of some free parameters.
    model : {'linear', 'nonlinear'} or ModelSpec
        Transmissibility model; ``'linear'`` (default, fast) or a candidate model.
    starts : int
        Number of starts (>= 1): the base value, then seeded uniform draws.
    seed : int
        Seed of the start draws and of the bootstrap.
    base : ParameterSet or str
        Set whose non-free values are kept (default :data:`pneustudy.params.DEFAULT_SET`).
    extras : mapping, optional
        Fixed values of model extras that are not free.
    column : str, optional
        Target column when ``target`` is a DataFrame.
    bootstrap : int
        Number of bootstrap resamples over rows (0: none).
    note : str, optional
        Provenance note of the fitted values; default names the model and target.
    max_nfev : int
        Function evaluations per start.

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        Unknown target, model, set or free parameter; inverted or out-of-range bounds;
        ``starts < 1``.
    """
    spec = _resolve_model(model)
    base_p = resolve_base(base)
    rows = target_rows(target, column)
    frees = parse_free(spec, free, bounds)
    fixed = _extras_values(spec, extras)
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise ValueError(f"starts: {starts!r} is out of range; allowed integers >= 1")
    if isinstance(bootstrap, bool) or not isinstance(bootstrap, (int, np.integer)) or bootstrap < 0:
        raise ValueError(f"bootstrap: {bootstrap!r} is out of range; allowed integers >= 0")
    tname = target if isinstance(target, str) else "custom"
    note = note or f"fitted ({spec.name} model, log-ratio least squares) to Table 2 {tname} rows"
    y = rows["target_pct"].to_numpy(float) / 100.0

    ulo = np.array([f.to_u(f.lo) for f in frees])
    uhi = np.array([f.to_u(f.hi) for f in frees])

    def residual(u: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
        x = [f.to_x(ui) for f, ui in zip(frees, u)]
        pset, ex = _assemble(base_p, spec, frees, np.asarray(x), fixed, note)
        sub = rows if idx is None else rows.iloc[idx].reset_index(drop=True)
        T = np.asarray(spec.predict(pset, ex, sub), float)
        yy = y if idx is None else y[idx]
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.log(T / yy)
        return np.where(np.isfinite(r), r, 50.0)

    from scipy.optimize import least_squares  # scipy.optimize: about 0.3 s of start-up, only when fitting

    rng = np.random.default_rng(seed)
    u0s = []
    start0 = []
    for f in frees:
        if f.is_extra:
            v = fixed[f.key]
        else:
            v = base_p.get(f.key)
        v = min(max(v, f.lo), f.hi)
        start0.append(f.to_u(v))
    u0s.append(np.clip(np.array(start0), ulo, uhi))
    for _ in range(starts - 1):
        u0s.append(ulo + (uhi - ulo) * rng.uniform(size=len(frees)))
    results = []
    for i, u0 in enumerate(u0s):
        # keep the start strictly inside the box (trf needs an interior point)
        u0 = np.clip(u0, ulo + 1e-9 * (uhi - ulo), uhi - 1e-9 * (uhi - ulo))
        try:
            r = least_squares(residual, u0, bounds=(ulo, uhi), method="trf", max_nfev=max_nfev,
                              x_scale="jac")
            results.append((float(r.cost), i, r))
        except (ValueError, RuntimeError, ArithmeticError):
            continue
    if not results:
        raise RuntimeError("fit: every start failed")
    results.sort(key=lambda t: (t[0], t[1]))
    best = results[0][2]
    u = best.x
    x = np.array([f.to_x(ui) for f, ui in zip(frees, u)])
    pset, ex = _assemble(base_p, spec, frees, x, fixed, note)
    T = np.asarray(spec.predict(pset, ex, rows), float)
    r = np.log(T / y)
    n, k = len(rows), len(frees)
    rss = float(np.sum(r**2))
    aic, aicc, bic = _aic(n, k, rss)
    J = np.asarray(best.jac, float)
    s2 = rss / (n - k) if n > k else math.nan
    cov_u = s2 * np.linalg.pinv(J.T @ J)
    names = [f.key for f in frees]
    sd_u = np.sqrt(np.clip(np.diag(cov_u), 0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov_u / np.outer(sd_u, sd_u)
    stderr = {}
    for f, xi, s in zip(frees, x, sd_u):
        stderr[f.key] = float(xi * math.log(10) * s) if f.log else float(s)
    span = uhi - ulo
    at_bound = [f.key for f, ui, lo_, hi_, sp in zip(frees, u, ulo, uhi, span)
                if min(ui - lo_, hi_ - ui) <= 1e-6 * sp]
    out_rows = rows.copy()
    out_rows["model_pct"] = 100.0 * T
    out_rows["err_pct"] = 100.0 * (T / y - 1.0)
    out_rows["log_resid"] = r
    start_tab = pd.DataFrame([{"start": i, "cost": c, **{nm: f.to_x(v) for nm, f, v in zip(names, frees, rr.x)}}
                              for c, i, rr in results])
    res = FitResult(pset=pset, values=dict(zip(names, map(float, x))), extras=dict(ex), free=names,
                    model=spec, target=tname, rows=out_rows, cost=0.5 * rss, rss=rss, n=n, k=k,
                    aic=aic, aicc=aicc, bic=bic, stderr=stderr,
                    cov=pd.DataFrame(cov_u, index=names, columns=names),
                    corr=pd.DataFrame(corr, index=names, columns=names), at_bound=at_bound,
                    starts=start_tab)
    if bootstrap:
        boot_rng = np.random.default_rng(seed + 1)
        samples = []
        for _ in range(bootstrap):
            idx = boot_rng.integers(0, n, size=n)
            try:
                rb = least_squares(lambda uu: residual(uu, idx), np.clip(u, ulo + 1e-9 * span, uhi - 1e-9 * span),
                                   bounds=(ulo, uhi), method="trf", max_nfev=min(max_nfev, BOOT_NFEV),
                                   x_scale="jac")
            except (ValueError, RuntimeError, ArithmeticError):
                continue
            samples.append({nm: f.to_x(v) for nm, f, v in zip(names, frees, rb.x)})
        res.boot = pd.DataFrame(samples, columns=names)
    return res


def bootstrap(result: FitResult, n: int = 50, seed: int = 0) -> pd.DataFrame:
    """Bootstrap over rows of an existing fit: refit ``n`` resamples, return the samples.

    Parameters
    ----------
    result : FitResult
        A fit from :func:`fit` (its rows, model and free parameters are reused).
    n : int
        Number of resamples (>= 1).
    seed : int
        Seed of the resampling.

    Returns
    -------
    pandas.DataFrame
        One row per resample, one column per free parameter (SI).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n: {n!r} is out of range; allowed integers >= 1")
    rows = result.rows[["freq_hz", "mass_kg", "pressure_bar", "target_pct"]]
    again = fit(rows, result.free, None, result.model, starts=1, seed=seed, base=result.pset,
                extras=result.extras, bootstrap=n)
    return again.boot


_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_-]{0,63}$")


def save(result: FitResult, name: str, note: str | None = None, description: str | None = None,
         *, overwrite: bool = True) -> Path:
    """Write the fitted set to ``data/params/NAME.toml`` (provenance ``calibrated``).

    ``[meta]`` carries the model, target, loss, RSS/AIC/BIC, the free parameters, the model's
    extra parameters (``extra_<name>``) and the fit's per-row residuals (``residual_pct``,
    ``log_residual``, with the rows' ``freq_hz``, ``mass_kg``, ``pressure_bar``).

    Parameters
    ----------
    result : FitResult
        Output of :func:`fit`.
    name : str
        Set name: a letter then letters, digits, ``_`` or ``-``; not ``baseline``.
    note : str, optional
        Provenance note of the fitted values (default: the fit's note).
    description : str, optional
        ``[meta] description``.
    overwrite : bool
        Replace an existing file of that name (default True).

    Returns
    -------
    pathlib.Path
        The file written (atomically).
    """
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ValueError(f"name: {name!r} is not allowed; allowed: a letter then letters, digits, '_' or '-'")
    if name == "baseline":
        raise ValueError("name: 'baseline' is reserved; choose another set name")
    path = _params.PARAMS_DIR / f"{name}.toml"
    if path.exists() and not overwrite:
        raise ValueError(f"name: set {name!r} exists; pass overwrite=True to replace it")
    pvals = {k: v for k, v in result.values.items() if k not in result.model.extras}
    pset = result.pset
    if note is not None and pvals:
        pset = pset.with_values(pvals, source="calibrated", note=note)
    desc = description or (f"calibrated: {result.model.name} model fitted to Table 2 {result.target} "
                           f"rows ({', '.join(result.free)})")
    import dataclasses

    pset = dataclasses.replace(pset, name=name, description=desc)
    meta: dict[str, Any] = {
        "model": result.model.name,
        "target": result.target,
        "loss": "log ratio ln(T_model/T_target), least squares",
        "free": ", ".join(result.free),
        "n_rows": result.n, "k": result.k, "rss": result.rss, "aic": result.aic, "bic": result.bic,
    }
    if math.isfinite(result.aicc):
        meta["aicc"] = result.aicc
    for k, v in result.extras.items():
        meta[f"extra_{k}"] = float(v)
    for k in result.free:
        if math.isfinite(result.stderr[k]):
            meta[f"stderr_{k.replace('.', '_')}"] = result.stderr[k]
    meta["freq_hz"] = result.rows["freq_hz"].tolist()
    meta["mass_kg"] = result.rows["mass_kg"].tolist()
    meta["pressure_bar"] = result.rows["pressure_bar"].tolist()
    meta["target_pct"] = result.rows["target_pct"].tolist()
    meta["model_pct"] = [round(v, 6) for v in result.rows["model_pct"]]
    meta["residual_pct"] = [round(v, 6) for v in result.rows["err_pct"]]
    meta["log_residual"] = [round(v, 8) for v in result.rows["log_resid"]]
    text = _params.to_toml(pset, extra_meta=meta)
    _params.from_dict(tomllib.loads(text), name=name)  # round-trip check before writing
    return write_atomic(path, text)


def read_meta(name_or_path: str | Path) -> dict[str, Any]:
    """The ``[meta]`` table of a parameter set file (model, extras, residuals of a fit).

    Parameters
    ----------
    name_or_path : str or path
        Set name in ``data/params`` or a TOML path.

    Returns
    -------
    dict
        The ``[meta]`` entries (empty dict if there are none).
    """
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = _params.PARAMS_DIR / f"{name_or_path}.toml"
        if not path.exists():
            raise ValueError(f"set: unknown parameter set {str(name_or_path)!r}; "
                             f"available: {', '.join(_params.available())}")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"params: cannot read {path.name}: {exc}") from None
    return dict(data.get("meta", {}))
