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
                window_s: float | None = 0.25) -> Figure:
    """Fig 9a: platform velocity for each eps2, with the source velocity behind it.

    Parameters
    ----------
    traces : DataFrame
        ``t, vi, v0, eps2`` (one run per eps2).
    eps2 : sequence of float, optional
        The eps2 values to draw (default all).
    window_s : float, optional
        Show only the last ``window_s`` seconds (steady state); ``None`` shows the whole run.
    """
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    keys = _dissolve(traces["eps2"]) if eps2 is None else [float(e) for e in eps2]
    cmap = plt.get_cmap("viridis")
    first = _thin(traces[traces["eps2"] == keys[0]])
    axes[0].plot(first["t"], first["vi"], label="source", **SOURCE_STYLE)
    for j, e in enumerate(keys):
        d = _thin(traces[traces["eps2"] == e])
        axes[0].plot(d["t"], d["v0"], color=cmap(j / max(1, len(keys) - 1)), lw=0.9, label=f"eps2 = {e:g}")
        if window_s is not None:
            dd = d[d["t"] >= d["t"].max() - window_s]
            axes[1].plot(dd["t"], dd["v0"], color=cmap(j / max(1, len(keys) - 1)), lw=0.9)
    axes[0].set_title("(a) whole run")
    axes[1].set_title(f"(a') platform only, last {window_s:g} s" if window_s else "(a')")
    _label_outer(axes, LABELS["t"], LABELS["v"])
    axes[0].legend(fontsize=7, ncol=2, loc="upper right")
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
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), constrained_layout=True)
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

    The source (grey, left axis) and the platform (colour, right axis) have their own
    scales: at 500 Hz the source is about 100 times the platform.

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
    ncol = 3
    nrow = int(np.ceil(len(freqs) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(12, 3.1 * nrow), constrained_layout=True, squeeze=False)
    models = list(dict.fromkeys(traces["model"])) if models is None else list(models)
    letters = "abcdefghij"
    for j, f in enumerate(freqs):
        ax = axes.ravel()[j]
        d = traces[traces["freq_hz"] == f]
        ax2 = ax.twinx()
        for k, m in enumerate(models):
            dm = d[d["model"] == m]
            if periods is not None:
                dm = dm[dm["t"] >= dm["t"].max() - periods / f]
            dm = _thin(dm)
            if k == 0:
                ax.plot(dm["t"], dm["vi"], label="source (left)", **SOURCE_STYLE)
            ax2.plot(dm["t"], dm["v0"], lw=1.0, label=f"platform, {m} (right)", **MODEL_STYLE.get(m, {}))
        ax.set_title(f"({letters[j]}) {f:g} Hz")
        ax.set_xlabel(LABELS["t"])
        ax.set_ylabel("source velocity (m/s)")
        ax2.set_ylabel("platform velocity (m/s)", color=MODEL_STYLE["nonlinear"]["color"])
        if j == 0:
            h1, l1 = ax.get_legend_handles_labels()
            h2, l2 = ax2.get_legend_handles_labels()
            ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower left")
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
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.9), constrained_layout=True)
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
               annotate: str = "quoted") -> Figure:
    """Fig 13 as small multiples: one heat map (payload x pressure) per frequency and quantity.

    Parameters
    ----------
    grid : DataFrame
        ``freq_hz, mass_kg, pressure_bar, v0_peak_m_s, T_pct`` (one model).
    marks : DataFrame, optional
        The paper's quoted points: ``freq_hz, mass_kg, pressure_bar, quantity, value``
        (``quantity`` is a column name of ``grid``); drawn as stars with the paper's value.
    t100_pct : float, optional
        The paper's "about 11.5 % at 100 Hz", written into the 100 Hz T panel's title.
    annotate : {'quoted', 'all', 'none'}
        Write each cell's value into the panels the paper quotes from (default), all
        panels, or none.
    """
    if annotate not in ("quoted", "all", "none"):
        raise ValueError(f"annotate: {annotate!r} is not allowed; allowed 'quoted', 'all', 'none'")
    freqs = _dissolve(grid["freq_hz"])
    masses = _dissolve(grid["mass_kg"])
    press = _dissolve(grid["pressure_bar"])
    quantities = [("v0_peak_m_s", LABELS["v0_peak_m_s"], True), ("T_pct", LABELS["T_pct"], True)]
    fig, axes = plt.subplots(2, len(freqs), figsize=(3.0 * len(freqs) + 1.2, 6.4), constrained_layout=True,
                             squeeze=False)
    for r, (col, clabel, log) in enumerate(quantities):
        vals = grid[col].to_numpy(float)
        pos = vals[vals > 0]
        norm = LogNorm(vmin=pos.min(), vmax=pos.max()) if log and len(pos) and pos.max() > pos.min() else None
        im = None
        for c, f in enumerate(freqs):
            ax = axes[r, c]
            d = grid[grid["freq_hz"] == f].pivot_table(index="pressure_bar", columns="mass_kg", values=col)
            d = d.reindex(index=press, columns=masses)
            im = ax.pcolormesh(_edges(masses), _edges(press), d.to_numpy(), norm=norm, cmap="viridis",
                               shading="flat")
            quoted_here = (marks is not None and bool(np.isclose(marks["freq_hz"], f).any()) and r == 0) or \
                (col == "T_pct" and t100_pct is not None and np.isclose(f, 100.0))
            if annotate == "all" or (annotate == "quoted" and quoted_here):
                for i, pb in enumerate(press):
                    for k, mk in enumerate(masses):
                        v = d.to_numpy()[i, k]
                        txt = f"{v:.2g}" if col == "v0_peak_m_s" else f"{v:.1f}"
                        ax.text(mk, pb, txt, ha="center", va="center", fontsize=5.5, color="w")
            title = f"{f:g} Hz"
            if col == "T_pct" and t100_pct is not None and np.isclose(f, 100.0):
                title += f" (paper: ~{t100_pct:g} %)"
            ax.set_title(("(a) " if r == 0 else "(b) ") + title, fontsize=9)
            ax.set_xlabel(LABELS["mass_kg"])
            ax.set_ylabel(LABELS["pressure_bar"])
            ax.set_xticks(masses)
            ax.set_yticks(press)
            ax.tick_params(labelsize=7)
            if marks is not None:
                mk_ = marks[(marks["quantity"] == col) & np.isclose(marks["freq_hz"], f)]
                for _, row in mk_.iterrows():
                    ax.scatter([row["mass_kg"]], [row["pressure_bar"]], marker="*", s=160, facecolor="none",
                               edgecolor="crimson", linewidth=1.5, zorder=5)
                    ax.annotate(f"paper {row['value']:g}", (row["mass_kg"], row["pressure_bar"]),
                                xytext=(4, 6), textcoords="offset points", fontsize=6.5, color="crimson",
                                fontweight="bold")
        cb = fig.colorbar(im, ax=axes[r, :].tolist(), shrink=0.9)
        cb.set_label(clabel)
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

    One panel per payload (the paper's (a) 10 kg and (b) 50 kg), both pressures in each.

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
    fig, axes = plt.subplots(1, len(masses), figsize=(5.2 * len(masses), 3.7), constrained_layout=True,
                             squeeze=False)
    for j, m in enumerate(masses):
        ax = axes[0, j]
        dm = d[d["mass_kg"] == m]
        if window_s is not None:
            dm = dm[dm["t"] >= dm["t"].max() - window_s]
        pressures = _dissolve(dm["pressure_bar"])
        first = _thin(dm[dm["pressure_bar"] == pressures[0]])
        ax.plot(first["t"], first["vi"], label="source", **SOURCE_STYLE)
        for k, pb in enumerate(pressures):
            dd = _thin(dm[dm["pressure_bar"] == pb])
            ax.plot(dd["t"], dd["v0"], lw=0.9, color=f"C{k}", label=f"platform, {pb:g} bar")
            if paper is not None:
                row = paper[np.isclose(paper["freq_hz"], freq_hz) & np.isclose(paper["mass_kg"], m)
                            & np.isclose(paper["pressure_bar"], pb)]
                if len(row):
                    v = float(row["platform_peak_velocity_m_s"].iloc[0])
                    ax.axhline(v, color=f"C{k}", ls=":", lw=1)
                    ax.axhline(-v, color=f"C{k}", ls=":", lw=1)
        ax.set_title(f"({'ab'[j]}) {m:g} kg, {freq_hz:g} Hz")
        ax.set_xlabel(LABELS["t"])
        ax.set_ylabel(LABELS["v"])
        ax.legend(fontsize=7, loc="upper right")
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
