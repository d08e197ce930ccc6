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
    ok = stored.status == "ok"
    assert np.all(np.isfinite(stored.T_pct[ok])) and np.all(np.isnan(stored.T_pct[~ok]))
    assert set(stored.status) <= {"ok", "end stop", "not settled", "failed"}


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
    """The force ff against passive at 10 kg / 1.2 bar, on whatever set the table holds.

    Where the coil can supply the whole cancelling force (``BogieFeedforward.cancelled_share``
    W = 1) the feed-forward's targets hold: T(3 Hz) <= 2 %, <= 5 % over 1-10 Hz. Where it cannot
    (W < 1: on the paper's set the spring needs more than the 100 N coil gives at 1-3 Hz with 5 mm
    of bogie stroke) it cancels the share W, and T follows the linear estimate (1 - W) T_passive,
    the uncancelled force through the passive spring, within a factor 1.5 either way (the notched
    skyhook damps part of what is left; noise, the spring's nonlinear rest and friction add).
    At every frequency ff is at most 1 point above passive; the valve ff at most 0.5 point above
    the valve's passive.
    """
    from pneustudy import active

    def row(act, name):
        g = stored[(stored.actuator == act) & (stored.controller == name)]
        return g.set_index("freq_hz").T_pct

    pf, ff, pv, fv = row("force", "passive"), row("force", "ff"), row("valve", "passive"), row("valve", "ff")
    plant = active.force_plant(*tables.OPERATING_POINT, params=tables.CONTROL_SET)
    ctl = active.make_controller("ff", plant)
    for f in (1.0, 3.0, 7.0, 10.0):
        W = ctl.cancelled_share(f)
        if W == 1.0:
            assert ff[f] <= (2.0 if f == 3.0 else 5.0), (f, ff[f])
        else:
            assert 1 / 1.5 <= ff[f] / ((1.0 - W) * pf[f]) <= 1.5, (f, W, ff[f], pf[f])
    assert np.all(ff <= pf + 1.0)
    assert np.all(fv <= pv + 0.5)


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


def test_a_point_without_T_is_a_failure_and_worse_than_passive():
    import pandas as pd

    rows = [dict(actuator="force", controller=c, freq_hz=f, T_pct=t, status=s)
            for c, f, t, s in [("passive", 1.0, 100.0, "ok"), ("passive", 3.0, 150.0, "ok"),
                               ("pid", 1.0, 50.0, "ok"), ("pid", 3.0, float("nan"), "end stop"),
                               ("lqr", 1.0, 100.4, "ok"), ("lqr", 3.0, 151.0, "ok"),
                               ("ocp", 1.0, float("nan"), "not settled"), ("ocp", 3.0, 1.0, "ok")]]
    t = pd.DataFrame(rows)
    assert tables.worse_than_passive(t, 0.5) == {"force": ["lqr", "pid"]}
    assert tables.worse_than_passive(t, 2.0) == {"force": ["pid"]}
    f = tables.failed_runs(t)
    assert list(f.columns) == ["actuator", "controller", "freq_hz", "status"]
    assert f.to_dict("records") == [dict(actuator="force", controller="pid", freq_hz=3.0, status="end stop"),
                                    dict(actuator="force", controller="ocp", freq_hz=1.0, status="not settled")]
    assert tables.failed_runs(t[t.status == "ok"]).empty
