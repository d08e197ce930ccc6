"""Table 2 study: the parity plot; private.

Re-exported by :mod:`pneustudy.studies.table2`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd


def parity_plot(frame: pd.DataFrame, ax: Any = None, *, band_pct: float = 20.0, title: str | None = None) -> Any:
    """Parity plot of a regenerated Table 2: model T against the paper's T, log-log.

    Parameters
    ----------
    frame : pandas.DataFrame
        Output of :func:`table2_frame`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (default a new figure).
    band_pct : float
        Half-width of the shaded band around parity, in per cent.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    from ...plotting._common import axes_or_new, parity_axes  # heavy, optional: only for the figure

    missing = [c for c in ("paper_sim_pct", "paper_exp_pct", "model_pct") if c not in frame.columns]
    if missing:
        raise ValueError(f"frame: lacks column {missing[0]!r}; pass the output of table2_frame")
    band = check = float(band_pct)
    if not 0 < check < 100:
        raise ValueError(f"band_pct: {band_pct!r} is out of range; allowed (0, 100)")
    ax = axes_or_new(ax, (5.0, 4.6))
    lo, hi = 8.0, 400.0
    x = np.geomspace(lo, hi, 50)
    ax.fill_between(x, x * (1 - band / 100), x * (1 + band / 100), color="0.9", label=f"within {band:g} %")
    ax.plot(x, x, color="0.4", lw=1)
    ax.scatter(frame["paper_exp_pct"], frame["model_pct"], marker="o", color="C0", label="vs experiment", zorder=3)
    ax.scatter(frame["paper_sim_pct"], frame["model_pct"], marker="x", color="C3", label="vs paper simulation",
               zorder=3)
    parity_axes(ax, lo, hi, "paper T (%)", "model T (%)")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    return ax
