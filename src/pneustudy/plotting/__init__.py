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

from . import _common
from ._common import LABELS, PAPER_STYLE, SOURCE_STYLE, record_text_sizes, save_figure, smallest_text_pt, unlabelled_axes
from ._experiments import fig_experiment_traces, paper_vs_ours, parity, residual_heatmap
from ._simulations import fig9_traces, fig10_vs_eps2, fig11_traces, fig12_frequency, fig13_grid

#: Line colours by model, so that nonlinear and linear read the same in every figure.
MODEL_STYLE = _common.MODEL_STYLE
#: Fig 11 draws a platform trace a second time, magnified by a power of ten, when its peak
#: is below this fraction of the source's.
MAGNIFY_BELOW = _common.MAGNIFY_BELOW
#: Most samples drawn per trace line; longer traces are thinned (every k-th sample).
MAX_LINE_POINTS = _common.MAX_LINE_POINTS
#: PNG text keys under which :func:`record_text_sizes` stores the smallest font size (pt) of a
#: figure and the dots per inch it was drawn at; tools/check_book.py reads them to compute the
#: size of the smallest text as the reader sees it (px at the page's width).
TEXT_SIZE_KEY, DPI_KEY = _common.TEXT_SIZE_KEY, _common.DPI_KEY

for _obj in list(globals().values()):   # the public API is documented (and pickled) as this package's
    if getattr(_obj, "__module__", "").startswith(__name__ + "."):
        _obj.__module__ = __name__
del _obj
