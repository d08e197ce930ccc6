"""The claims of the chapters sim1, sim2, sim3 and experiments, against data/paper.

Each test states the claim its chapter makes, in the chapter's words, with the chapter's
tolerance; if the numbers move so that a chapter's sentence stops being true, a test fails.
Parameter set: baseline (the chapters' PARAM_SET).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneustudy import paperdata, plotting
from pneustudy.studies import experiments as exps
from pneustudy.studies import simulations as sims

NONLINEAR = "nonlinear" in sims.available_models()
needs_nl = pytest.mark.skipif(not NONLINEAR, reason="pneustudy.simulate not importable")


@pytest.fixture(scope="module")
def s1():
    return sims.sim1("baseline")


@pytest.fixture(scope="module")
def s2():
    return sims.sim2("baseline")


@pytest.fixture(scope="module")
def s3():
    return sims.sim3("baseline")


@pytest.fixture(scope="module")
def ex():
    return exps.experiments("baseline")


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


def test_sim1_T_below_10pct_and_spread_below_1p5_points(s1):
    for m, d in s1["summary"].groupby("model"):
        assert d["T_pct"].max() < paperdata.quoted("sim1.t_max") * 100   # "below 10 % holds"
        assert d["T_pct"].max() - d["T_pct"].min() < 1.5                 # "less than 1.5 points"


def test_sim1_best_eps2_is_the_grid_edge_not_05_06(s1):
    for m in set(s1["summary"]["model"]):
        assert s1.claim("sim1.eps2_best_t", m).ours == max(sims.EPS2_GRID)
        assert s1.claim("sim1.eps2_best_velocity", m).ours == max(sims.EPS2_GRID)
        d = s1["summary"][s1["summary"]["model"] == m].sort_values("eps2")
        assert np.all(np.diff(d["T_pct"]) < 0), f"{m}: T not monotonically falling in eps2"
        assert np.all(np.diff(d["v0_peak_m_s"]) < 0), f"{m}: peak velocity not monotonically falling"


def test_sim1_excitation_reading_changes_T_little():
    a = sims.sim1("baseline", models=["linear"])["summary"]["T_pct"].to_numpy()
    b = sims.sim1("baseline", models=["linear"], excitation="peak_velocity")["summary"]["T_pct"].to_numpy()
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


def test_sim2_velocity_beyond_20hz_has_papers_order_but_grows(s2):
    for m in set(s2["scan"]["model"]):
        c = s2.claim("sim2.stable_velocity", m)
        assert abs(c.ratio - 1) <= 0.3  # "has the paper's order, around 0.1 m/s"
        d = s2["scan"][(s2["scan"]["model"] == m) & (s2["scan"]["freq_hz"] > 20)]
        assert d["v0_peak_m_s"].iloc[-1] > 2 * d["v0_peak_m_s"].iloc[0]  # "not flat: it grows"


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
    assert dev[dev.index > 10].max() < 0.02


# ------------------------------------------------------------------------------ sim3 (Fig 13)

def test_sim3_quoted_points(s3):
    m = s3.settings["model"]
    lo, hi = s3.claim("sim3.v_low_20hz", m), s3.claim("sim3.v_high_20hz", m)
    assert (lo.paper, hi.paper) == (0.117, 2.458)
    assert 0.5 <= lo.ratio <= 1.0          # "0.74 times the paper's 0.117 m/s"
    assert hi.paper / hi.ours >= 10        # "15 times less"


def test_sim3_pressure_hardly_matters_payload_does(s3):
    g20 = s3["grid"][np.isclose(s3["grid"]["freq_hz"], 20)]
    by_p = g20.groupby("mass_kg")["v0_peak_m_s"].agg(lambda v: (v.max() - v.min()) / v.mean())
    by_m = g20.groupby("pressure_bar")["v0_peak_m_s"].agg(lambda v: v.max() / v.min())
    assert by_p.max() < 0.05
    assert by_m.min() > 3


def test_sim3_100hz_papers_11p5_near_our_10kg_cases_only(s3):
    g = s3["grid"][np.isclose(s3["grid"]["freq_hz"], 100)]
    t10 = g[g["mass_kg"] == 10]["T_pct"]
    assert abs(t10.mean() - 11.5) < 2.5
    assert g[g["mass_kg"] > 10]["T_pct"].max() < 11.5 * 0.7
    assert s3.claim("sim3.t_100hz", s3.settings["model"]).ours < 11.5 / 2


@needs_nl
def test_sim3_settle_start_unbalanced_case_hits_end_stop():
    from pneustudy import simulate
    from pneustudy.rig import RigError

    p = sims.excite(sims.load_params("baseline")).operating_point(mass_kg=10, pressure_bar=2.0, eps2=0.5)
    with pytest.raises(RigError, match="upper"):
        simulate.simulate(p, freq_hz=20.0, duration=1.0, start="settle")
    p = sims.excite(sims.load_params("baseline")).operating_point(mass_kg=20, pressure_bar=1.4, eps2=0.5)
    r = simulate.simulate(p, freq_hz=20.0, duration=1.0, start="settle")
    assert r.summary["v_platform_peak_mps"] == pytest.approx(0.117, rel=0.15)  # "close to the paper's"


# ------------------------------------------------------------------------------ experiments (Fig 14-15)

def test_experiment_cases_and_source_peaks(ex):
    pk = ex["peaks"]
    paper = paperdata.experiments()
    assert len(pk) == len(paper) * len(set(pk["model"]))
    assert np.allclose(pk["vi_peak_m_s"], pk["paper_source_peak_m_s"])


def test_experiment_platform_peaks_light_close_heavy_far(ex):
    pk = ex["peaks"]
    r = pk["v0_peak_m_s"] / pk["paper_platform_peak_m_s"]
    light = r[pk["mass_kg"] == 10]
    heavy = r[pk["mass_kg"] == 50]
    assert light.between(0.6, 1.0).all()   # "0.65-0.87 times the paper's"
    assert heavy.between(0.1, 0.3).all()   # "only 0.17-0.21 times"


def test_paper_peak_ratio_exceeds_quoted_T():
    e = paperdata.experiments()
    gap = 100 * e["platform_peak_velocity_m_s"] / e["source_peak_velocity_m_s"] - e["t_quoted_pct"]
    assert (gap > 1.0).all()


def test_table2_frame_columns_and_paper_columns_exact():
    t2 = exps.table2("baseline")
    if t2 is None:
        t2 = exps.table2_fallback("baseline", models=["linear"])
    for c in exps.TABLE2_COLUMNS:
        assert c in t2.columns
    paper = paperdata.table2()
    assert (t2["paper_sim_pct"].to_numpy() == paper["sim_pct"].to_numpy()).all()
    assert (t2["paper_exp_pct"].to_numpy() == paper["exp_pct"].to_numpy()).all()


# ------------------------------------------------------------------------------ plotting

def test_every_figure_has_labelled_axes_with_units(s1, s2, s3, ex):
    import matplotlib.pyplot as plt

    t2 = exps.table2_fallback("baseline", models=["linear"])
    figs = [plotting.fig9_traces(s1["traces"]), plotting.fig10_vs_eps2(s1["summary"]),
            plotting.fig11_traces(s2["traces"]), plotting.fig12_frequency(s2["scan"]),
            plotting.fig13_grid(s3["grid"], marks=s3["marks"], t100_pct=11.5),
            plotting.fig_experiment_traces(ex["traces"], 40.0, paper=ex["paper"]),
            plotting.fig_experiment_traces(ex["traces"], 100.0), plotting.parity(t2)]
    try:
        for f in figs:
            assert plotting.unlabelled_axes(f) == []
    finally:
        for f in figs:
            plt.close(f)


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
