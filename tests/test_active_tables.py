"""The stored active-control comparison (data/active/comparison.csv) is current: a recomputed sample agrees."""

from __future__ import annotations

import numpy as np
import pytest

from pneustudy.studies import active as tables


@pytest.fixture(scope="module")
def stored():
    return tables.load_comparison()


def test_stored_table_is_for_the_control_set():
    """Regenerate with 'python -m pneustudy.studies.active' after changing the CONTROL_SET file."""
    assert tables.is_current(), (f"data/active/comparison.csv predates data/params/{tables.CONTROL_SET}.toml: "
                                 "regenerate it")


def test_stored_table_complete(stored):
    for act, names in (("force", tables.FORCE_CONTROLLERS), ("valve", tables.VALVE_CONTROLLERS)):
        g = stored[stored.actuator == act]
        assert set(g.controller) == set(names)
        for n in names:
            assert sorted(g[g.controller == n].freq_hz) == sorted(tables.FREQS)
    assert list(stored.columns) == tables.TABLE_COLUMNS
    assert np.all(np.isfinite(stored.T_pct))


@pytest.mark.timeout(300)
@pytest.mark.parametrize("actuator, name, freq", [("force", "ff", 3.0), ("force", "mpc", 20.0),
                                                  ("valve", "ff", 7.0), ("valve", "lqr", 3.0),
                                                  ("force", "passive", 40.0)])
def test_recomputed_sample_matches(stored, actuator, name, freq):
    """Deterministic runs (fixed seed): the recomputed row equals the stored one (6 digits).

    Tolerance rel 1e-5: the stored table keeps 6 significant digits (rounding up to 5e-6 relative).
    Measured spread of the recomputed values across OpenBLAS kernels (Katmai, Nehalem, Sandybridge,
    Haswell; tools/portability.py) is at most 3e-9 relative (T of valve mpc at 3 Hz), far inside it.
    """
    new = tables.comparison(actuator, [name], [freq]).iloc[0]
    old = stored[(stored.actuator == actuator) & (stored.controller == name) & (stored.freq_hz == freq)].iloc[0]
    for col in ("T_pct", "peak_force_n", "peak_stroke_mm", "peak_flow_g_s", "violations"):
        assert new[col] == pytest.approx(old[col], rel=1e-5, abs=1e-9), col


def test_stored_table_meets_issue_targets(stored):
    """The numbers the chapter quotes: ff force and valve against passive at 10 kg / 1.2 bar."""
    def row(act, name):
        g = stored[(stored.actuator == act) & (stored.controller == name)]
        return g.set_index("freq_hz").T_pct

    pf, ff, pv, fv = row("force", "passive"), row("force", "ff"), row("valve", "passive"), row("valve", "ff")
    assert ff[3.0] <= 2.0 and ff[[1.0, 3.0, 7.0, 10.0]].max() <= 5.0
    assert ff[20.0] <= pf[20.0] + 1.0 and ff[40.0] <= pf[40.0] + 1.0
    assert fv[3.0] <= 3.0 and np.all(fv <= pv + 0.5)


def test_plots_have_labelled_axes(stored):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    fig = tables.plot_comparison(stored)
    axes = [a for a in fig.axes]
    assert len(axes) == 2 and all(a.get_xlabel() for a in axes) and axes[0].get_ylabel()
    assert {ln.get_label() for ln in axes[0].get_lines()} >= set(tables.FORCE_CONTROLLERS)
    plt.close(fig)
    grid = pd.DataFrame([dict(mass_kg=m, pressure_bar=p, freq_hz=f, T_pct=m * p * f)
                         for m in (10, 20) for p in (1.2, 2.0) for f in (1.0, 3.0)])
    fig = tables.plot_grid(grid)
    panels = [a for a in fig.axes if a.get_title()]
    assert len(panels) == 2 and all(a.get_xlabel() for a in panels) and panels[0].get_ylabel()
    plt.close(fig)
