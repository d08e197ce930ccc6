"""Table 2 study: the statistics of the model selection (fits, out-of-sample errors, gates, the rule); private.

Every candidate of :func:`~pneustudy.studies.table2.all_candidates` is fitted to the 11 experimental rows (log-ratio least squares,
:mod:`pneustudy.calibrate`) and then judged by

* **in-sample fit**: RSS, AICc, BIC, rows within 20 %;
* **leave-one-out** (LOO): each row in turn is removed, the candidate refitted on the other
  10 rows and the removed row predicted; ``loo_within20`` counts predictions within 20 %,
  ``loo_max_err_pct`` is the worst ``|prediction / measured - 1|``;
* **leave-one-frequency-out** (LOFO): the same with the rows of one frequency (3, 7, 10, 40,
  100 Hz) removed together;
* a **bootstrap** over rows (at least :data:`BOOT_DRAWS` draws) for the parameters'
  percentile intervals;
* **plausibility gates** (:func:`gates`), each code:

  ``loss_factor``
      the rubber's loss factor ``Im K_r / Re K_r`` (Eq 15, or the Zener element's) is at
      most :data:`LOSS_FACTOR_MAX` = 1 at every frequency of 1-100 Hz (elastomers: about
      0.05-1), with ``K_r`` the connector's own stiffness (Eq 17 elastic part + damping);
  ``ranges``
      every fitted value inside its stated physical range (:data:`RANGES`, which extends
      :data:`~pneustudy.studies.table2.PLAUSIBLE`);
  ``hypotheses``
      every free parameter that the paper does not describe (anything outside
      :data:`PAPER_UNKNOWNS`) is declared as a hypothesis with a falsifiable prediction
      (:data:`HYPOTHESES`);
  ``identifiable``
      each free parameter that is off its fitting bounds has a Jacobian standard error below
      its value; a parameter at a bound (within ``AT_BOUND_REL`` of its fitting range,
      in the fitting coordinates: the Jacobian there says nothing about the other side) or
      with a larger standard error needs a bounded profile likelihood instead: refitted with
      the parameter fixed on a grid over its fitting range, ``n/2 ln(RSS/n)`` rises by at
      least 1.92 (the 95 % chi-square(1) half-width) on both sides of the optimum within that
      range (a parameter on its bound has no side beyond it, so it fails);
  ``runnable``
      the rig is the toolbox's rig (:mod:`pneustudy.linear`, :mod:`pneustudy.simulate`,
      :mod:`pneustudy.active` run it from the parameter set alone), so that the chapters
      and controllers can run a set fitted with it; a model of the measurement on top of it (a
      sensor floor, the source sensor's drive path) is allowed (:data:`RUNNABLE`).

Every candidate gets the same effort: ``STARTS`` starts for its full-data fit and for every
LOO and LOFO refit (the table's ``n_starts``).

**The adoption rule** (:func:`adoption_rule`): among the candidates that pass every gate, the
score is the worse of the two out-of-sample worst errors, ``max(loo_max_err_pct,
lofo_max_err_pct)`` (:func:`score`); the candidate with the smallest score is adopted if no
other passing candidate scores within ``TIE_PCT`` of it. Scores within that tolerance are
a tie (:func:`ranking` reports it) and no single candidate is adopted; if none passes, nothing
is adopted. :func:`outcome` states the result in one sentence.

The stored table and its provenance are :mod:`pneustudy.studies.table2` (``candidates_table``);
re-exported there and by :mod:`pneustudy.studies.selection`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from ... import calibrate, mechanisms
from ...params import ParameterSet
from ._fitting import fit_candidate
from ._registry import HYPOTHESES, PAPER_UNKNOWNS, RANGES, RUNNABLE, Candidate, all_candidates

#: Largest admissible rubber loss factor over 1-100 Hz.
LOSS_FACTOR_MAX = 1.0
#: Frequencies (Hz) over which the loss factor gate is checked.
LOSS_BAND_HZ = np.geomspace(1.0, 100.0, 61)
#: Bootstrap draws per candidate.
BOOT_DRAWS = 200
#: Function evaluations allowed to each bootstrap and profile refit (from the full-data optimum).
REFIT_NFEV = 30
#: Rise of the profile negative log-likelihood that bounds a 95 % interval (chi-square(1)/2).
PROFILE_RISE = 1.92
#: A fitted value within this fraction of its fitting range (fitting coordinates: log10 for a
#: log-scaled parameter) from a bound is "at the bound" and goes to the profile test.
AT_BOUND_REL = 1e-3
#: Starts of every fit and refit of every candidate (the same budget for all; the ``*_nr*``
#: candidates needed 8: with 3, floor_nr_1s stopped at a local optimum, RSS 5.36, where 8 and
#: 16 starts find RSS 0.184).
STARTS = 8
#: Two out-of-sample scores (percentage points of the worst error) closer than this are a tie:
#: the worst error of every leading candidate sits on one row, and a difference of a couple
#: of points there is below what 11 rows of one rig resolve.
TIE_PCT = 2.0
#: The rule in one line (recorded with the stored table and in a set's ``[meta]``).
RULE_TEXT = (f"adoption_rule: among candidates passing every gate (a parameter at a bound profiled), the smallest "
             f"max(loo_max_err_pct, lofo_max_err_pct); scores within {TIE_PCT:g} points are a tie and adopt nothing")


def loss_factor_max(result: calibrate.FitResult, freq_hz: Sequence[float] | None = None) -> float:
    """Largest loss factor ``Im K_r / Re K_r`` of the connector over ``freq_hz`` (default 1-100 Hz).

    ``K_r`` is the rubber's own stiffness: ``k_x + b (j w)^a`` (Eq 12, 15; ``k_x`` of Eq 17 at
    the equilibrium height, 0 if slack), or ``k_x + k1 j w tau / (1 + j w tau)`` for a Zener
    rubber. A non-positive storage part counts as an infinite loss factor.

    Parameters
    ----------
    result : pneustudy.calibrate.FitResult
        A candidate's fit (a fitted ``rubber_eta100`` sets ``b``; a Zener rubber has ``b = 0``).
    freq_hz : sequence of float, optional
        Frequencies (Hz); default ``LOSS_BAND_HZ``.
    """
    p, ex = result.pset, result.extras
    if "rubber_eta100" in ex:
        p = mechanisms.with_eta(p, ex)
    zener = (ex["zener_k1"], ex["zener_tau"]) if "zener_k1" in ex and p.rubber.b == 0.0 else None
    f = LOSS_BAND_HZ if freq_hz is None else np.asarray(freq_hz, float)
    return float(np.max(mechanisms.connector_loss_factor(p, f, zener)))


def _nll(n: int, rss: float) -> float:
    return 0.5 * n * math.log(max(rss, 1e-300) / n)


def profile(cand: Candidate, result: calibrate.FitResult, key: str, *, points: int = 4,
            max_nfev: int = REFIT_NFEV) -> pd.DataFrame:
    """Profile likelihood of one free parameter: refit the others with it fixed on a grid.

    Parameters
    ----------
    cand : Candidate
    result : pneustudy.calibrate.FitResult
        The full-data fit of ``cand``.
    key : str
        One of ``result.free``.
    points : int
        Grid points on each side of the optimum (in the fitting coordinates, to the bounds).
    max_nfev : int
        Evaluations per refit.

    Returns
    -------
    pandas.DataFrame
        ``value``, ``nll`` (``n/2 ln(RSS/n)``), ``rise`` (above the optimum's); a grid value at
        which no refit is admissible (every start raises) is left out.
    """
    frees = calibrate.parse_free(cand.model, list(cand.free), cand.bounds)
    fr = next(f for f in frees if f.key == key)
    others = [f.key for f in frees if f.key != key]
    u_opt = fr.to_u(result.values[key])
    lo, hi = fr.to_u(fr.lo), fr.to_u(fr.hi)
    grid = np.concatenate([np.linspace(lo, u_opt, points + 1)[:-1], np.linspace(u_opt, hi, points + 1)[1:]])
    rows = result.rows[["freq_hz", "mass_kg", "pressure_bar", "target_pct"]]
    nll0 = _nll(result.n, result.rss)
    out = []
    for u in grid:
        v = fr.to_x(u)
        base, ex = _fixed(result, key, v)
        if others:
            try:
                r = calibrate.fit(rows, others, {k: b for k, b in cand.bounds.items() if k in others}, cand.model,
                                  starts=1, base=base, extras=ex, max_nfev=max_nfev)
            except (RuntimeError, ValueError):  # no admissible refit at this value: leave the point out
                continue
            rss = r.rss
        else:
            T = calibrate.predict_pct(base, rows, cand.model, ex) / rows["target_pct"].to_numpy(float)
            rss = float(np.sum(np.log(T) ** 2))
        out.append({"value": v, "nll": _nll(result.n, rss), "rise": _nll(result.n, rss) - nll0})
    return pd.DataFrame(out)


def _fixed(result: calibrate.FitResult, key: str, value: float) -> tuple[ParameterSet, dict]:
    ex = dict(result.extras)
    base = result.pset
    if key in ex:
        ex[key] = value
    else:
        base = base.with_values({key: value}, source="calibrated", note="profile")
    return base, ex


def at_bound(cand: Candidate, values: Mapping[str, float]) -> list[str]:
    """Free parameters of ``cand`` whose fitted value sits at a fitting bound.

    At a bound means within ``AT_BOUND_REL`` of the fitting range from ``lo`` or ``hi``,
    in the fitting coordinates (log10 for a log-scaled parameter).

    Parameters
    ----------
    cand : Candidate
    values : mapping
        Fitted value (SI) of every free parameter (``FitResult.values``).

    Returns
    -------
    list of str
        The keys, in the candidate's order.
    """
    out = []
    for fr in calibrate.parse_free(cand.model, list(cand.free), cand.bounds):
        if fr.key not in values:
            continue
        u, lo, hi = fr.to_u(float(values[fr.key])), fr.to_u(fr.lo), fr.to_u(fr.hi)
        tol = AT_BOUND_REL * (hi - lo)
        if u - lo <= tol or hi - u <= tol:
            out.append(fr.key)
    return out


def gates(key: str, cand: Candidate, result: calibrate.FitResult, *, with_profile: bool = True
          ) -> dict[str, Any]:
    """The plausibility gates of the module doc for one fitted candidate.

    Parameters
    ----------
    key : str
        Candidate key.
    cand : Candidate
    result : pneustudy.calibrate.FitResult
        Its full-data fit.
    with_profile : bool
        Compute the profile likelihood of parameters at a bound (:func:`at_bound`) or whose
        standard error is not below their value (only when every other gate passes: otherwise
        the candidate fails anyway, and the identifiability gate names them alone).

    Returns
    -------
    dict
        ``loss_factor`` (the maximum), ``gate_loss``, ``gate_ranges``, ``gate_hypotheses``,
        ``gate_identifiable``, ``gate_runnable`` (bools), ``gates_ok`` and ``why`` (one line per
        failure), ``hypotheses`` (the declared elements), ``at_bound`` (the parameters at a
        bound, comma-separated) and ``profile_ok`` (True/False when a profile was computed,
        None when none was needed or another gate fails).
    """
    why = []
    eta = loss_factor_max(result)
    g_loss = eta <= LOSS_FACTOR_MAX
    if not g_loss:
        why.append(f"rubber loss factor up to {eta:.3g} > {LOSS_FACTOR_MAX:g} over 1-100 Hz")
    g_rng = True
    for k, v in result.values.items():
        if k in RANGES:
            lo, hi, reason = RANGES[k]
            if not lo <= v <= hi:
                g_rng = False
                why.append(f"{k} = {v:.4g} outside [{lo:g}, {hi:g}] ({reason})")
    hyp = [k for k in cand.free if k not in PAPER_UNKNOWNS]
    undeclared = [k for k in hyp if k not in HYPOTHESES]
    g_hyp = not undeclared
    if undeclared:
        why.append("undeclared hypothesis: " + ", ".join(undeclared))
    g_run = key in RUNNABLE
    if not g_run:
        why.append("not the toolbox's rig (linear/simulate/active cannot run it from a parameter set)")
    g_id, checked, prof_ok = True, "stderr", None
    bound = at_bound(cand, result.values)
    big = [k for k in result.free
           if not (math.isfinite(result.stderr[k]) and result.stderr[k] < abs(result.values[k]))]
    weak = [k for k in result.free if k in bound or k in big]
    others_ok = g_loss and g_rng and g_hyp and g_run
    if weak and with_profile and others_ok:
        checked, prof_ok = "profile", True
        for k in weak:
            prof = profile(cand, result, k)
            v0 = result.values[k]
            left = prof[prof["value"] < v0]["rise"]
            right = prof[prof["value"] > v0]["rise"]
            if not (len(left) and len(right) and left.max() >= PROFILE_RISE and right.max() >= PROFILE_RISE):
                g_id = prof_ok = False
                rise = [f"{x.max():.3g}" if len(x) else "none" for x in (left, right)]
                why.append(f"{k}: " + ("at its fitting bound" if k in bound else
                                       f"standard error {result.stderr[k]:.3g} >= value {v0:.3g}")
                           + f" and the profile likelihood is not bounded within the fitting range (largest rise "
                           f"below / above the optimum {rise[0]} / {rise[1]}, needed {PROFILE_RISE:g})")
    elif weak:
        g_id = False
        parts = []
        if bound:
            parts.append("at a fitting bound: " + ", ".join(bound))
        if [k for k in big if k not in bound]:
            parts.append("standard error >= value for " + ", ".join(k for k in big if k not in bound))
        why.append("; ".join(parts)
                   + (" (profile likelihood not computed: another gate fails)" if with_profile else ""))
    ok = bool(g_loss and g_rng and g_hyp and g_id and g_run)
    return {"loss_factor": eta, "gate_loss": bool(g_loss), "gate_ranges": bool(g_rng),
            "gate_hypotheses": bool(g_hyp), "gate_identifiable": bool(g_id), "gate_runnable": bool(g_run),
            "gates_ok": ok, "identifiable_by": checked, "why": "; ".join(why), "hypotheses": ", ".join(hyp),
            "at_bound": ", ".join(bound), "profile_ok": prof_ok}


def _refit_predict(cand: Candidate, result: calibrate.FitResult, keep: np.ndarray, *, starts: int = 6,
                   seed: int = 0, max_nfev: int = 2000) -> np.ndarray:
    """Refit on rows ``keep`` with the candidate's own procedure and predict every row (%).

    The refit repeats the full-data fit exactly (same base set, same ``starts`` and seed), never
    starting from the full-data optimum, which would leak the removed rows into the refit.
    """
    rows = result.rows[["freq_hz", "mass_kg", "pressure_bar", "target_pct"]]
    sub = rows[keep].reset_index(drop=True)
    r = fit_candidate(cand, sub, starts=starts, seed=seed, max_nfev=max_nfev)
    return calibrate.predict_pct(r.pset, rows, cand.model, r.extras)


def loo(cand: Candidate, result: calibrate.FitResult, **kw) -> np.ndarray:
    """Leave-one-out prediction errors (%), one per row: refit without the row, predict it.

    Parameters
    ----------
    cand : Candidate
    result : pneustudy.calibrate.FitResult
        The full-data fit (start of every refit).
    **kw
        ``starts``, ``seed``, ``max_nfev`` of the refits.

    Returns
    -------
    numpy.ndarray
        ``100 (predicted / measured - 1)`` per row.
    """
    n = result.n
    y = result.rows["target_pct"].to_numpy(float)
    err = np.empty(n)
    for i in range(n):
        keep = np.ones(n, bool)
        keep[i] = False
        err[i] = 100 * (_refit_predict(cand, result, keep, **kw)[i] / y[i] - 1)
    return err


def lofo(cand: Candidate, result: calibrate.FitResult, **kw) -> np.ndarray:
    """Leave-one-frequency-out prediction errors (%): refit without all rows of a frequency.

    Parameters
    ----------
    cand : Candidate
    result : pneustudy.calibrate.FitResult
    **kw
        As :func:`loo`.

    Returns
    -------
    numpy.ndarray
        Per row.
    """
    f = result.rows["freq_hz"].to_numpy(float)
    y = result.rows["target_pct"].to_numpy(float)
    err = np.empty(len(f))
    for fi in np.unique(f):
        out = f == fi
        pred = _refit_predict(cand, result, ~out, **kw)
        err[out] = 100 * (pred[out] / y[out] - 1)
    return err


def score(table: pd.DataFrame) -> pd.Series:
    """The rule's out-of-sample score (%): the worse of ``loo_max_err_pct`` and ``lofo_max_err_pct``.

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``loo_max_err_pct`` and (if present) ``lofo_max_err_pct``.

    Returns
    -------
    pandas.Series
    """
    loo_ = table["loo_max_err_pct"].astype(float)
    if "lofo_max_err_pct" not in table:
        return loo_
    return np.maximum(loo_, table["lofo_max_err_pct"].astype(float))


def ranking(table: pd.DataFrame, tie_pct: float = TIE_PCT) -> pd.DataFrame:
    """The candidates passing every gate, ranked by :func:`score`, with the ties marked.

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``candidate``, ``gates_ok``, ``loo_max_err_pct`` (and ``lofo_max_err_pct``),
        ``n_params``, ``aicc``.
    tie_pct : float
        Tie tolerance (percentage points of the score), default ``TIE_PCT``.

    Returns
    -------
    pandas.DataFrame
        ``candidate``, ``score_pct``, ``n_params``, ``aicc`` and ``tied_with_best`` (score
        within ``tie_pct`` of the best), best first; empty when none passes.
    """
    ok = table[table["gates_ok"].astype(bool)]
    out = pd.DataFrame({"candidate": ok["candidate"].astype(str), "score_pct": score(ok),
                        "n_params": ok["n_params"], "aicc": ok["aicc"]})
    out = out.sort_values(["score_pct", "n_params", "aicc"], kind="stable").reset_index(drop=True)
    out["tied_with_best"] = out["score_pct"] - (out["score_pct"].iloc[0] if len(out) else 0.0) <= tie_pct
    return out


def adoption_rule(table: pd.DataFrame, tie_pct: float = TIE_PCT) -> str | None:
    """The candidate to adopt (str), the best :func:`score` among those with ``gates_ok``, if alone.

    ``None`` when no candidate passes every gate, or when another passing candidate scores
    within ``tie_pct`` of the best (a tie: :func:`ranking` names the tied ones).

    Parameters
    ----------
    table, tie_pct
        As :func:`ranking`.
    """
    r = ranking(table, tie_pct)
    if r.empty or int(r["tied_with_best"].sum()) > 1:
        return None
    return str(r.iloc[0]["candidate"])


def outcome(table: pd.DataFrame, tie_pct: float = TIE_PCT) -> str:
    """The rule's result in one sentence (Markdown), as computed from ``table``.

    Parameters
    ----------
    table : pandas.DataFrame
        The candidates table.
    tie_pct : float
        Tie tolerance (percentage points).

    Returns
    -------
    str
    """
    r = ranking(table, tie_pct)
    if r.empty:
        return (f"No candidate of the {len(table)} passes every gate: no single candidate is adopted.")
    tied = r[r["tied_with_best"]]
    names = ", ".join(f"`{c}` ({v:.1f} %)" for c, v in zip(tied["candidate"], tied["score_pct"]))
    if len(tied) > 1:
        return (f"{len(r)} of the {len(table)} candidates pass every gate and the best scores tie within "
                f"{tie_pct:g} points ({names}): no single candidate is adopted.")
    return (f"{len(r)} of the {len(table)} candidates pass every gate; the rule adopts {names}, the next "
            + (f"scoring {r['score_pct'].iloc[1]:.1f} %." if len(r) > 1 else "candidate failing a gate."))


@dataclass
class Evaluation:
    """Everything computed for one candidate (:func:`evaluate`).

    Attributes
    ----------
    key : str
        Candidate key.
    result : pneustudy.calibrate.FitResult
        The full-data fit (with its bootstrap, if run).
    loo_err, lofo_err : numpy.ndarray
        Leave-one-out and leave-one-frequency-out prediction errors (%), per row.
    gates : dict
        Output of :func:`gates`.
    n_starts : int
        Starts of the full-data fit and of every refit.
    """

    key: str
    result: calibrate.FitResult
    loo_err: np.ndarray
    lofo_err: np.ndarray
    gates: dict[str, Any]
    n_starts: int = 0

    def row(self) -> dict[str, Any]:
        """One row of the candidates table (all columns, CLI ones first)."""
        r, g = self.result, self.gates
        out = {"candidate": self.key, "n_params": r.k, "n_starts": int(self.n_starts),
               "loo_lofo_starts": int(self.n_starts), "rss": r.rss, "aicc": r.aicc, "bic": r.bic,
               "in_sample_within20": r.count_within(20),
               "loo_within20": int(np.sum(np.abs(self.loo_err) <= 20 + 1e-9)),
               "loo_max_err_pct": float(np.max(np.abs(self.loo_err))),
               "lofo_within20": int(np.sum(np.abs(self.lofo_err) <= 20 + 1e-9)),
               "lofo_max_err_pct": float(np.max(np.abs(self.lofo_err))),
               "at_bound": g["at_bound"], "profile_ok": g["profile_ok"],
               "gates_ok": g["gates_ok"], "adopted": False,
               "aic": r.aic, "in_sample_max_err_pct": r.max_abs_err_pct,
               **{k: v for k, v in g.items() if k not in ("gates_ok", "at_bound", "profile_ok")},
               "values": json.dumps({k: float(v) for k, v in r.values.items()}),
               "stderr": json.dumps({k: float(v) for k, v in r.stderr.items()}),
               "loo_err_pct": json.dumps([round(float(e), 4) for e in self.loo_err]),
               "lofo_err_pct": json.dumps([round(float(e), 4) for e in self.lofo_err]),
               "model_pct": json.dumps([round(float(e), 6) for e in r.rows["model_pct"]])}
        if r.boot is not None and len(r.boot):
            out["boot_draws"] = int(len(r.boot))
            out["boot_2.5"] = json.dumps({k: float(np.percentile(r.boot[k], 2.5)) for k in r.free})
            out["boot_97.5"] = json.dumps({k: float(np.percentile(r.boot[k], 97.5)) for k in r.free})
        return out


def evaluate(key: str, cand: Candidate | None = None, *, starts: int = STARTS, seed: int = 0,
             bootstrap: int = BOOT_DRAWS, with_profile: bool = True, boot_always: bool = False) -> Evaluation:
    """Fit one candidate to the experimental column and compute its LOO, LOFO and gates.

    Parameters
    ----------
    key : str
        Candidate key of :func:`all_candidates`.
    cand : Candidate, optional
        The candidate (default looked up by ``key``).
    starts, seed : int
        Starts of the full-data fit and of every refit (default ``STARTS``; at least the
        candidate's ``min_starts``), and their seed.
    bootstrap : int
        Bootstrap draws (0: none), run for candidates that pass every gate (or all, with
        ``boot_always``).
    with_profile : bool
        Profile likelihood in the identifiability gate.
    boot_always : bool
        Bootstrap even a candidate that fails a gate.

    Returns
    -------
    Evaluation
    """
    c = all_candidates()[key] if cand is None else cand
    starts = max(starts, c.min_starts)
    res = fit_candidate(c, "exp", starts=starts, seed=seed)
    g = gates(key, c, res, with_profile=with_profile)
    if bootstrap and (g["gates_ok"] or boot_always):  # each refit gets min(max_nfev, BOOT_NFEV) = REFIT_NFEV
        rows = res.rows[["freq_hz", "mass_kg", "pressure_bar", "target_pct"]]
        res.boot = calibrate.fit(rows, list(c.free), c.bounds, c.model, starts=1, seed=seed, base=res.pset,
                                 extras=res.extras, bootstrap=bootstrap, max_nfev=REFIT_NFEV).boot
    return Evaluation(key, res, loo(c, res, starts=starts, seed=seed), lofo(c, res, starts=starts, seed=seed), g,
                      starts)



def protocol_of(key: str) -> str:
    """The protocol a candidate is fitted under (its registry entry): ``'paper'`` or ``'steady'``.

    Parameters
    ----------
    key : str
        Candidate key (an unregistered key: ``'paper'`` if it ends in ``_1s``).
    """
    c = all_candidates().get(key)
    return c.protocol if c is not None else ("paper" if key.endswith("_1s") else "steady")
