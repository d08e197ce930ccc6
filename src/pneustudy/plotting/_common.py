"""What every figure shares: the styles and axis labels, the label check, thinning and number formats, the text-size record and the atomic writer."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from . import DPI_KEY, MAX_LINE_POINTS, TEXT_SIZE_KEY

_UNIT = re.compile(r"\(.+\)|\[.+\]")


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


def thin(d: pd.DataFrame, max_points: int | None = None) -> pd.DataFrame:
    n = max_points or MAX_LINE_POINTS
    k = int(np.ceil(len(d) / n))
    return d.iloc[::k] if k > 1 else d


def dissolve(values: Iterable[float]) -> list[float]:
    return sorted(set(float(v) for v in values))


# --------------------------------------------------------------------------------------------
# helpers of the figures

def edges(centres: Sequence[float]) -> np.ndarray:
    c = np.asarray(centres, float)
    if len(c) == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def axes_or_new(ax, figsize: tuple[float, float]):
    """``ax``, or the axes of a new figure of ``figsize`` (inches) when ``ax`` is ``None``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes or None
        The caller's axes.
    figsize : (float, float)
        Width and height (inches) of the new figure.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=figsize)[1]


def parity_axes(ax, lo: float, hi: float, xlabel: str, ylabel: str) -> None:
    """Set up ``ax`` as the square log-log axes of a parity plot: both axes on ``[lo, hi]``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes of the parity plot.
    lo, hi : float
        Limits of both axes (the same unit on both).
    xlabel, ylabel : str
        Axis labels (with their unit).
    """
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)


def plain_log_ticks(axis) -> None:
    """Ticks at 1-2-5 steps written as plain numbers (0.2, 0.5, 1, 2) on a log axis."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def num(v: float) -> str:
    v = float(v)
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:,.0f}"


def wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(str(text), width)) or str(text)


# --------------------------------------------------------------------------------------------
# the smallest text of a figure, and the writer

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
    from ..io import atomic_path

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    meta = {"Date": None} if fmt == "svg" else ({"Software": None} if fmt == "png" else None)
    kwargs.setdefault("dpi", 120)
    with atomic_path(path, suffix=".tmp" + path.suffix) as tmp:
        fig.savefig(tmp, format=fmt, metadata=meta, **kwargs)
    return path
