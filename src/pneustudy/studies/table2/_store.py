"""Table 2 study: the stored candidates table (CSV cache and its provenance) and its recomputation; private.

The full computation takes minutes (every candidate refitted 11 + 5 + 200 times): its result
is ``STORE`` (CSV), with the command that regenerates it, the settings, and per candidate
when, at which commit, with how many starts and under which gates it was computed in
``STORE_META``. :func:`candidates_table` reads it, or recomputes with ``recompute=True``;
:func:`update_store` recomputes some candidates and merges them, :func:`screen_store` refits and
re-gates some while keeping their stored LOO and LOFO. Re-exported by
:mod:`pneustudy.studies.table2` and :mod:`pneustudy.studies.selection`.
"""

from __future__ import annotations

import json
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from ...params import DATA_DIR
from ._fitting import fit_candidate
from ._registry import all_candidates
from ._stats import (AT_BOUND_REL, BOOT_DRAWS, REFIT_NFEV, RULE_TEXT, STARTS, TIE_PCT, Evaluation, adoption_rule,
                     at_bound, evaluate, gates)

#: Stored result of :func:`compute_table` (CSV, one row per candidate).
STORE = DATA_DIR / "candidates" / "table2_candidates.csv"
#: Provenance of ``STORE`` (JSON: the command that regenerates it, settings, git commit, time).
STORE_META = DATA_DIR / "candidates" / "table2_candidates.json"

#: Columns of ``pneustudy table2 --candidates`` (fixed).
CLI_COLUMNS = ["candidate", "n_params", "n_starts", "loo_lofo_starts", "rss", "aicc", "bic", "in_sample_within20", "loo_within20",
               "loo_max_err_pct", "lofo_within20", "lofo_max_err_pct", "at_bound", "profile_ok", "gates_ok",
               "adopted"]


def recompute_command(keys: Sequence[str] | None = None) -> str:
    """The command that regenerates ``STORE`` (all candidates, or only ``keys``).

    Parameters
    ----------
    keys : sequence of str, optional
        The candidates recomputed (default all).
    """
    return "pneustudy table2 --candidates --recompute" + (f" --only {','.join(keys)}" if keys else "")


#: Version of the gates and the rule a stored row was computed with: ``uniform`` is this
#: module's (at-bound parameters profiled, one start budget, LOFO in the score).
GATES_VERSION = "uniform"


def _evaluate_row(args: tuple) -> dict[str, Any]:
    """Worker of :func:`compute_table` (top level so that it pickles); with a cache folder, a
    finished candidate is written there and read back instead of recomputed."""
    key, starts, seed, bootstrap, boot_always, cache = args
    import time
    from pathlib import Path

    tag = f"{key}_s{starts}_seed{seed}_b{bootstrap}_{int(boot_always)}_n{REFIT_NFEV}_{GATES_VERSION}.json"
    if cache is not None and (Path(cache) / tag).exists():
        return json.loads((Path(cache) / tag).read_text())
    t0 = time.perf_counter()
    row = evaluate(key, starts=starts, seed=seed, bootstrap=bootstrap, boot_always=boot_always).row()
    row["seconds"] = time.perf_counter() - t0
    row = {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}
    if cache is not None:
        Path(cache).mkdir(parents=True, exist_ok=True)
        (Path(cache) / tag).write_text(json.dumps(row))
    return row


def compute_table(keys: Sequence[str] | None = None, *, starts: int = STARTS, seed: int = 0,
                  bootstrap: int = BOOT_DRAWS, boot_also: Sequence[str] = ("two_mass_phys",),
                  n_jobs: int = 2, progress: bool = False, cache: str | None = None) -> pd.DataFrame:
    """Evaluate every candidate and apply :func:`adoption_rule`.

    Parameters
    ----------
    keys : sequence of str, optional
        Candidates (default all of :func:`all_candidates`).
    starts, seed, bootstrap : int
        As :func:`evaluate`.
    boot_also : sequence of str
        Candidates bootstrapped even if they fail a gate (default the default set's own candidate).
    n_jobs : int
        Worker processes (one candidate each at a time); 1 runs in this process.
    progress : bool
        Print one line per candidate on stderr.
    cache : str, optional
        Folder where each finished candidate is kept (a rerun after an interruption reads them
        instead of refitting); default none.

    Returns
    -------
    pandas.DataFrame
        One row per candidate in the order of ``keys``, ``CLI_COLUMNS`` first, then the
        gate details, LOFO, fitted values, standard errors, bootstrap percentiles and per-row
        errors (JSON), and the compute time.
    """
    import sys

    cands = all_candidates()
    keys = list(cands) if keys is None else list(keys)
    for k in keys:
        if k not in cands:
            raise ValueError(f"keys: candidate {k!r} is unknown; allowed: {', '.join(cands)}")
    jobs = [(k, starts, seed, bootstrap, k in boot_also, cache) for k in keys]
    rows: dict[str, dict] = {}
    if n_jobs <= 1:
        for job in jobs:
            rows[job[0]] = _evaluate_row(job)
            if progress:
                print(f"candidates: {job[0]} done in {rows[job[0]]['seconds']:.0f} s", file=sys.stderr, flush=True)
    else:
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=n_jobs) as pool:
            futs = {pool.submit(_evaluate_row, job): job[0] for job in jobs}
            for fut in as_completed(futs):
                rows[futs[fut]] = fut.result()
                if progress:
                    print(f"candidates: {futs[fut]} done in {rows[futs[fut]]['seconds']:.0f} s", file=sys.stderr,
                          flush=True)
    df = pd.DataFrame([rows[k] for k in keys])
    winner = adoption_rule(df)
    df["adopted"] = df["candidate"] == winner
    return df


def _git_commit() -> str:
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=DATA_DIR, capture_output=True, text=True,
                              check=False).stdout.strip()
    except OSError:  # pragma: no cover
        return ""


def _now() -> str:
    import datetime

    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M")


def _write_store(df: pd.DataFrame, settings: Mapping[str, Any], per: Mapping[str, Any] | None = None,
           command: str | None = None) -> None:
    from ...io import write_atomic

    STORE.parent.mkdir(parents=True, exist_ok=True)
    commit, now = _git_commit(), _now()
    if per is None:
        per = {k: {"computed_utc": now, "git_commit": commit, "n_starts": int(n), "gates": GATES_VERSION}
               for k, n in zip(df["candidate"], df["n_starts"])}
    # the starts of the LOO/LOFO refits, beside n_starts (those of the full-data fit and gates)
    df = df.drop(columns=[c for c in ("loo_lofo_starts",) if c in df.columns])
    at = list(df.columns).index("n_starts") + 1 if "n_starts" in df.columns else len(df.columns)
    df.insert(at, "loo_lofo_starts", [int(per.get(k, {}).get("loo_lofo_starts", per.get(k, {}).get("n_starts", 0)))
                                      for k in df["candidate"]])
    write_atomic(STORE, df.to_csv(index=False, float_format="%.10g"))
    stale = [k for k, v in per.items() if v.get("gates") != GATES_VERSION or int(v.get("n_starts", 0)) < STARTS
             or int(v.get("loo_lofo_starts", STARTS)) < STARTS]
    meta = {"command": command or recompute_command(), "settings": dict(settings), "git_commit": commit,
            "computed_utc": now,
            "target": "Table 2 experimental column (data/paper/table2.csv), log-ratio least squares",
            "rule": RULE_TEXT, "stale": stale, "candidates": dict(per)}
    write_atomic(STORE_META, json.dumps(meta, indent=1) + "\n")


def _restale(row: dict[str, Any], old_meta: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """A stored row computed before :data:`GATES_VERSION`, with the columns the uniform gates add
    (``n_starts`` from its settings, ``at_bound`` from its fitted values) and its identifiability
    gate failed if a parameter sits at a bound that no profile test cleared; and its provenance."""
    key = str(row["candidate"])
    per = dict((old_meta.get("candidates") or {}).get(key, {}))
    if per.get("gates") == GATES_VERSION:
        row = dict(row)
        row["loo_lofo_starts"] = int(per.get("loo_lofo_starts", per.get("n_starts", 0)))
        return row, per
    settings = old_meta.get("settings", {})
    c = all_candidates()[key]
    if "n_starts" in per:       # re-gated already: its own record
        n = int(per["n_starts"])
    else:
        n = max(int(settings.get("starts", 3)), int((settings.get("min_starts") or {}).get(key, c.min_starts)))
    row = dict(row)
    row["n_starts"] = n
    row["loo_lofo_starts"] = n
    bound = at_bound(c, json.loads(row["values"]))
    row["at_bound"] = ", ".join(bound)
    row["profile_ok"] = None
    if bound:
        row["gate_identifiable"] = False
        row["gates_ok"] = False
        row["why"] = "; ".join(x for x in (str(row.get("why") or ""), "at a fitting bound: " + ", ".join(bound)
                               + " (profile likelihood not computed in this stored row)") if x and x != "nan")
    per = {"computed_utc": per.get("computed_utc", old_meta.get("computed_utc", "?")),
           "git_commit": per.get("git_commit", old_meta.get("git_commit", "?")),
           "n_starts": n, "gates": "before the uniform gates (at-bound parameters not profiled; the rule on LOO alone)"}
    return row, per


def _read_meta() -> dict[str, Any]:
    return json.loads(STORE_META.read_text()) if STORE_META.exists() else {}


def _stored_rows(old_meta: Mapping[str, Any]) -> tuple[dict[str, dict], dict[str, dict]]:
    """The stored rows of the registered candidates and their provenance (:func:`_restale`)."""
    rows: dict[str, dict] = {}
    per: dict[str, dict] = {}
    cands = all_candidates()
    for r in pd.read_csv(STORE, keep_default_na=False, na_values=[""]).to_dict("records"):
        if str(r["candidate"]) in cands:
            rows[str(r["candidate"])], per[str(r["candidate"])] = _restale(r, old_meta)
    return rows, per


def stale_keys() -> list[str]:
    """The stored rows computed with fewer starts or older gates (``STORE_META``'s ``stale``).

    Returns
    -------
    list of str
    """
    return list(_read_meta().get("stale") or [])


def screen_store(keys: Sequence[str], *, starts: int = STARTS, seed: int = 0, progress: bool = True) -> pd.DataFrame:
    """Refit stored candidates with ``starts`` starts and re-apply the gates, keeping their LOO and LOFO.

    A candidate that fails a gate on its full-data fit cannot be adopted whatever its
    out-of-sample errors, so this decides the rule's outcome for a fraction of the cost of
    :func:`update_store` (one fit and the profiles instead of 17 refits). Each row gets the
    new fit's values, RSS, information criteria and gates, ``n_starts`` = ``starts``; its LOO
    and LOFO columns are kept from the stored row, and ``STORE_META`` records, per
    candidate, with how many starts those were computed (``loo_lofo_starts``): a row whose
    LOO and LOFO used fewer starts than ``STARTS`` stays listed as stale. The store is
    written after every candidate.

    Parameters
    ----------
    keys : sequence of str
        Stored candidates to screen.
    starts, seed : int
        Starts of the full-data fit and the seed.
    progress : bool
        One line per candidate on stderr.

    Returns
    -------
    pandas.DataFrame
        The stored table after the last candidate.
    """
    import sys
    import time

    cands = all_candidates()
    for k in keys:
        if k not in cands:
            raise ValueError(f"keys: candidate {k!r} is unknown; allowed: {', '.join(cands)}")
    df = None
    for k in keys:
        old_meta = _read_meta()
        rows, per = _stored_rows(old_meta)
        if k not in rows:
            raise ValueError(f"keys: candidate {k!r} is not in the stored table; recompute it with update_store")
        t0 = time.perf_counter()
        c = cands[k]
        n = max(starts, c.min_starts)
        res = fit_candidate(c, "exp", starts=n, seed=seed)
        g = gates(k, c, res)
        old = rows[k]
        loo_starts = int(per[k].get("loo_lofo_starts", per[k].get("n_starts", old.get("n_starts", 0))))
        ev = Evaluation(k, res, np.array(json.loads(old["loo_err_pct"])), np.array(json.loads(old["lofo_err_pct"])), g, n)
        new = ev.row()
        new = {kk: (v.item() if hasattr(v, "item") else v) for kk, v in new.items()}
        for kk in ("loo_within20", "loo_max_err_pct", "lofo_within20", "lofo_max_err_pct", "loo_err_pct",
                   "lofo_err_pct"):
            new[kk] = old[kk]           # kept exactly as stored
        new["seconds"] = time.perf_counter() - t0
        new["loo_lofo_starts"] = loo_starts
        rows[k] = new
        per[k] = {"computed_utc": _now(), "git_commit": _git_commit(), "n_starts": n, "gates": GATES_VERSION,
                  "loo_lofo_starts": loo_starts,
                  "loo_lofo_computed_utc": per[k].get("loo_lofo_computed_utc", per[k].get("computed_utc", "?"))}
        order = [kk for kk in cands if kk in rows]
        df = pd.DataFrame([rows[kk] for kk in order])
        df = df[CLI_COLUMNS + [cc for cc in df.columns if cc not in CLI_COLUMNS]]
        winner = adoption_rule(df)
        df["adopted"] = df["candidate"] == winner
        settings = dict(old_meta.get("settings", {}))
        _write_store(df, settings, {kk: per[kk] for kk in order},
               f"python -c 'from pneustudy.studies import selection; selection.screen_store({json.dumps(list(keys))})'")
        if progress:
            print(f"screen: {k} refitted with {n} starts in {new['seconds']:.0f} s: gates "
                  f"{'pass' if g['gates_ok'] else 'fail'}; rss {res.rss:.4g} (stored {old['rss']:.4g})",
                  file=sys.stderr, flush=True)
    return df


def update_store(keys: Sequence[str], *, starts: int = STARTS, seed: int = 0, bootstrap: int = BOOT_DRAWS,
                 n_jobs: int = 2, progress: bool = True, cache: str | None = None) -> pd.DataFrame:
    """Recompute the candidates ``keys`` and merge them into ``STORE``; reapply the rule.

    The other stored rows are kept as they were computed, with ``n_starts`` and ``at_bound``
    added from their own settings and values (a row with a parameter at a bound and no profile
    test fails the identifiability gate); ``STORE_META`` records, per candidate, when, at
    which commit, with how many starts and under which gates it was computed, and lists the
    stale ones (fewer starts than ``STARTS``, or older gates).

    Parameters
    ----------
    keys : sequence of str
        Candidates to recompute.
    starts, seed, bootstrap, n_jobs, progress, cache
        As :func:`compute_table`.

    Returns
    -------
    pandas.DataFrame
        The merged table (every candidate of :func:`all_candidates` that is stored or recomputed).
    """
    keys = list(keys)
    new = (compute_table(keys, starts=starts, seed=seed, bootstrap=bootstrap, n_jobs=n_jobs, progress=progress,
                         cache=cache) if keys else pd.DataFrame({"candidate": []}))
    old_meta = _read_meta()
    rows, per = _stored_rows(old_meta) if STORE.exists() else ({}, {})
    commit, now = _git_commit(), _now()
    for r in new.to_dict("records"):
        rows[r["candidate"]] = r
        per[r["candidate"]] = {"computed_utc": now, "git_commit": commit, "n_starts": int(r["n_starts"]),
                               "gates": GATES_VERSION}
    order = [k for k in all_candidates() if k in rows]
    df = pd.DataFrame([rows[k] for k in order])
    df = df[CLI_COLUMNS + [c for c in df.columns if c not in CLI_COLUMNS]]
    winner = adoption_rule(df)
    df["adopted"] = df["candidate"] == winner
    settings = {"starts": starts, "seed": seed, "bootstrap": bootstrap, "refit_nfev": REFIT_NFEV,
                "tie_pct": TIE_PCT, "at_bound_rel": AT_BOUND_REL}
    _write_store(df, settings, {k: per[k] for k in order}, recompute_command(keys))
    return df


def candidates_table(recompute: bool = False, *, store: bool = True, **kw) -> tuple[pd.DataFrame, str]:
    """The candidates table, read from ``STORE`` or recomputed.

    Parameters
    ----------
    recompute : bool
        Run :func:`compute_table` (minutes) instead of reading the stored result.
    store : bool
        With ``recompute``, write the result to ``STORE`` (and its provenance).
    **kw
        Passed to :func:`compute_table`.

    Returns
    -------
    (pandas.DataFrame, str)
        The table and one line saying whether it was recomputed or read (with the stored
        provenance).
    """
    if recompute:
        settings = {"starts": kw.get("starts", STARTS), "seed": kw.get("seed", 0),
                    "bootstrap": kw.get("bootstrap", BOOT_DRAWS), "refit_nfev": REFIT_NFEV,
                    "tie_pct": TIE_PCT, "at_bound_rel": AT_BOUND_REL}
        kw.setdefault("progress", True)
        if kw.get("keys") is not None and store:
            df = update_store(**kw)
            return df, f"candidates: recomputed {len(kw['keys'])} candidates, merged into {STORE.name}"
        df = compute_table(**kw)
        if store:
            _write_store(df, settings)
        return df, f"candidates: recomputed ({len(df)} candidates)" + (f", stored in {STORE.name}" if store else "")
    if not STORE.exists():
        raise ValueError(f"candidates: no stored result {STORE}; run `{recompute_command()}`")
    df = pd.read_csv(STORE, keep_default_na=False, na_values=[""])
    meta = _read_meta()
    # the commit stays in the metadata file for provenance; the book speaks of the study, not of its history
    stale = meta.get("stale") or []
    return df, (f"candidates: read from data/candidates/{STORE.name} (computed {meta.get('computed_utc', '?')}"
                + (f"; {len(stale)} stale rows, computed with fewer starts or older gates: {', '.join(stale)}"
                   if stale else "")
                + f"; `{recompute_command()}` recomputes)")

