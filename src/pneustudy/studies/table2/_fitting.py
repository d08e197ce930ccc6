"""Table 2 study: fitting and comparing the candidates, and the h0 profile; private.

Re-exported by :mod:`pneustudy.studies.table2`.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from ... import calibrate, paperdata, params as _params, simulate
from ...mechanisms import row_excitation
from ...params import ParameterSet
from ._registry import CANDIDATES, PLAUSIBLE, Candidate, candidate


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
        Number of starts (at least the candidate's ``min_starts``) and their seed.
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
    c = candidate(key)
    b = calibrate.resolve_base(c.base if base is None else base)
    if c.start:
        b = b.with_values(dict(c.start), note=f"start of the {c.key} fit")
    return calibrate.fit(target, list(c.free), c.bounds, c.model, starts=max(starts, c.min_starts), seed=seed, base=b,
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
    keys = [k for k, c in CANDIDATES.items() if not c.slow] if keys is None else list(keys)
    sim = paperdata.table2()["sim_pct"].to_numpy(float)
    fits: dict[str, calibrate.FitResult] = {}
    rows = []
    for k in keys:
        c = candidate(k)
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


def h0_profile(h0_m: Sequence[float], pset: ParameterSet | str = _params.DEFAULT_SET) -> pd.DataFrame:
    """The nonlinear Table 2 rows for several activation lengths ``h0`` of the rubber.

    Shows how the slack connector (Eq 21 as read) acts on each row: the rows with the largest
    relative stroke ``|z|`` go slack first.

    Parameters
    ----------
    h0_m : sequence of float
        Activation lengths (m), each in [0, L2].
    pset : ParameterSet or str
        Base set (default :data:`pneustudy.params.DEFAULT_SET`); rows driven as :data:`NONLINEAR`.

    Returns
    -------
    pandas.DataFrame
        One row per ``h0`` and Table 2 row: ``h0_mm, freq_hz, mass_kg, pressure_bar,
        paper_exp_pct, model_pct, err_vs_exp_pct, stroke_mm`` (largest ``|z|`` of the run).
    """
    base = calibrate.resolve_base(pset)
    t2 = paperdata.table2()
    out = []
    for h0 in h0_m:
        p0 = base.with_values({"rubber.h0": float(h0)}, note="h0 profile")
        for r in t2.itertuples(index=False):
            p = row_excitation(p0.operating_point(mass_kg=float(r.mass_kg), pressure_bar=float(r.pressure_bar)),
                                float(r.freq_hz))
            s = simulate.simulate(p, float(r.freq_hz), timeseries=False).summary
            out.append({"h0_mm": 1e3 * float(h0), "freq_hz": r.freq_hz, "mass_kg": r.mass_kg,
                        "pressure_bar": r.pressure_bar, "paper_exp_pct": r.exp_pct, "model_pct": s["T_pct"],
                        "err_vs_exp_pct": 100.0 * (s["T_pct"] / r.exp_pct - 1.0), "stroke_mm": s["stroke_mm"]})
    return pd.DataFrame(out)


#: Candidate of the first comparison whose fit is the set ``two_mass_phys`` (see the chapter "Reconciling Table 2").
ADOPTED = "two_mass_phys"
