"""Reconciling Table 2: the inconsistencies, the candidates, the adopted set and the CLI.

The counts asserted here are the claims of book/table2.md; the paper's numbers are read
from data/paper through pneustudy.paperdata.
"""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest

from pneustudy import calibrate, cli, paperdata
from pneustudy.studies import table2 as t2

#: Claims of the chapter about the adopted set.
ADOPTED_WITHIN_20_EXP = 10
ADOPTED_WITHIN_10_SIM = 6


@pytest.fixture(scope="module")
def adopted() -> pd.DataFrame:
    return t2.table2_frame("adopted")


def test_adopted_counts(adopted):
    t = paperdata.table2()
    err_exp = 100 * (adopted["model_pct"] - t["exp_pct"]) / t["exp_pct"]
    err_sim = 100 * (adopted["model_pct"] - t["sim_pct"]) / t["sim_pct"]
    assert int((err_exp.abs() <= 20).sum()) == ADOPTED_WITHIN_20_EXP
    assert int((err_sim.abs() <= 10).sum()) == ADOPTED_WITHIN_10_SIM
    # the one row outside 20 %: 3 Hz, under-predicted
    bad = adopted[err_exp.abs() > 20]
    assert bad["freq_hz"].tolist() == [3.0] and float(bad["err_vs_exp_pct"].iloc[0]) < -20
    assert np.allclose(err_exp, adopted["err_vs_exp_pct"]) and np.allclose(err_sim, adopted["err_vs_sim_pct"])


def test_adopted_is_plausible_and_recorded():
    meta = calibrate.read_meta("adopted")
    assert meta["model"] == t2.ADOPTED
    from pneustudy import params

    p = params.load("adopted")
    keys = ("rubber.alpha", "rubber.b", "rubber.thickness", "rig.platform_mass", "rig.mount_stiffness",
            "rig.mount_damping_ratio")
    for key in keys:
        lo, hi, _ = t2.PLAUSIBLE[key]
        assert lo <= p.get(key) <= hi, key
        assert p.provenance[key].source == "calibrated", key
    assert not [k for k in meta if k.startswith("extra_")]  # the mount is a field, not an extra
    assert meta["free"].split(", ") == list(t2.CANDIDATES[t2.ADOPTED].free)
    assert len(meta["residual_pct"]) == 11
    assert np.allclose(meta["model_pct"], t2.table2_frame("adopted")["model_pct"], rtol=1e-6)


def test_adopted_table_is_the_linear_model_itself(adopted):
    from pneustudy import linear, params

    a = params.load("adopted")
    T = [100 * linear.transmissibility(a.operating_point(mass_kg=r.mass_kg, pressure_bar=r.pressure_bar),
                                       [r.freq_hz])[0] for r in adopted.itertuples()]
    assert adopted["model_pct"].to_numpy() == pytest.approx(T, rel=1e-14)
    lin = t2.table2_frame("adopted", model="linear")
    assert lin["model_pct"].to_numpy() == pytest.approx(T, rel=1e-14)


#: Claims of the chapter about the adopted set simulated nonlinearly.
NONLINEAR_WITHIN_20_EXP = 10
NONLINEAR_WITHIN_10_SIM = 8


def test_adopted_nonlinear_table_counts_and_closeness(adopted):
    nl = t2.table2_frame("adopted", model="nonlinear")
    assert list(nl.columns) == t2.TABLE2_COLUMNS
    assert int((nl["err_vs_exp_pct"].abs() <= 20).sum()) == NONLINEAR_WITHIN_20_EXP
    assert int((nl["err_vs_sim_pct"].abs() <= 10).sum()) == NONLINEAR_WITHIN_10_SIM
    d = (nl["model_pct"] / adopted["model_pct"] - 1).abs() * 100
    assert 0.5 < d.max() < 2.5                       # the chapter prints it: friction lowers T a little
    i = int(d.idxmax())
    assert adopted.loc[i, "mass_kg"] == 50           # "most for 50 kg"
    from pneustudy import params

    nl0 = t2.table2_frame(params.load("adopted").with_values({"rig.friction": 0.0}), model="nonlinear")
    assert (nl0["model_pct"] / adopted["model_pct"] - 1).abs().max() < 0.002   # "within 0.2 %"
    moved = (adopted["err_vs_sim_pct"].abs() > 10) & (nl["err_vs_sim_pct"].abs() <= 10)
    assert adopted.loc[moved, "freq_hz"].tolist() == [40.0, 10.0]                # "two rows ... move"


def test_h0_slack_candidate_cannot_lift_3hz():
    res = t2.fit_candidate("h0_slack", "exp", starts=2, seed=0)
    assert res.count_within(20) == 10
    row3 = res.rows[res.rows["freq_hz"] == 3.0]["err_pct"].iloc[0]
    assert row3 < -40                                      # still 44 % low
    assert res.rss >= t2.fit_candidate(t2.ADOPTED, "exp", starts=1).rss - 1e-3
    prof = t2.h0_profile([0.048, 0.055])
    e7 = prof.set_index(["h0_mm", "freq_hz"])["err_vs_exp_pct"]
    assert e7[(55.0, 7.0)] < e7[(48.0, 7.0)] - 15          # slack hits 7 Hz first
    assert e7[(55.0, 3.0)] < -35                           # ... while 3 Hz stays far off


def test_paper_columns_equal_data(adopted):
    t = paperdata.table2()
    assert list(adopted.columns) == t2.TABLE2_COLUMNS
    assert adopted["paper_sim_pct"].tolist() == t["sim_pct"].tolist()
    assert adopted["paper_exp_pct"].tolist() == t["exp_pct"].tolist()
    assert adopted[["freq_hz", "mass_kg", "pressure_bar"]].to_numpy().tolist() == \
        t[["freq_hz", "mass_kg", "pressure_bar"]].to_numpy().tolist()


def test_cli_csv_paper_columns_exact(tmp_path):
    out = tmp_path / "t2.csv"
    assert cli.main(["table2", "--format", "csv", "--out", str(out)]) == 0
    got = pd.read_csv(out)
    raw = pd.read_csv(paperdata.PAPER_DIR / "table2.csv")
    assert list(got.columns) == t2.TABLE2_COLUMNS
    assert got["paper_sim_pct"].tolist() == raw["sim_pct"].tolist()
    assert got["paper_exp_pct"].tolist() == raw["exp_pct"].tolist()
    assert got["freq_hz"].tolist() == raw["freq_hz"].tolist()


def test_cli_bad_set_exit_2(capsys):
    assert cli.main(["table2", "--set", "no_such_set"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no_such_set" in err


def test_inconsistency_mass():
    df = t2.mass_ratio_check()
    assert (df["paper_exp_ratio"] > 0.78).all() and (df["paper_sim_ratio"] > 0.84).all()
    assert np.allclose(df["model_ratio"], 0.2, atol=0.03)


def test_inconsistency_alpha():
    df = t2.alpha_needed()
    assert (df["alpha"] > 1.3).all()
    row = df[(df.mass_kg == 10) & (df.pressure_bar == 1.2) & (df.column == "exp")].iloc[0]
    assert row["ratio"] == pytest.approx(12.6 / 23.6)


def test_inconsistency_low_frequency_bound():
    exp = t2.low_frequency_bound("exp")
    assert (exp["max_abs_err_pct"] > 29.0).all()       # no single resonance within 20 % of experiment
    sim = t2.low_frequency_bound("sim")
    assert sim["max_abs_err_pct"].min() == pytest.approx(20.0, abs=0.5)


def test_two_mass_wide_fits_all_rows_but_is_implausible():
    res = t2.fit_candidate("two_mass", "exp", starts=4, seed=0)  # as in book/table2.md
    assert res.count_within(20) == 11
    ok, why = t2.plausibility(res)
    assert not ok and any("mount_stiffness" in w for w in why)


def test_parity_plot_labels(adopted):
    import matplotlib

    matplotlib.use("Agg")
    ax = t2.parity_plot(adopted)
    assert ax.get_xlabel() == "paper T (%)" and ax.get_ylabel() == "model T (%)"


def test_bad_inputs():
    with pytest.raises(ValueError, match="unknown parameter set"):
        t2.table2_frame("no_such_set")
    with pytest.raises(ValueError, match="candidate"):
        t2.fit_candidate("astrology")
    with pytest.raises(ValueError, match="column"):
        t2.low_frequency_bound("both")
