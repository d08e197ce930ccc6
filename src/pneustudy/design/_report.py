"""Reporting optima: the nonlinear check of :func:`confirm` and the table of :func:`results_frame`."""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from . import COLUMNS, DETAIL_COLUMNS, N_BAND, VARIABLES
from ._constraints import band_grid
from ._evaluate import design_params, linear_transmissibility, paper_design
from ._optimise import DesignResult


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

    from .. import simulate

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