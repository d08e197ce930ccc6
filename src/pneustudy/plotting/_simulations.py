"""The figures of the paper's simulations (Fig 9-13)."""

from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from . import LABELS, MAGNIFY_BELOW, MODEL_STYLE, PAPER_STYLE, SOURCE_STYLE
from ._common import dissolve, edges, plain_log_ticks, thin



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
    keys = dissolve(traces["eps2"]) if eps2 is None else [float(e) for e in eps2]
    ends = {e: float(traces.loc[traces["eps2"] == e, "t"].max()) for e in keys}
    head = min(ends.values()) if head_s is None else float(head_s)
    ncol = 2 if window_s is not None else 1
    fig, axes = plt.subplots(1, ncol, figsize=(8.0 if ncol == 2 else 5.5, 3.6), constrained_layout=True,
                             squeeze=False)
    axes = axes[0]
    cmap = plt.get_cmap("viridis")
    first = traces[traces["eps2"] == keys[0]]
    first = thin(first[first["t"] <= head])
    axes[0].plot(first["t"], first["vi"], label="source", **SOURCE_STYLE)
    for j, e in enumerate(keys):
        d = traces[traces["eps2"] == e]
        colour = cmap(j / max(1, len(keys) - 1))
        dh = thin(d[d["t"] <= head])
        axes[0].plot(dh["t"], dh["v0"], color=colour, lw=0.9, label=f"eps2 = {e:g}")
        if window_s is not None:
            dd = thin(d[d["t"] >= ends[e] - window_s])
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
    _velocity_and_T(axes, "eps2")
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
    freqs = dissolve(traces["freq_hz"])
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
            shown[m] = thin(dm)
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
    _velocity_and_T(axes, "freq_hz")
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
    freqs = dissolve(grid["freq_hz"])
    masses = dissolve(grid["mass_kg"])
    press = dissolve(grid["pressure_bar"])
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
            im = ax.pcolormesh(edges(masses), edges(press), d.to_numpy(), norm=norm, cmap=cmap, shading="flat")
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
        plain_log_ticks(cbar.ax.xaxis)
    return fig



def _velocity_and_T(axes, x: str) -> None:
    """Titles and axis labels of the two panels of Fig 10 and Fig 12: (a) the peak platform
    velocity and (b) the transmissibility, over ``LABELS[x]``."""
    axes[0].set_title("(a) peak platform velocity")
    axes[1].set_title("(b) transmissibility (Eq 28)")
    for ax, y in zip(axes, ("v0_peak_m_s", "T_pct")):
        ax.set_xlabel(LABELS[x])
        ax.set_ylabel(LABELS[y])
