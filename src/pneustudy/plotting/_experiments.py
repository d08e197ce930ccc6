"""The figures of the measurements: traces, parity of model and measurement, the paper against ours, residuals."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from . import LABELS, MODEL_STYLE, PAPER_STYLE, SOURCE_STYLE
from ._common import dissolve, num, parity_axes, plain_log_ticks, thin, wrap


# --------------------------------------------------------------------------------------------
# Experiments (Fig 14-15, Table 2)


def fig_experiment_traces(traces: pd.DataFrame, freq_hz: float, *, window_s: float | None = None,
                          paper: pd.DataFrame | None = None) -> Figure:
    """Fig 14 (40 Hz) or Fig 15 (100 Hz): simulated source and platform velocity.

    One panel per case, rows the payloads (the paper's (a) 10 kg and (b) 50 kg), columns
    the pressures, so that traces that nearly coincide do not hide each other; the source on
    the same velocity axis, the paper's measured peak platform velocity as dotted lines.

    Parameters
    ----------
    traces : DataFrame
        ``t, vi, v0, freq_hz, mass_kg, pressure_bar`` (one model).
    freq_hz : float
        40 or 100 (any frequency in ``traces``).
    window_s : float, optional
        Show only the last ``window_s`` seconds.
    paper : DataFrame, optional
        :func:`pneustudy.paperdata.experiments` rows; the paper's peak velocities are drawn as
        dotted horizontal lines (+-).
    """
    d = traces[np.isclose(traces["freq_hz"], freq_hz)]
    masses = dissolve(d["mass_kg"])
    pressures = dissolve(d["pressure_bar"])
    # runs last differently long (each until steady): with a window, every panel's time axis is
    # the time before the end of its run, so the shared axis fits every run
    fig, axes = plt.subplots(len(masses), len(pressures), figsize=(4.0 * len(pressures), 2.8 * len(masses)),
                             constrained_layout=True, squeeze=False, sharex=window_s is not None, sharey=True)
    for j, m in enumerate(masses):
        for k, pb in enumerate(pressures):
            ax = axes[j, k]
            dm = d[(d["mass_kg"] == m) & (d["pressure_bar"] == pb)]
            if dm.empty:
                ax.set_visible(False)
                continue
            end = float(dm["t"].max())
            if window_s is not None:
                dm = dm[dm["t"] >= end - window_s]
            dd = thin(dm)
            tt = dd["t"] - end if window_s is not None else dd["t"]
            ax.plot(tt, dd["vi"], label="source", **SOURCE_STYLE)
            ax.plot(tt, dd["v0"], lw=1.1, color="C0", label="platform (simulated)")
            if paper is not None:
                row = paper[np.isclose(paper["freq_hz"], freq_hz) & np.isclose(paper["mass_kg"], m)
                            & np.isclose(paper["pressure_bar"], pb)]
                if len(row):
                    v = float(row["platform_peak_velocity_m_s"].iloc[0])
                    ax.axhline(v, color="crimson", ls=":", lw=1.2, label=f"paper's peak: {v:.3g} m/s")
                    ax.axhline(-v, color="crimson", ls=":", lw=1.2)
            peak = float(dm["v0"].abs().max())
            ax.set_title(f"({'ab'[j] if j < 2 else j}) {m:g} kg, {pb:g} bar, {end:.3g} s run:\n"
                         f"our peak {peak:.3g} m/s", fontsize=9)
            if j == len(masses) - 1 or window_s is None:  # unshared time axes: each labelled
                ax.set_xlabel("time before the end of the run (s)" if window_s is not None else LABELS["t"])
            if k == 0:
                ax.set_ylabel(LABELS["v"])
            ax.legend(fontsize=7.5, loc="upper right", framealpha=0.9)
    return fig


def parity(frame: pd.DataFrame, *, model_col: str = "model_pct", band_pct: float = 20.0) -> Figure:
    """Parity plot of Table 2: model T against the paper's simulated and experimental T.

    Parameters
    ----------
    frame : DataFrame
        ``paper_sim_pct, paper_exp_pct`` and ``model_col`` (per cent), e.g. from
        ``studies.table2_frame``.
    model_col : str
        Column of ``frame`` with this study's T (per cent).
    band_pct : float
        Draw the +-``band_pct`` % relative-error band (the paper's "below 20 %").
    """
    fig, ax = plt.subplots(figsize=(5.2, 5.0), constrained_layout=True)
    x_sim = frame["paper_sim_pct"].to_numpy(float)
    x_exp = frame["paper_exp_pct"].to_numpy(float)
    y = frame[model_col].to_numpy(float)
    allv = np.concatenate([x_sim, x_exp, y[np.isfinite(y)]])
    lo, hi = max(allv[allv > 0].min() / 2, 1e-3), allv.max() * 2
    line = np.array([lo, hi])
    ax.plot(line, line, "k-", lw=0.8, label="y = x")
    ax.fill_between(line, line * (1 - band_pct / 100), line * (1 + band_pct / 100), color="0.9",
                    label=f"+-{band_pct:g} %")
    ax.scatter(x_exp, y, marker="o", color="C0", label="vs paper experiment", zorder=3)
    ax.scatter(x_sim, y, marker="s", facecolor="none", edgecolor="C3", label="vs paper simulation", zorder=3)
    ax.scatter(x_exp, x_sim, marker="x", color="0.4", label="paper: sim vs exp", zorder=2)
    parity_axes(ax, lo, hi, "paper transmissibility T (%)", "this study's transmissibility T (%)")
    ax.set_title("Table 2 parity")
    ax.legend(fontsize=7, loc="upper left")
    return fig


# --------------------------------------------------------------------------------------------
# The paper's numbers beside ours, as pictures

def paper_vs_ours(comparison: pd.DataFrame, *, band_pct: float = 20.0, title: str | None = None) -> Figure:
    """Dumbbell plot of a study's comparison: each quantity's ratio ours / paper.

    One row per quantity the paper quotes; the paper sits at 1 (a red star), each model's
    value at its ratio (log scale), joined to the paper by a line; the band marks
    +-``band_pct`` %. The values themselves, with their unit, are written under each
    quantity's name (the figure keeps its width, so it is not shrunk on the page).

    Parameters
    ----------
    comparison : DataFrame
        ``quantity, unit, paper, ours, model`` (a :class:`pneustudy.studies.simulations.Study`
        comparison); rows whose ratio is not a positive number are left out.
    band_pct : float
        Half-width of the shaded agreement band, per cent.
    title : str, optional
        Figure title.
    """
    c = comparison.copy()
    c["ratio_"] = c["ours"].astype(float) / c["paper"].astype(float)
    c = c[np.isfinite(c["ratio_"]) & (c["ratio_"] > 0)]
    quantities = list(dict.fromkeys(c["quantity"]))
    models = list(dict.fromkeys(c["model"]))
    n = len(quantities)
    fig, ax = plt.subplots(figsize=(7.0, 0.62 * n + 1.4), constrained_layout=True)
    lo = min(c["ratio_"].min(), 1 / (1 + band_pct / 100)) / 1.6
    hi = max(c["ratio_"].max(), 1 + band_pct / 100) * 1.6
    ax.axvspan(1 / (1 + band_pct / 100), 1 + band_pct / 100, color="0.92", zorder=0,
               label=f"within {band_pct:g} % of the paper")
    ax.axvline(1.0, color="crimson", lw=0.8, zorder=1)
    markers = ["o", "s", "D", "^"]
    labelled: set[str] = set()
    ticks = []
    for i, q in enumerate(quantities):
        y = n - 1 - i
        rows = c[c["quantity"] == q]
        for j, m in enumerate(models):
            r = rows[rows["model"] == m]
            if r.empty:
                continue
            dy = (j - (len(models) - 1) / 2) * 0.18
            x = float(r["ratio_"].iloc[0])
            col = MODEL_STYLE.get(m.split(" ")[0], {}).get("color", f"C{j}")
            ax.plot([1.0, x], [y + dy, y + dy], color=col, lw=1.5, zorder=2)
            ax.scatter([x], [y + dy], marker=markers[j % len(markers)], s=45, color=col, zorder=3,
                       label=None if m in labelled else f"ours, {m}")
            labelled.add(m)
        ax.scatter([1.0], [y], **{**PAPER_STYLE, "s": 90}, label="paper" if i == 0 else None)
        r0 = rows.iloc[0]
        short = {"nonlinear": "nl", "linear": "lin", "linear (exact)": "exact"}
        ours = ", ".join(f"{num(v)}" + (f" ({short.get(m, m)})" if len(rows) > 1 else "")
                         for v, m in zip(rows["ours"], rows["model"]))
        ticks.append(wrap(q, 40) + "\n" + wrap(f"paper {num(r0['paper'])}, ours {ours} {r0['unit']}", 40))
    ax.set_yticks(range(n), list(reversed(ticks)), fontsize=8)
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    plain_log_ticks(ax.xaxis)
    ax.set_ylim(-0.7, n - 0.3)
    ax.set_xlabel("ours / paper (-), log scale")
    ax.set_ylabel("quantity the paper quotes (-)")
    ax.legend(fontsize=7.5, loc="lower left", bbox_to_anchor=(0, 1.0), ncol=2, frameon=False)
    if title:
        ax.set_title(title, fontsize=10, loc="right")
    return fig


def residual_heatmap(errors: pd.DataFrame, *, limit_pct: float = 100.0, band_pct: float = 20.0,
                     title: str | None = None, candidates_as_rows: bool = False) -> Figure:
    """Heat map of relative errors (per cent): one row per Table 2 row, one column per candidate.

    Parameters
    ----------
    errors : DataFrame
        Relative errors in per cent; the index (or a ``row`` column) labels the rows, every
        other column is a candidate. A label may hold line breaks (``"40 Hz\\n10 kg"``).
    limit_pct : float
        The colour scale runs from -``limit_pct`` to +``limit_pct`` (larger errors saturate;
        the numbers written in the cells are exact).
    band_pct : float
        Cells within +-``band_pct`` % get a bold number.
    title : str, optional
        Figure title.
    candidates_as_rows : bool
        Draw one row per candidate and one column per Table 2 row instead (many candidates
        then fit the width of a page).

    Returns
    -------
    matplotlib.figure.Figure
        About 0.5 x 0.3 inch per cell, so the numbers stay readable at the book's width.
    """
    e = errors.set_index("row") if "row" in errors.columns else errors
    e = e.astype(float)
    if candidates_as_rows:
        e = e.T
    row_label, col_label = "Table 2 row (Hz, kg, bar)", "candidate model (-)"
    if candidates_as_rows:
        row_label, col_label = col_label, row_label
    fig, ax = plt.subplots(figsize=(0.46 * e.shape[1] + 2.4, 0.3 * e.shape[0] + 1.9), constrained_layout=True)
    im = ax.imshow(e.to_numpy(), cmap="RdBu_r", vmin=-limit_pct, vmax=limit_pct, aspect="auto")
    for i in range(e.shape[0]):
        for j in range(e.shape[1]):
            v = e.iat[i, j]
            if np.isfinite(v):
                txt = f"{v:+.0f}"
                ax.text(j, i, "0" if txt in ("+0", "-0") else txt, ha="center", va="center", fontsize=7.5,
                        color="w" if abs(v) > 0.6 * limit_pct else "k",
                        fontweight="bold" if abs(v) <= band_pct else "normal")
    multiline = any("\n" in str(c) for c in e.columns)
    ax.set_xticks(range(e.shape[1]), [str(c) for c in e.columns], fontsize=7.5,
                  rotation=0 if multiline else 30, ha="center" if multiline else "right")
    ax.set_yticks(range(e.shape[0]), [str(x).replace("\n", " ") for x in e.index], fontsize=8)
    ax.set_xlabel(col_label)
    ax.set_ylabel(row_label)
    cbar = fig.colorbar(im, ax=ax, shrink=0.8)
    cbar.set_label("relative error vs experiment (%)")
    if title:
        ax.set_title(title, fontsize=10)
    return fig

