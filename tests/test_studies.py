"""The claims of the chapters sim1, sim2, sim3 and experiments, against data/paper.

Each test states the claim its chapter makes, in the chapter's words, with the chapter's
tolerance; if the numbers move so that a chapter's sentence stops being true, a test fails.
Parameter set: two_mass_phys (member mount), a named set whose outcomes are known, so that each
test can state the chapter's sentence as an expected result (regression anchors of the study code,
not a set the code was tuned on). The chapters run the default set (params.DEFAULT_SET) and compute
their sentences from its numbers, with branches for the outcomes that differ (on the paper's set,
for instance, sim1's "below 10 %" fails); baseline where a chapter shows it as a contrast.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from pneustudy import paperdata, plotting
from pneustudy.studies import experiments as exps
from pneustudy.studies import simulations as sims

NONLINEAR = "nonlinear" in sims.available_models()
needs_nl = pytest.mark.skipif(not NONLINEAR, reason="pneustudy.simulate not importable")


PARAM_SET = "two_mass_phys"


@pytest.fixture(scope="module")
def s1():
    return sims.sim1(PARAM_SET)


@pytest.fixture(scope="module")
def s2():
    return sims.sim2(PARAM_SET)


@pytest.fixture(scope="module")
def s3():
    return sims.sim3(PARAM_SET)


@pytest.fixture(scope="module")
def ex():
    return exps.experiments(PARAM_SET)


# ------------------------------------------------------------------------------ settings

def test_settings_come_from_data_paper(s1, s2, s3):
    assert s1.settings["payload"] == paperdata.quoted("sim1.payload") == 30
    assert s1.settings["pressure"] == paperdata.quoted("sim1.pressure")
    assert s1.settings["amplitude"] == paperdata.quoted("sim1.amplitude")
    assert len(s2["scan"]) == 100 * len(set(s2["scan"]["model"]))
    assert sorted(set(s2["traces"]["freq_hz"])) == [5, 10, 20, 50, 100, 500]
    g = s3["grid"]
    assert len(g) == 125
    assert sorted(set(g["freq_hz"])) == [20, 40, 60, 80, 100]
    assert sorted(set(g["mass_kg"])) == [10, 20, 30, 40, 50]
    assert np.allclose(sorted(set(g["pressure_bar"])), [1.2, 1.4, 1.6, 1.8, 2.0])


def test_bad_inputs_name_the_argument():
    with pytest.raises(ValueError, match="excitation"):
        sims.excite(sims.load_params(), "volts")
    with pytest.raises(ValueError, match="models"):
        sims.sim1(models=["quantum"])
    with pytest.raises(ValueError, match="excitation"):
        exps.experiments(excitation="5mm")


def test_crossing_from_scan_interpolates_and_flags():
    f = np.array([1.0, 2.0, 3.0, 4.0])
    assert sims.crossing_from_scan(f, [300, 150, 50, 20]) == pytest.approx(2 + math.log(1.5) / math.log(3))
    assert math.isnan(sims.crossing_from_scan(f, [50, 40, 30, 20]))   # never above
    assert math.isnan(sims.crossing_from_scan(f, [50, 40, 30, 120]))  # ends above


# ------------------------------------------------------------------------------ sim1 (Fig 9-10)

def test_sim1_source_velocity_is_2pi_f_A_not_the_papers(s1):
    c = s1.claim("sim1.source_peak_velocity")
    assert c.ours == pytest.approx(2 * math.pi * 20 * 5e-3, rel=1e-3)
    assert c.ratio == pytest.approx(0.54, abs=0.01)  # chapter: "0.54 times the paper's 1.154 m/s"


def test_sim1_T_below_10pct_only_up_to_07_and_spread_below_2_points(s1):
    bound = paperdata.quoted("sim1.t_max") * 100
    for m, d in s1["summary"].groupby("model"):
        d = d.sort_values("eps2")
        # chapter: "below 10 % holds up to eps2 = 0.7 and fails from 0.8 on"
        assert d[d["eps2"] <= 0.7]["T_pct"].max() < bound <= d[d["eps2"] >= 0.8]["T_pct"].min()
        assert d["T_pct"].max() - d["T_pct"].min() < 2.0                 # "less than 2 points"


def test_sim1_best_eps2_is_the_lower_grid_edge_not_05_06(s1):
    for m in set(s1["summary"]["model"]):
        assert s1.claim("sim1.eps2_best_t", m).ours == min(sims.EPS2_GRID)
        assert s1.claim("sim1.eps2_best_velocity", m).ours == min(sims.EPS2_GRID)
        d = s1["summary"][s1["summary"]["model"] == m].sort_values("eps2")
        assert np.all(np.diff(d["T_pct"]) > 0), f"{m}: T not monotonically rising in eps2"
        assert np.all(np.diff(d["v0_peak_m_s"]) > 0), f"{m}: peak velocity not monotonically rising"


def test_sim1_trend_sign_follows_the_fractional_order():
    # chapter: a = 0.91 < 1 gives a positive storage term and T rising with eps2; the
    # baseline's a = 1.45 > 1 a negative one, larger than the static stiffness, and T falling
    from pneustudy import linear, spring

    for name, rising in (("flanking", True), ("baseline", False)):
        p = sims.load_params(name).operating_point(mass_kg=30, pressure_bar=1.6)
        a, b, w = p.rubber.alpha, p.rubber.b, 2 * math.pi * 20
        storage = b * w**a * math.cos(a * math.pi / 2)
        assert (storage > 0) == rising and (a < 1) == rising
        if not rising:
            assert -storage > spring.static_stiffness(p.operating_point(eps2=0.9))
        T = sims.sim1(name, models=["linear"])["summary"].sort_values("eps2")["T_pct"].to_numpy()
        assert np.all(np.diff(T) > 0) if rising else np.all(np.diff(T) < 0)
        assert linear.natural_frequency_hz(p) > 0


def test_sim1_excitation_reading_changes_T_little():
    a = sims.sim1(PARAM_SET, models=["linear"])["summary"]["T_pct"].to_numpy()
    b = sims.sim1(PARAM_SET, models=["linear"], excitation="peak_velocity")["summary"]["T_pct"].to_numpy()
    assert np.allclose(a, b)  # linear: exactly independent of amplitude


# ------------------------------------------------------------------------------ sim2 (Fig 11-12)

def test_sim2_crossing_between_4_and_5p5_hz_below_papers_6(s2):
    for m in set(s2["scan"]["model"]):
        c = s2.claim("sim2.effective_above", m)
        assert c.paper == 6
        assert 4.0 <= c.ours <= 5.5


def test_sim2_T_at_20hz_about_1p6_times_papers(s2):
    for m in set(s2["scan"]["model"]):
        c = s2.claim("sim2.t_20hz", m)
        assert c.paper == pytest.approx(5.9)
        assert 1.3 <= c.ratio <= 2.0  # chapter: "1.59 times the paper's 5.9 %"
        assert c.difference > 2.0


def test_sim2_velocity_beyond_20hz_is_3p5_times_papers_and_grows(s2):
    for m in set(s2["scan"]["model"]):
        c = s2.claim("sim2.stable_velocity", m)
        assert 3.0 <= c.ratio <= 4.0  # "3.5 times the paper's around 0.1 m/s"
        d = s2["scan"][(s2["scan"]["model"] == m) & (s2["scan"]["freq_hz"] > 20)]
        assert d["v0_peak_m_s"].iloc[-1] > 2 * d["v0_peak_m_s"].iloc[0]  # "not flat: it grows"
    # "the paper's own Table 2 ... would mean 0.28 and 0.37 m/s, not 0.1 m/s"
    t = paperdata.table2().query("mass_kg == 10 and pressure_bar == 1.2").set_index("freq_hz")["sim_pct"]
    A = paperdata.quoted("sim2.amplitude")
    assert 2 * math.pi * 40 * A * t.loc[40.0] / 100 > 2.5 * paperdata.quoted("sim2.stable_velocity")


def test_sim2_notch_at_the_mount_mode_then_a_hump(s2):
    lin = s2["scan"][s2["scan"]["model"] == "linear"].set_index("freq_hz")["T_pct"]
    p = sims.load_params(PARAM_SET).operating_point(mass_kg=30)
    f_mount = math.sqrt(p.rig.mount_stiffness / 30) / (2 * math.pi)
    assert abs(lin.idxmin() - f_mount) <= 1.0 and lin.min() < 3.0      # "a notch of 2.1 % at 12 Hz"
    hump = lin[lin.index > lin.idxmin()]
    assert 40 <= hump.idxmax() <= 55 and hump.max() > 20              # "rises to 25.6 % at 48 Hz"
    assert lin.loc[100.0] < hump.max() / 1.8                          # "before it falls again"


def test_sim2_isolates_already_at_5hz(s2):
    for m in set(s2["scan"]["model"]):
        assert s2.claim("sim2.no_effect_freq", m).ours < 100


def test_sim2_500hz_source_velocity():
    assert 2 * math.pi * 500 * paperdata.quoted("sim2.amplitude") == pytest.approx(15.7, abs=0.05)


@needs_nl
def test_sim2_models_agree_above_10hz(s2):
    sc = s2["scan"]
    lin = sc[sc["model"] == "linear"].set_index("freq_hz")["T_pct"]
    nl = sc[sc["model"] == "nonlinear"].set_index("freq_hz")["T_pct"]
    dev = (nl / lin - 1).abs()
    assert dev[dev.index > 10].max() < 0.02                              # "within 2 % above 10 Hz"
    assert dev.max() > 0.02                                              # "a few per cent lower" below
    f = float(dev.idxmax())
    assert f < 10
    # "the frictionless simulator follows the linear model within 0.2 %"
    p = sims.excite(sims.load_params(PARAM_SET).with_values({"rig.friction": 0.0})).operating_point(
        mass_kg=30, pressure_bar=1.6, eps2=0.5)
    nf = sims.run_summary(p, [f, 5.0], model="nonlinear")["T_pct"].to_numpy()
    assert np.all(np.abs(nf / lin.loc[[f, 5.0]].to_numpy() - 1) < 0.002)


# ------------------------------------------------------------------------------ sim3 (Fig 13)

def test_sim3_quoted_points(s3):
    m = s3.settings["model"]
    lo, hi = s3.claim("sim3.v_low_20hz", m), s3.claim("sim3.v_high_20hz", m)
    assert (lo.paper, hi.paper) == (0.117, 2.458)
    assert 0.3 <= lo.ratio <= 0.5          # "0.39 times the paper's 0.117 m/s"
    assert hi.paper / hi.ours >= 50        # "110 times less"


def test_sim3_pressure_matters_little_payload_more(s3):
    g20 = s3["grid"][np.isclose(s3["grid"]["freq_hz"], 20)]
    by_p = g20.groupby("mass_kg")["v0_peak_m_s"].agg(lambda v: (v.max() - v.min()) / v.mean())
    by_m = g20.groupby("pressure_bar")["v0_peak_m_s"].agg(lambda v: v.max() / v.min())
    assert by_p.max() < 0.08               # "at most 6.9 %"
    assert by_m.min() > 3                  # "a factor 3.3"


def test_sim3_100hz_papers_11p5_for_every_case_payload_independent(s3):
    g = s3["grid"][np.isclose(s3["grid"]["freq_hz"], 100)]
    assert g["T_pct"].between(11.5, 11.5 * 1.2).all()                 # "spans only 11.7-13.5 %"
    c = s3.claim("sim3.t_100hz", s3.settings["model"])
    assert 1.0 <= c.ratio <= 1.15                                     # "1.08 times the paper's"
    r = g.groupby("mass_kg")["T_pct"].mean()
    assert r.loc[10.0] / r.loc[50.0] < 1.25                           # "nearly independent of the payload"
    gb = sims.sim3("baseline", model="linear")["grid"]                # the chapter's contrast
    rb = gb[np.isclose(gb["freq_hz"], 100)].groupby("mass_kg")["T_pct"].mean()
    assert rb.loc[10.0] / rb.loc[50.0] > 4


@needs_nl
def test_sim3_settle_start_unbalanced_case_hits_end_stop():
    from pneustudy import simulate
    from pneustudy.rig import RigError

    base = sims.excite(sims.load_params(PARAM_SET))
    p = base.operating_point(mass_kg=10, pressure_bar=2.0, eps2=0.5)
    with pytest.raises(RigError, match="upper"):
        simulate.simulate(p, freq_hz=20.0, duration=1.0, start="settle")
    p = base.operating_point(mass_kg=50, pressure_bar=1.2, eps2=0.5)
    with pytest.raises(RigError, match="lower"):
        simulate.simulate(p, freq_hz=20.0, duration=1.0, start="settle")
    p = base.operating_point(mass_kg=20, pressure_bar=1.4, eps2=0.5)
    r = simulate.simulate(p, freq_hz=20.0, duration=1.0, start="settle")
    assert r.summary["v_platform_peak_mps"] / 0.117 == pytest.approx(0.56, abs=0.05)  # "0.56 times the paper's"


# ------------------------------------------------------------------------------ experiments (Fig 14-15)

def test_experiment_cases_and_source_peaks(ex):
    pk = ex["peaks"]
    paper = paperdata.experiments()
    assert len(pk) == len(paper) * len(set(pk["model"]))
    assert np.allclose(pk["vi_peak_m_s"], pk["paper_source_peak_m_s"])


def test_experiment_platform_peaks_payload_independent_like_the_papers(ex):
    pk = ex["peaks"]
    r = pk["v0_peak_m_s"] / pk["paper_platform_peak_m_s"]
    light = r[pk["mass_kg"] == 10]
    heavy = r[pk["mass_kg"] == 50]
    assert light.between(0.75, 0.92).all()   # "0.79-0.89 times the paper's"
    assert heavy.between(0.75, 0.92).all()   # "for the 50 kg cases 0.78-0.87 times"
    assert (pk["T_pct"] / pk["paper_t_pct"] - 1).abs().max() < 0.10   # "our T within 10 % of its quoted T"
    b = exps.experiments("baseline", models=["linear"])["peaks"]      # the chapter's contrast
    rb = b["v0_peak_m_s"] / b["paper_platform_peak_m_s"]
    assert rb[b["mass_kg"] == 50].between(0.1, 0.3).all()            # "only 0.17-0.21 times"


def test_paper_peak_ratio_exceeds_quoted_T():
    e = paperdata.experiments()
    gap = 100 * e["platform_peak_velocity_m_s"] / e["source_peak_velocity_m_s"] - e["t_quoted_pct"]
    assert (gap > 1.0).all()


def test_table2_frame_columns_and_paper_columns_exact():
    t2 = exps.table2(PARAM_SET, model="nonlinear")
    assert int((t2["err_vs_exp_pct"].abs() <= 20).sum()) == 10   # printed by the chapter
    for c in exps.TABLE2_COLUMNS:
        assert c in t2.columns
    paper = paperdata.table2()
    assert (t2["paper_sim_pct"].to_numpy() == paper["sim_pct"].to_numpy()).all()
    assert (t2["paper_exp_pct"].to_numpy() == paper["exp_pct"].to_numpy()).all()


# ------------------------------------------------------------------------------ plotting

def test_every_figure_has_labelled_axes_with_units(s1, s2, s3, ex):
    import matplotlib.pyplot as plt

    t2 = exps.table2(PARAM_SET)
    figs = [plotting.fig9_traces(s1["traces"]), plotting.fig10_vs_eps2(s1["summary"]),
            plotting.fig11_traces(s2["traces"]), plotting.fig12_frequency(s2["scan"]),
            plotting.fig13_grid(s3["grid"], marks=s3["marks"], t100_pct=11.5),
            plotting.fig_experiment_traces(ex["traces"], 40.0, paper=ex["paper"]),
            plotting.fig_experiment_traces(ex["traces"], 100.0), plotting.parity(t2),
            plotting.paper_vs_ours(s2.comparison), plotting.paper_vs_ours(ex.comparison),
            plotting.residual_heatmap(pd.DataFrame({"a": [10.0, -30.0], "b": [150.0, 5.0]},
                                                   index=["40 Hz 10 kg 1.2 bar", "3 Hz 10 kg 1.2 bar"]))]
    try:
        for f in figs:
            assert plotting.unlabelled_axes(f) == []
    finally:
        for f in figs:
            plt.close(f)


def test_fig11_shares_one_axis_and_magnifies_a_small_platform(s2):
    """Source and platform on one scale per panel (no twin axes that make them look alike)."""
    import matplotlib.pyplot as plt

    fig = plotting.fig11_traces(s2["traces"])
    try:
        panels = [ax for ax in fig.axes if ax.get_visible()]
        assert len(panels) == len(set(s2["traces"]["freq_hz"]))
        for ax in panels:
            labels = [ln.get_label() for ln in ax.get_lines()]
            src = next(ln for ln in ax.get_lines() if ln.get_label() == "source")
            plat = [ln for ln in ax.get_lines() if ln.get_label().startswith("platform, ")]
            ratio = max(np.abs(ln.get_ydata()).max() for ln in plat) / np.abs(src.get_ydata()).max()
            assert any(lab.startswith("platform x ") for lab in labels) == (ratio < 0.08), (labels, ratio)
    finally:
        plt.close(fig)


def test_paper_vs_ours_has_one_row_per_quantity(s2):
    import matplotlib.pyplot as plt

    fig = plotting.paper_vs_ours(s2.comparison)
    try:
        ax = fig.axes[0]
        ok = s2.comparison[(s2.comparison["ours"] / s2.comparison["paper"]) > 0]
        assert len(ax.get_yticks()) == ok["quantity"].nunique()
    finally:
        plt.close(fig)


def test_unlabelled_axes_catches_a_missing_unit():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel("time")
    ax.set_ylabel("velocity (m/s)")
    try:
        assert plotting.unlabelled_axes(fig) == ["0: x"]
    finally:
        plt.close(fig)


def test_residual_heatmap_candidates_as_rows_transposes_and_writes_every_value():
    import matplotlib.pyplot as plt

    err = pd.DataFrame({"a": [10.0, -30.0, -0.2], "b": [150.0, 5.0, np.nan]},
                       index=["40 Hz\n10 kg", "3 Hz\n10 kg", "7 Hz\n10 kg"])
    fig = plotting.residual_heatmap(err, candidates_as_rows=True)
    try:
        ax = fig.axes[0]
        assert [t.get_text() for t in ax.get_yticklabels()] == ["a", "b"]
        assert [t.get_text() for t in ax.get_xticklabels()] == list(err.index)
        texts = sorted(t.get_text() for t in ax.texts)
        assert texts == sorted(["+10", "-30", "0", "+150", "+5"])      # NaN left blank, -0.2 is "0"
        assert ax.get_ylabel().startswith("candidate") and plotting.unlabelled_axes(fig) == []
    finally:
        plt.close(fig)
