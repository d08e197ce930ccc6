"""studies.beyond: the chapter's figures carry labelled axes with units; frames have their columns."""

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")

from pneustudy import design, params, plotting, sensitivity  # noqa: E402
from pneustudy.studies import beyond  # noqa: E402


@pytest.fixture(scope="module")
def base():
    return params.load("flanking")


def test_figures_have_labelled_axes(base):
    r = design.optimise(10.0, base=base, starts=1)
    figs = [beyond.plot_sections([("paper", design.paper_design(base, 10.0)), ("optimum", r.design)]),
            beyond.plot_curves([r], base, n_nonlinear=3),
            beyond.plot_tradeoff(pd.DataFrame({"payload_kg": [10.0, 10.0], "stroke_mm": [2.0, 5.0],
                                               "band_T_opt_pct": [7.0, 5.0]})),
            beyond.plot_sobol(sensitivity.sobol([3.0, 40.0], 10, 1.2, n=4, model="linear", progress=False))]
    for fig in figs:
        assert plotting.unlabelled_axes(fig) == []


def test_table2_band_frame(base):
    from pneustudy import calibrate, uncertainty

    b, cal = beyond.calibrated(base)
    df = beyond.table2_band(b, cal=cal, boot=uncertainty.bootstrap(cal, 12))
    assert list(df.columns) == ["freq_hz", "mass_kg", "pressure_bar", "exp_pct", "rig_pct", "rig_lo_pct", "rig_hi_pct",
                                "model_pct", "fit_lo_pct", "fit_hi_pct", "lo_pct", "hi_pct", "covered_fit", "covered",
                                "covered_rig"]
    assert (df.lo_pct <= df.model_pct).all() and (df.model_pct <= df.hi_pct).all()
    assert (df.fit_lo_pct <= df.model_pct).all() and (df.model_pct <= df.fit_hi_pct).all()
    # the model is the measurement model the set was fitted with: its [meta] model_pct, row by row
    meta = calibrate.read_meta(base.name)
    got = df.set_index(["freq_hz", "mass_kg", "pressure_bar"])["model_pct"]
    for f, m, p, want in zip(meta["freq_hz"], meta["mass_kg"], meta["pressure_bar"], meta["model_pct"]):
        assert got.loc[(f, m, p)] == pytest.approx(want, rel=1e-5)
    assert plotting.unlabelled_axes(beyond.plot_parity(df)) == []


def test_family_band_figure_and_envelope():
    fam = beyond.family_band([("flanking", "flanking"), ("baseline", "baseline")], n_boot=10, freq_hz=[5.0, 40.0])
    env = fam[fam.member == "envelope"]
    assert len(env) == 2 and (env.T_lo_pct <= env.T_hi_pct).all()
    assert plotting.unlabelled_axes(beyond.plot_family_band(fam)) == []


def test_sobol_map_drops_mount_for_rigid_set():
    res = beyond.sobol_map("baseline", [40.0], 4, model="linear", progress=False)
    assert not any(r.key.startswith("rig.mount") for r in res.ranges)


def test_parity_limits_hold_every_drawn_value():
    """The log axes of the parity plot span every positive value drawn, however small (no row hidden)."""
    df = pd.DataFrame({"exp_pct": [23.6, 12.6, 276.8], "model_pct": [0.2, 0.03, 200.0],
                       "lo_pct": [-1.0, 0.01, 150.0], "hi_pct": [0.5, 0.1, 400.0], "rig_pct": [0.003, np.nan, 190.0]})
    lo, hi = beyond.parity_limits(df)
    v = df.to_numpy(float).ravel()
    v = v[np.isfinite(v) & (v > 0)]
    assert lo < v.min() and hi > v.max()
    assert lo == pytest.approx(0.003 / 1.5) and hi == pytest.approx(400.0 * 1.5)
    with pytest.raises(ValueError, match="df"):
        beyond.parity_limits(df.assign(**{c: -1.0 for c in df.columns}))
    assert beyond.plain_name("rubber.alpha") == "the fractional order of the rubber"
    assert beyond.plain_name("x.y") == "x.y"
