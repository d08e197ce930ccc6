"""Matplotlib figures of the study, one function per figure of the paper (Fig 9-15, Table 2).

Every function takes the tidy DataFrames returned by :mod:`pneustudy.studies` and returns a
:class:`matplotlib.figure.Figure`; nothing is shown or saved here (see
:func:`save_figure` for an atomic PNG/SVG writer). Every axis carries a label with its
unit; :func:`unlabelled_axes` lists the axes that do not, and the tests call it on every
figure.

Column conventions (SI inside; the plots convert nothing except where the label says so):

* traces: ``t`` (s), ``vi`` source (bogie) velocity (m/s), ``v0`` platform velocity (m/s),
  plus the keys of the run (``eps2``, ``freq_hz``, ``mass_kg``, ``pressure_bar``, ``model``).
* summaries: ``freq_hz``, ``mass_kg``, ``pressure_bar`` (absolute), ``eps2``, ``model``,
  ``T_pct`` (Eq 28, per cent), ``vi_peak_m_s``, ``v0_peak_m_s``.

Like :mod:`pneustudy.studies`, this is the top layer: only the book and the CLI import it.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Iterable, Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

#: Line colours by model, so that nonlinear and linear read the same in every figure.
MODEL_STYLE = {
    "nonlinear": {"color": "C0", "ls": "-"},
    "linear": {"color": "C1", "ls": "--"},
}
SOURCE_STYLE = {"color": "0.55", "lw": 0.8}
PAPER_STYLE = {"marker": "*", "s": 140, "color": "crimson", "edgecolor": "k", "zorder": 5}

_UNIT = re.compile(r"\(.+\)|\[.+\]")
#: Fig 11 draws a platform trace a second time, magnified by a power of ten, when its peak
#: is below this fraction of the source's.
MAGNIFY_BELOW = 0.08

LABELS = {
    "t": "time t (s)",
    "vi": "source velocity $\\dot X_i$ (m/s)",
    "v0": "platform velocity $\\dot X_0$ (m/s)",
    "v": "velocity (m/s)",
    "T_pct": "transmissibility T (%)",
    "v0_peak_m_s": "peak platform velocity (m/s)",
    "freq_hz": "excitation frequency f (Hz)",
    "mass_kg": "payload $m_0$ (kg)",
    "pressure_bar": "chamber pressure, absolute (bar)",
    "eps2": "connector ratio $\\varepsilon_2 = d_m/D_1$ (-)",
}


def unlabelled_axes(fig: Figure) -> list[str]:
    """Axes of ``fig`` whose x or y label is missing or has no unit in parentheses.

    Colour-bar axes count too (their label is on the long side).

    Parameters
    ----------
    fig : Figure
        The figure to check.

    Returns
    -------
    list of str
        ``"<axes title or index>: x|y|colorbar"``, empty when every axis is labelled.
    """
    bad = []
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible() or not ax.axison:
            continue
        name = ax.get_title() or ax.get_label() or str(i)
        is_cbar = ax.get_label() == "<colorbar>"
        checks = []
        if is_cbar:
            lab = ax.get_ylabel() or ax.get_xlabel()
            checks.append(("colorbar", lab))
        else:
            if ax.xaxis.get_visible() and any(t.get_visible() for t in ax.get_xticklabels()) or ax.get_xlabel():
                checks.append(("x", ax.get_xlabel()))
            if ax.yaxis.get_visible() and any(t.get_visible() for t in ax.get_yticklabels()) or ax.get_ylabel():
                checks.append(("y", ax.get_ylabel()))
        for axis, lab in checks:
            if not lab or not _UNIT.search(lab):
                bad.append(f"{name}: {axis}")
    return bad


def _label_outer(axes: np.ndarray, xlabel: str, ylabel: str) -> None:
    for ax in np.atleast_1d(axes).ravel():
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)


#: Most samples drawn per trace line; longer traces are thinned (every k-th sample).
MAX_LINE_POINTS = 3000


def _thin(d: pd.DataFrame, max_points: int | None = None) -> pd.DataFrame:
    n = max_points or MAX_LINE_POINTS
    k = int(np.ceil(len(d) / n))
    return d.iloc[::k] if k > 1 else d


def _dissolve(values: Iterable[float]) -> list[float]:
    return sorted(set(float(v) for v in values))


# --------------------------------------------------------------------------------------------
# Simulation 1 (Fig 9-10)

def fig9_traces(traces: pd.DataFrame, *, eps2: Sequence[float] | None = None,
                window_s: float | None = 0.25, head_s: float | None = None) -> Figure:
    """Fig 9a: platform velocity for each eps2, with the source velocity behind it.

    The runs of a sweep may last differently long (each runs until its T is steady), so
    the two panels use time axes that hold for every run: (a) the first ``head_s`` seconds
    of each run from rest, (a') the last ``window_s`` seconds of each run, against the time
    before its end. The titles say how long the runs lasted.

    Parameters
    ----------
    traces : DataFrame
        ``t, vi, v0, eps2`` (one run per eps2).
    eps2 : sequence of float, optional
        The eps2 values to draw (default all).
    window_s : float, optional
        Panel (a'): the last ``window_s`` seconds of each run; ``None`` leaves it out.
    head_s : float, optional
        Panel (a): the first ``head_s`` seconds of each run (default: the shortest run).
    """
    keys = _dissolve(traces["eps2"]) if eps2 is None else [float(e) for e in eps2]
    ends = {e: float(traces.loc[traces["eps2"] == e, "t"].max()) for e in keys}
    head = min(ends.values()) if head_s is None else float(head_s)
    ncol = 2 if window_s is not None else 1
    fig, axes = plt.subplots(1, ncol, figsize=(8.0 if ncol == 2 else 5.5, 3.6), constrained_layout=True,
                             squeeze=False)
    axes = axes[0]
    cmap = plt.get_cmap("viridis")
    first = traces[traces["eps2"] == keys[0]]
    first = _thin(first[first["t"] <= head])
    axes[0].plot(first["t"], first["vi"], label="source", **SOURCE_STYLE)
    for j, e in enumerate(keys):
        d = traces[traces["eps2"] == e]
        colour = cmap(j / max(1, len(keys) - 1))
        dh = _thin(d[d["t"] <= head])
        axes[0].plot(dh["t"], dh["v0"], color=colour, lw=0.9, label=f"eps2 = {e:g}")
        if window_s is not None:
            dd = _thin(d[d["t"] >= ends[e] - window_s])
            axes[1].plot(dd["t"] - ends[e], dd["v0"], color=colour, lw=0.9)
    lo, hi = min(ends.values()), max(ends.values())
    runs = f"{lo:.3g} s" if np.isclose(lo, hi) else f"{lo:.3g}-{hi:.3g} s"
    axes[0].set_title(f"(a) first {head:.3g} s of each run (runs: {runs})", fontsize=10)
    axes[0].set_xlabel(LABELS["t"])
    axes[0].set_ylabel(LABELS["v"])
    if window_s is not None:
        axes[1].set_title(f"(a') platform only, last {window_s:g} s of each run", fontsize=10)
        axes[1].set_xlabel("time before the end of the run (s)")
        axes[1].set_ylabel(LABELS["v"])
    axes[0].legend(fontsize=8, ncol=2, loc="upper right")
    return fig


def fig10_vs_eps2(summary: pd.DataFrame, *, models: Sequence[str] | None = None) -> Figure:
    """Fig 10 (and Fig 9b): peak platform velocity and T against eps2, best value marked.

    Parameters
    ----------
    summary : DataFrame
        ``eps2, model, v0_peak_m_s, T_pct`` (one row per eps2 and model).
    models : sequence of str, optional
        Models to draw (default all in ``summary``).
    """
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.4), constrained_layout=True)
    models = list(dict.fromkeys(summary["model"])) if models is None else list(models)
    for m in models:
        d = summary[summary["model"] == m].sort_values("eps2")
        st = MODEL_STYLE.get(m, {})
        for ax, col in zip(axes, ("v0_peak_m_s", "T_pct")):
            ax.plot(d["eps2"], d[col], marker="o", label=m, **st)
            k = int(np.argmin(d[col].to_numpy()))
            ax.plot(d["eps2"].iloc[k], d[col].iloc[k], "o", ms=12, mfc="none", mec=st.get("color", "k"))
    axes[0].set_title("(a) peak platform velocity")
    axes[1].set_title("(b) transmissibility (Eq 28)")
    axes[0].set_xlabel(LABELS["eps2"])
    axes[1].set_xlabel(LABELS["eps2"])
    axes[0].set_ylabel(LABELS["v0_peak_m_s"])
    axes[1].set_ylabel(LABELS["T_pct"])
    for ax in axes:
        ax.axvline(0.5, color="0.7", lw=0.8, ls=":")
        ax.axvline(0.6, color="0.7", lw=0.8, ls=":")
        ax.legend(fontsize=8)
    return fig


# --------------------------------------------------------------------------------------------
# Simulation 2 (Fig 11-12)

def fig11_traces(traces: pd.DataFrame, *, models: Sequence[str] | None = None, periods: float | None = 5.0
                 ) -> Figure:
    """Fig 11: source and platform velocity at each frequency, one panel per frequency.

    Source (grey) and platform share one velocity axis per panel, so their sizes compare
    as they are. Where the platform's peak is below 8 % of the source's, its trace is drawn
    a second time magnified by a power of ten (dotted, "platform x 10" in the legend), so
    that its shape stays visible without two axes suggesting the two are alike.

    Parameters
    ----------
    traces : DataFrame
        ``t, vi, v0, freq_hz, model``.
    models : sequence of str, optional
        Models to draw (default all in ``traces``).
    periods : float, optional
        Show the last ``periods`` excitation periods of each run (steady state); ``None``
        shows the whole run.
    """
    freqs = _dissolve(traces["freq_hz"])
    ncol = 2
    nrow = int(np.ceil(len(freqs) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(8.0, 3.0 * nrow), constrained_layout=True, squeeze=False)
    models = list(dict.fromkeys(traces["model"])) if models is None else list(models)
    letters = "abcdefghij"
    for j, f in enumerate(freqs):
        ax = axes.ravel()[j]
        d = traces[traces["freq_hz"] == f]
        shown = {}
        for m in models:
            dm = d[d["model"] == m]
            if periods is not None:
                dm = dm[dm["t"] >= dm["t"].max() - periods / f]
            shown[m] = _thin(dm)
        vi_peak = max(float(dm["vi"].abs().max()) for dm in shown.values()) or 1.0
        v0_peak = max(float(dm["v0"].abs().max()) for dm in shown.values())
        gain = 1.0
        if 0 < v0_peak < MAGNIFY_BELOW * vi_peak:  # magnified by 10, 100, ... to 8-80 % of the source
            gain = 10.0 ** np.floor(np.log10(10 * MAGNIFY_BELOW * vi_peak / v0_peak))
        for k, m in enumerate(models):
            dm = shown[m]
            st = MODEL_STYLE.get(m, {})
            if k == 0:
                ax.plot(dm["t"], dm["vi"], label="source", **SOURCE_STYLE)
            ax.plot(dm["t"], dm["v0"], lw=1.2, label=f"platform, {m}", **st)
            if gain > 1:
                ax.plot(dm["t"], gain * dm["v0"], lw=0.8, color=st.get("color"), ls=":",
                        label=f"platform x {gain:g}, {m}")
        end = max(float(d[d["model"] == m]["t"].max()) for m in models)
        ax.set_title(f"({letters[j]}) {f:g} Hz, {end:.3g} s run: platform peak {100 * v0_peak / vi_peak:.2g} % "
                     "of source", fontsize=9)
        ax.set_xlabel(LABELS["t"])
        ax.set_ylabel(LABELS["v"])
        # the legend below the panel: over the traces it hid them, beside them it overlapped the next panel
        ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=2, frameon=False)
    for ax in axes.ravel()[len(freqs):]:
        ax.set_visible(False)
    return fig


def fig12_frequency(scan: pd.DataFrame, *, crossings: dict[str, float] | None = None,
                    paper: dict[str, float] | None = None) -> Figure:
    """Fig 12: peak platform velocity and T against frequency, all models together.

    Parameters
    ----------
    scan : DataFrame
        ``freq_hz, model, v0_peak_m_s, T_pct``.
    crossings : dict, optional
        ``{model: frequency (Hz)}`` where T crosses 100 %; drawn as vertical lines.
    paper : dict, optional
        The paper's points to mark: keys ``crossing_hz``, ``t20_pct``, ``v_plateau_m_s``.
    """
    fig, axes = plt.subplots(2, 1, figsize=(6.8, 7.2), constrained_layout=True)  # stacked: readable
    for m in dict.fromkeys(scan["model"]):
        d = scan[scan["model"] == m].sort_values("freq_hz")
        st = MODEL_STYLE.get(m, {})
        axes[0].plot(d["freq_hz"], d["v0_peak_m_s"], label=m, **st)
        axes[1].plot(d["freq_hz"], d["T_pct"], label=m, **st)
        if crossings and m in crossings and np.isfinite(crossings[m]):
            axes[1].axvline(crossings[m], lw=0.8, **{k: v for k, v in st.items() if k == "color"})
    axes[1].axhline(100.0, color="k", lw=0.8, ls=":")
    axes[1].set_yscale("log")
    if paper:
        if "crossing_hz" in paper:
            axes[1].scatter([paper["crossing_hz"]], [100.0], label=f"paper: {paper['crossing_hz']:g} Hz", **PAPER_STYLE)
        if "t20_pct" in paper:
            axes[1].scatter([20.0], [paper["t20_pct"]], marker="D", s=60, color="crimson", edgecolor="k",
                            zorder=5, label=f"paper: {paper['t20_pct']:g} % at 20 Hz")
        if "v_plateau_m_s" in paper:
            axes[0].axhline(paper["v_plateau_m_s"], color="crimson", lw=1, ls="-.",
                            label=f"paper: ~{paper['v_plateau_m_s']:g} m/s beyond 20 Hz")
    axes[0].set_yscale("log")
    axes[0].set_title("(a) peak platform velocity")
    axes[1].set_title("(b) transmissibility (Eq 28)")
    axes[0].set_xlabel(LABELS["freq_hz"])
    axes[1].set_xlabel(LABELS["freq_hz"])
    axes[0].set_ylabel(LABELS["v0_peak_m_s"])
    axes[1].set_ylabel(LABELS["T_pct"])
    for ax in axes:
        ax.legend(fontsize=8)
    return fig


# --------------------------------------------------------------------------------------------
# Simulation 3 (Fig 13)

def fig13_grid(grid: pd.DataFrame, *, marks: pd.DataFrame | None = None, t100_pct: float | None = None,
               annotate: str = "all") -> Figure:
    """Fig 13 as small multiples: a payload x pressure heat map per frequency and quantity.

    One row per frequency, the peak platform velocity (a) on the left and T (b) on the
    right, a shared logarithmic colour scale per quantity; each cell carries its value.

    Parameters
    ----------
    grid : DataFrame
        ``freq_hz, mass_kg, pressure_bar, v0_peak_m_s, T_pct`` (one model).
    marks : DataFrame, optional
        The paper's quoted points: ``freq_hz, mass_kg, pressure_bar, quantity, value``
        (``quantity`` is a column name of ``grid``); drawn as stars with the paper's value.
    t100_pct : float, optional
        The paper's "about 11.5 % at 100 Hz", written into the 100 Hz T panel's title.
    annotate : {'all', 'quoted', 'none'}
        Write each cell's value into every panel (default), only the panels the paper
        quotes from, or none.
    """
    if annotate not in ("quoted", "all", "none"):
        raise ValueError(f"annotate: {annotate!r} is not allowed; allowed 'quoted', 'all', 'none'")
    freqs = _dissolve(grid["freq_hz"])
    masses = _dissolve(grid["mass_kg"])
    press = _dissolve(grid["pressure_bar"])
    quantities = [("v0_peak_m_s", LABELS["v0_peak_m_s"]), ("T_pct", LABELS["T_pct"])]
    fig, axes = plt.subplots(len(freqs), 2, figsize=(9.0, 2.35 * len(freqs) + 0.9), constrained_layout=True,
                             squeeze=False)
    for c, (col, clabel) in enumerate(quantities):
        vals = grid[col].to_numpy(float)
        pos = vals[vals > 0]
        norm = LogNorm(vmin=pos.min(), vmax=pos.max()) if len(pos) and pos.max() > pos.min() else None
        cmap = plt.get_cmap("viridis")
        im = None
        for r, f in enumerate(freqs):
            ax = axes[r, c]
            d = grid[grid["freq_hz"] == f].pivot_table(index="pressure_bar", columns="mass_kg", values=col)
            d = d.reindex(index=press, columns=masses)
            im = ax.pcolormesh(_edges(masses), _edges(press), d.to_numpy(), norm=norm, cmap=cmap, shading="flat")
            quoted_here = (marks is not None and bool(((marks["quantity"] == col)
                                                       & np.isclose(marks["freq_hz"], f)).any())) or \
                (col == "T_pct" and t100_pct is not None and np.isclose(f, 100.0))
            if annotate == "all" or (annotate == "quoted" and quoted_here):
                arr = d.to_numpy()
                for i, pb in enumerate(press):
                    for k, mk in enumerate(masses):
                        v = arr[i, k]
                        if not np.isfinite(v):
                            continue
                        shade = norm(v) if norm is not None else 0.5
                        txt = f"{v:.2g}" if col == "v0_peak_m_s" else f"{v:.1f}"
                        ax.text(mk, pb, txt, ha="center", va="center", fontsize=8,
                                color="k" if shade > 0.6 else "w")
            title = f"{f:g} Hz"
            if col == "T_pct" and t100_pct is not None and np.isclose(f, 100.0):
                title += f" (paper: about {t100_pct:g} %)"
            ax.set_title(("(a) peak platform velocity, " if c == 0 else "(b) T, ") + title, fontsize=9)
            ax.set_xlabel(LABELS["mass_kg"], fontsize=8)
            ax.set_ylabel("pressure, abs. (bar)", fontsize=8)
            ax.set_xticks(masses)
            ax.set_yticks(press)
            ax.tick_params(labelsize=8)
            if marks is not None:
                mk_ = marks[(marks["quantity"] == col) & np.isclose(marks["freq_hz"], f)]
                for _, row in mk_.iterrows():
                    ax.scatter([row["mass_kg"]], [row["pressure_bar"]], marker="s", s=420, facecolor="none",
                               edgecolor="crimson", linewidth=2.0, zorder=5)
                    up = row["pressure_bar"] < max(press)
                    ax.annotate(f"paper: {row['value']:g}", (row["mass_kg"], row["pressure_bar"]),
                                xytext=(0, 12 if up else -12), textcoords="offset points", fontsize=8,
                                color="crimson", ha="center", va="bottom" if up else "top", fontweight="bold",
                                bbox={"boxstyle": "round,pad=0.15", "fc": "w", "ec": "none", "alpha": 0.85})
        cbar = fig.colorbar(im, ax=axes[:, c].tolist(), shrink=0.6, location="bottom", aspect=40)
        cbar.set_label(clabel)
        _plain_log_ticks(cbar.ax.xaxis)
    return fig


def _edges(centres: Sequence[float]) -> np.ndarray:
    c = np.asarray(centres, float)
    if len(c) == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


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
    masses = _dissolve(d["mass_kg"])
    pressures = _dissolve(d["pressure_bar"])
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
            dd = _thin(dm)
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
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel("paper transmissibility T (%)")
    ax.set_ylabel("this study's transmissibility T (%)")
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
        ours = ", ".join(f"{_num(v)}" + (f" ({short.get(m, m)})" if len(rows) > 1 else "")
                         for v, m in zip(rows["ours"], rows["model"]))
        ticks.append(_wrap(q, 40) + "\n" + _wrap(f"paper {_num(r0['paper'])}, ours {ours} {r0['unit']}", 40))
    ax.set_yticks(range(n), list(reversed(ticks)), fontsize=8)
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    _plain_log_ticks(ax.xaxis)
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


def _plain_log_ticks(axis) -> None:
    """Ticks at 1-2-5 steps written as plain numbers (0.2, 0.5, 1, 2) on a log axis."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def _num(v: float) -> str:
    v = float(v)
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:,.0f}"


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(str(text), width)) or str(text)


# --------------------------------------------------------------------------------------------
#: PNG text keys under which :func:`record_text_sizes` stores the smallest font size (pt) of a
#: figure and the dots per inch it was drawn at; tools/check_book.py reads them to compute the
#: size of the smallest text as the reader sees it (px at the page's width).
TEXT_SIZE_KEY = "pneustudy:min_text_pt"
DPI_KEY = "pneustudy:dpi"


def smallest_text_pt(fig: Figure) -> float:
    """Font size (pt) of the smallest visible, non-empty text of ``fig`` (NaN when it has none).

    Every :class:`matplotlib.text.Text` counts: tick labels, axis labels, titles, legend
    entries, annotations, colour-bar labels, cell labels of a heat map.

    Parameters
    ----------
    fig : Figure
        The figure.

    Returns
    -------
    float
    """
    from matplotlib.text import Text

    sizes = [t.get_fontsize() for t in fig.findobj(Text)
             if t.get_text().strip() and t.get_visible() and (t.axes is None or t.axes.get_visible())]
    return float(min(sizes)) if sizes else float("nan")


def record_text_sizes(fig: Figure) -> Figure:
    """Make every PNG of ``fig`` carry its smallest font size and dpi as text chunks.

    The book's ``matplotlibrc`` (``figure.hooks``) calls this on every pyplot figure, so the
    inline figures of the executed chapters carry :data:`TEXT_SIZE_KEY` and ``DPI_KEY``;
    tools/check_book.py turns them into the rendered size of the smallest text: ``pt / 72 *
    dpi`` image pixels, scaled by the width the page shows the image at over its natural width.

    Parameters
    ----------
    fig : Figure
        A figure; its canvas's ``print_figure`` is wrapped (once).

    Returns
    -------
    Figure
        ``fig``.
    """
    canvas = fig.canvas
    if getattr(canvas, "_pneustudy_text_sizes", False):
        return fig
    orig = canvas.print_figure

    def print_figure(filename, *args, **kwargs):
        fmt = kwargs.get("format")
        if fmt is None and isinstance(filename, (str, os.PathLike)):
            fmt = Path(filename).suffix.lstrip(".")
        if str(fmt or "png").lower() == "png":
            dpi = kwargs.get("dpi")
            dpi = fig.dpi if dpi in (None, "figure") else float(dpi)
            meta = dict(kwargs.get("metadata") or {})
            meta[DPI_KEY] = f"{dpi:.4g}"
            meta[TEXT_SIZE_KEY] = f"{smallest_text_pt(fig):.4g}"

            def measured(_event):  # tick labels get their text when drawn: measure after each draw
                meta[TEXT_SIZE_KEY] = f"{smallest_text_pt(fig):.4g}"

            kwargs["metadata"] = meta  # the PNG writer reads this dict after drawing
            cid = fig.canvas.mpl_connect("draw_event", measured)
            try:
                return orig(filename, *args, **kwargs)
            finally:
                fig.canvas.mpl_disconnect(cid)
        return orig(filename, *args, **kwargs)

    canvas.print_figure = print_figure
    canvas._pneustudy_text_sizes = True
    return fig


def save_figure(fig: Figure, path: str | os.PathLike, **kwargs) -> Path:
    """Save ``fig`` atomically: to a temporary file in the same folder, then ``os.replace``.

    The format follows the suffix of ``path`` (``.png``, ``.svg``, ...). SVG output carries
    no date, so the same figure gives the same bytes.

    Parameters
    ----------
    fig : Figure
        The figure to save.
    path : path
        Destination; its folder must exist.
    **kwargs
        Passed to :meth:`matplotlib.figure.Figure.savefig` (default ``dpi=120``).

    Returns
    -------
    pathlib.Path
    """
    from .io import atomic_path

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    meta = {"Date": None} if fmt == "svg" else ({"Software": None} if fmt == "png" else None)
    kwargs.setdefault("dpi", 120)
    with atomic_path(path, suffix=".tmp" + path.suffix) as tmp:
        fig.savefig(tmp, format=fmt, metadata=meta, **kwargs)
    return path
