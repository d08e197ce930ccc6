"""The indices: the censored output at an end stop, SALib's estimator at each frequency, :func:`sobol` and its result."""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from .._validate import check_range
from ..params import ParameterSet
from . import COLUMNS
from ._ranges import Range, load_ranges, resolve
from ._sampling import evaluate, problem, sample



@dataclass
class SobolResult:
    """Outcome of :func:`sobol`.

    Attributes
    ----------
    indices : pandas.DataFrame
        :data:`COLUMNS`, one row per frequency and parameter.
    X : numpy.ndarray
        The Saltelli points (SI, in the sampled coordinate: the product for a product range).
    T_pct : numpy.ndarray
        ``T`` (%) at every point and frequency, ``(len(X), n_freq)``; NaN at an end stop.
    status : numpy.ndarray
        Status code of every run (:data:`STATUS`), same shape.
    ranges : list of Range
        The sampled ranges (absolute).
    freq_hz : numpy.ndarray
        Frequencies (Hz).
    n : int
        Base samples.
    T_cap : numpy.ndarray
        The value an end-stop sample enters the estimator with, per frequency (%, module doc).
    left_out : list of str
        Ranges of the file left out for parts the set does not have, with the reason.
    """

    indices: Any
    X: np.ndarray
    T_pct: np.ndarray
    ranges: list[Range]
    freq_hz: np.ndarray
    n: int
    status: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.int8))
    T_cap: np.ndarray = field(default_factory=lambda: np.zeros(0))
    left_out: list[str] = field(default_factory=list)

    def top(self, freq_hz: float, k: int = 2, by: str = "ST") -> list[str]:
        """The ``k`` parameters with the largest index ``by`` at ``freq_hz``.

        Parameters
        ----------
        freq_hz : float
            One of the analysed frequencies (Hz).
        k : int
            How many.
        by : {'ST', 'S1'}
            Which index.
        """
        df = self.indices[np.isclose(self.indices["freq_hz"], freq_hz)]
        if df.empty:
            raise ValueError(f"freq_hz: {freq_hz:g} Hz was not analysed; analysed: "
                             f"{', '.join(f'{f:g}' for f in self.freq_hz)}")
        return list(df.sort_values(by, ascending=False)["parameter"].iloc[:k])

    def flagged(self) -> Any:
        """Runs per frequency by status: ``freq_hz, n_runs, n_settled, n_unsettled, n_endstop, T_cap_pct``."""
        import pandas as pd

        return pd.DataFrame({"freq_hz": self.freq_hz, "n_runs": np.full(len(self.freq_hz), self.status.shape[0]),
                             "n_settled": (self.status == 0).sum(0), "n_unsettled": (self.status == 1).sum(0),
                             "n_endstop": (self.status == 2).sum(0), "T_cap_pct": self.T_cap})


def censor(T: np.ndarray, status: np.ndarray) -> tuple[np.ndarray, float]:
    """The estimator's output at one frequency: ``T`` with every end-stop sample set to the
    largest ``T`` of the others (module doc), and that cap (NaN if every sample hit one).

    Parameters
    ----------
    T : numpy.ndarray
        ``T`` (%) of the samples (NaN at an end stop).
    status : numpy.ndarray
        Their status codes (:data:`STATUS`).
    """
    ok = status != 2
    if not ok.any():
        return np.full(T.shape, np.nan), math.nan
    cap = float(np.max(T[ok]))
    Y = np.where(ok, T, cap)
    return Y, cap


def _indices(prob: dict[str, Any], Y: np.ndarray, *, conf_level: float, num_resamples: int,
             seed: int) -> dict[str, np.ndarray]:
    from SALib.analyze import sobol as sobol_analyze

    k = prob["num_vars"]
    if not np.all(np.isfinite(Y)) or np.ptp(Y) == 0.0:
        # no output (every sample at an end stop) or no spread: no index is defined
        nan = np.full(k, np.nan) if not np.all(np.isfinite(Y)) else np.zeros(k)
        return {"S1": nan, "S1_conf": nan, "ST": nan, "ST_conf": nan}
    import warnings

    with warnings.catch_warnings():
        # a bootstrap resample of censored samples (all at T_cap) can be constant: SALib then
        # gives that resample the index 0 and warns once per resample; the count of end-stop
        # samples is reported beside the indices (n_endstop, ST_endstop)
        warnings.filterwarnings("ignore", message="Constant values encountered", category=UserWarning)
        return sobol_analyze.analyze(prob, Y, calc_second_order=False, num_resamples=num_resamples,
                                     conf_level=conf_level, print_to_console=False,
                                     seed=seed + 1)   # SALib ignores a seed of 0 (unseeded bootstrap)


def sobol(freq_hz: Sequence[float] | float, mass_kg: float, pressure_bar: float, n: int = 256, *,
          params: ParameterSet | str = "flanking", ranges: Sequence[Range] | str | Path | None = None,
          model: Literal["nonlinear", "linear"] = "nonlinear", executor: Executor | None = None,
          batch: int | None = None, seed: int = 0, progress: bool = True, allow_large: bool = False,
          conf_level: float = 0.95, num_resamples: int = 100, settle: Literal["flag", "decay"] = "decay",
          strict: bool | None = None, **options: Any) -> SobolResult:
    """First-order and total Sobol indices of ``T`` at each frequency (module doc).

    Parameters
    ----------
    freq_hz : float or sequence of float
        Frequencies (Hz), each in (0, 1e5].
    mass_kg : float
        Payload (kg).
    pressure_bar : float
        Chamber pressure (bar, absolute).
    n : int
        Base samples, a power of two (``N (k + 2)`` points, each run at every frequency).
    params : ParameterSet or str
        Set of the values that are not sampled (default ``'flanking'``).
    ranges : sequence of Range, path or None
        Ranges, or a TOML path for :func:`load_ranges`; default ``RANGES_FILE``,
        ``data/sensitivity/ranges.toml``. Resolved against the set (:func:`resolve`).
    model : {'nonlinear', 'linear'}
        Nonlinear simulator (default) or exact linear response.
    executor : concurrent.futures.Executor, optional
        See :func:`evaluate`; :func:`executor` makes one.
    batch : int, optional
        Points per task.
    seed : int
        Seed of the sampling (``seed``) and of the bootstrap of the confidence intervals
        (``seed + 1``).
    progress : bool
        Progress bar.
    allow_large : bool
        Accept ``n > MAX_SAMPLES``.
    conf_level : float
        Level of the bootstrap confidence intervals ``S1_conf``, ``ST_conf`` (half-widths).
    num_resamples : int
        Bootstrap resamples.
    settle : {'flag', 'decay'}
        What happens to a run that has not settled after the auto-extension (:func:`evaluate`;
        default ``decay``, the simulator's rule).
    strict : bool, optional
        Refuse a range for a part the set does not have (:func:`resolve`); default: refuse for
        given ranges, leave out for the default file.
    **options
        Run options of :func:`pneustudy.simulate.sweep`.

    Returns
    -------
    SobolResult
    """
    import pandas as pd

    from .. import params as _params

    fs = np.atleast_1d(np.asarray(freq_hz, float))
    if fs.size == 0:
        raise ValueError("freq_hz: empty; give at least one frequency")
    for f in fs:
        check_range("freq_hz", f, 0, 1e5, lo_open=True, unit="Hz")
    if model not in ("nonlinear", "linear"):
        raise ValueError(f"model: {model!r} is not allowed; allowed 'nonlinear', 'linear'")
    check_range("conf_level", conf_level, 0, 1, lo_open=True, hi_open=True)
    base = _params.load(params) if isinstance(params, str) else params
    base = base.operating_point(mass_kg=mass_kg, pressure_bar=pressure_bar)
    rs = list(ranges) if isinstance(ranges, (list, tuple)) else load_ranges(ranges)
    rs, left = resolve(rs, base, strict=(ranges is not None) if strict is None else bool(strict))
    X = sample(rs, n, seed=seed, allow_large=allow_large)
    T, S = evaluate(base, rs, X, fs, model=model, executor=executor, batch=batch, progress=progress,
                    settle=settle, **options)
    prob = problem(rs)
    rows, caps = [], []
    for j, f in enumerate(fs):
        Y, cap = censor(T[:, j], S[:, j])
        caps.append(cap)
        Si = _indices(prob, Y, conf_level=conf_level, num_resamples=num_resamples, seed=seed)
        n_end = int((S[:, j] == 2).sum())
        st_end = (_indices(prob, (S[:, j] == 2).astype(float), conf_level=conf_level, num_resamples=num_resamples,
                           seed=seed)["ST"] if 0 < n_end < len(S) else np.full(len(rs), np.nan))
        for i, r in enumerate(rs):
            rows.append({"freq_hz": float(f), "parameter": r.key, "S1": float(Si["S1"][i]),
                         "S1_conf": float(Si["S1_conf"][i]), "ST": float(Si["ST"][i]),
                         "ST_conf": float(Si["ST_conf"][i]), "n_runs": int(len(S)), "n_endstop": n_end,
                         "n_unsettled": int((S[:, j] == 1).sum()), "ST_endstop": float(st_end[i])})
    return SobolResult(indices=pd.DataFrame(rows, columns=COLUMNS), X=X, T_pct=T, ranges=rs, freq_hz=fs, n=int(n),
                       status=S, T_cap=np.array(caps), left_out=left)


def family_members(spec: str | Sequence[str]) -> list[tuple[str, ParameterSet]]:
    """The members of a family: ``(name, set)`` pairs.

    ``spec`` is a family name when :func:`pneustudy.params.load_family` exists and knows it,
    else a comma-separated list of set names (``"flanking,two_mass_phys"``), or a sequence of
    names.

    Parameters
    ----------
    spec : str or sequence of str
        Family name or set names.

    Raises
    ------
    ValueError
        Empty, or a name that is neither a family nor a set.
    """
    from .. import params as _params

    if isinstance(spec, str):
        load_family = getattr(_params, "load_family", None)
        if load_family is not None and "," not in spec:
            try:
                fam = load_family(spec)
            except (KeyError, ValueError, FileNotFoundError):
                fam = None
            if fam is not None:
                fam = getattr(fam, "members", fam)
                items = fam.items() if isinstance(fam, Mapping) else ((m.name, m) for m in fam)
                return [(str(k), v) for k, v in items]
        names = [s.strip() for s in spec.split(",")]
    else:
        names = [str(s).strip() for s in spec]
    if not names or any(not s for s in names):
        raise ValueError(f"family: {spec!r} is empty or has an empty name; give set names separated by commas")
    known = _params.available()
    bad = [s for s in names if s not in known]
    if bad:
        renamed = _params.RENAMED_SETS.get(bad[0])
        raise ValueError(f"family: {bad[0]!r} is not a set; allowed: {', '.join(known)} (comma-separated)"
                         + (f" (the set {bad[0]!r} is named {renamed!r})" if renamed else ""))
    return [(s, _params.load(s)) for s in dict.fromkeys(names)]

