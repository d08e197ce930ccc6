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
:func:`scipy.optimize.least_squares` (trust-region reflective; its steps are :mod:`pneustudy._fit`)
inside box bounds, in internal coordinates: ``log10`` of the parameters that span decades (``b``,
thickness, stiffnesses), the plain value otherwise. Start 0 is the base set's value (clipped into the bounds); starts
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

from . import paperdata, params as _params
from ._fit import (PHYSICAL_BOUNDS, Free, assemble, best_of_starts, bootstrap_samples, information_criteria,
                   jacobian_uncertainty, parse_free, start_points)
from ._validate import check_range
from .io import write_atomic
from .mechanisms import AMPLITUDE_PRINTED, predict_linear, predict_nonlinear, row_excitation
from .params import ParameterSet

__all__ = ["Extra", "ModelSpec", "FitResult", "LINEAR", "NONLINEAR", "AMPLITUDE_PRINTED", "row_excitation",
           "PHYSICAL_BOUNDS", "parse_free", "predict_linear", "resolve_base", "target_rows", "predict_pct", "fit",
           "bootstrap", "check_set_name", "save", "read_meta"]

#: Function evaluations allowed to each bootstrap refit (it starts at the optimum).
BOOT_NFEV = 200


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


#: The paper's model linearised: exact fractional frequency response (:mod:`pneustudy.linear`).
LINEAR = ModelSpec("linear", predict_linear, {},
                   "linearised rig, k_eff = n(k_g + k_x) + k_s + n b (j w)^a, mass payload + platform "
                   "(or the payload on its compliant mount)")
#: The nonlinear rig of Eq 18-25 (with the payload mount if the set has one) integrated in
#: time (:func:`pneustudy.simulate.simulate`), each row driven as in Table 2
#: (``row_excitation``: the measured source velocity at 40/100 Hz, 5 mm at 3/7/10 Hz); slow.
#: The one nonlinear model of the calibration and of the Table 2 study
#: (:data:`pneustudy.studies.table2.NONLINEAR` is this object).
NONLINEAR = ModelSpec("nonlinear", predict_nonlinear, {},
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
        Parameters to fit: keys of ``PHYSICAL_BOUNDS`` (``'rubber.alpha'``, ...) and/or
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
        pset, ex = assemble(base_p, frees, [f.to_x(ui) for f, ui in zip(frees, u)], fixed, note)
        sub = rows if idx is None else rows.iloc[idx].reset_index(drop=True)
        T = np.asarray(spec.predict(pset, ex, sub), float)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.log(T / (y if idx is None else y[idx]))
        return np.where(np.isfinite(r), r, 50.0)

    results = best_of_starts(residual, start_points(frees, base_p, fixed, starts, seed), ulo, uhi, max_nfev)
    best = results[0][2]
    res = _result(spec, tname, rows, frees, base_p, fixed, note, best, results)
    if bootstrap:
        res.boot = pd.DataFrame(bootstrap_samples(residual, best.x, ulo, uhi, frees, res.n, bootstrap, seed,
                                                  min(max_nfev, BOOT_NFEV)), columns=res.free)
    return res


def _result(spec: ModelSpec, tname: str, rows: pd.DataFrame, frees: list[Free], base_p: ParameterSet,
            fixed: Mapping[str, float], note: str, best: Any, results: list) -> FitResult:
    """The :class:`FitResult` of the best start ``best`` (a ``least_squares`` result)."""
    u = best.x
    x = np.array([f.to_x(ui) for f, ui in zip(frees, u)])
    pset, ex = assemble(base_p, frees, x, fixed, note)
    y = rows["target_pct"].to_numpy(float) / 100.0
    T = np.asarray(spec.predict(pset, ex, rows), float)
    r = np.log(T / y)
    n, k = len(rows), len(frees)
    rss = float(np.sum(r**2))
    aic, aicc, bic = information_criteria(n, k, rss)
    cov_u, corr, stderr = jacobian_uncertainty(frees, x, best.jac, rss, n)
    names = [f.key for f in frees]
    span = [f.to_u(f.hi) - f.to_u(f.lo) for f in frees]
    at_bound = [f.key for f, ui, sp in zip(frees, u, span) if min(ui - f.to_u(f.lo), f.to_u(f.hi) - ui) <= 1e-6 * sp]
    out_rows = rows.copy()
    out_rows["model_pct"] = 100.0 * T
    out_rows["err_pct"] = 100.0 * (T / y - 1.0)
    out_rows["log_resid"] = r
    start_tab = pd.DataFrame([{"start": i, "cost": c, **{nm: f.to_x(v) for nm, f, v in zip(names, frees, rr.x)}}
                              for c, i, rr in results])
    return FitResult(pset=pset, values=dict(zip(names, map(float, x))), extras=dict(ex), free=names,
                     model=spec, target=tname, rows=out_rows, cost=0.5 * rss, rss=rss, n=n, k=k,
                     aic=aic, aicc=aicc, bic=bic, stderr=stderr,
                     cov=pd.DataFrame(cov_u, index=names, columns=names),
                     corr=pd.DataFrame(corr, index=names, columns=names), at_bound=at_bound, starts=start_tab)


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


def check_set_name(name: str) -> str:
    """``name`` if :func:`save` may write it: a letter then letters, digits, ``_`` or ``-``; not ``baseline``.

    Parameters
    ----------
    name : str
        Set name.
    """
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ValueError(f"name: {name!r} is not allowed; allowed: a letter then letters, digits, '_' or '-'")
    if name == "baseline":
        raise ValueError("name: 'baseline' is reserved; choose another set name")
    return name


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
    check_set_name(name)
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
            raise ValueError(_params.unknown_set_message(str(name_or_path)))
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"params: cannot read {path.name}: {exc}") from None
    return dict(data.get("meta", {}))
