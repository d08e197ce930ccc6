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

from .._api import adopt

#: Line colours by model, so that nonlinear and linear read the same in every figure.
MODEL_STYLE = {
    "nonlinear": {"color": "C0", "ls": "-"},
    "linear": {"color": "C1", "ls": "--"},
}
SOURCE_STYLE = {"color": "0.55", "lw": 0.8}
PAPER_STYLE = {"marker": "*", "s": 140, "color": "crimson", "edgecolor": "k", "zorder": 5}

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
#: Most samples drawn per trace line; longer traces are thinned (every k-th sample).
MAX_LINE_POINTS = 3000
#: PNG text keys under which :func:`record_text_sizes` stores the smallest font size (pt) of a
#: figure and the dots per inch it was drawn at; tools/check_book.py reads them to compute the
#: size of the smallest text as the reader sees it (px at the page's width).
TEXT_SIZE_KEY = "pneustudy:min_text_pt"
DPI_KEY = "pneustudy:dpi"

# the constants above come first: the submodules import them from the package
from ._common import record_text_sizes, save_figure, smallest_text_pt, unlabelled_axes  # noqa: E402
from ._experiments import fig_experiment_traces, paper_vs_ours, parity, residual_heatmap  # noqa: E402
from ._simulations import fig9_traces, fig10_vs_eps2, fig11_traces, fig12_frequency, fig13_grid  # noqa: E402

adopt(globals())
