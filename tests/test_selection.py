"""Model selection for Table 2: gates, the adoption rule, the stored candidates table, the CLI.

The stored table (data/candidates/) is the result of `pneustudy table2 --candidates
--recompute`; a refit of one candidate here must reproduce its stored row.
"""

from __future__ import annotations

import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pandas as pd
import pytest

from pneustudy import calibrate, cli, params, spring
from pneustudy.calibrate import Extra, ModelSpec
from pneustudy.studies import selection
from pneustudy.studies import table2 as t2


@pytest.fixture(scope="module")
def stored() -> pd.DataFrame:
    return selection.candidates_table()[0]


def test_adoption_rule_scores_loo_and_lofo_and_reports_ties():
    tab = pd.DataFrame({"candidate": ["a", "b", "c", "d"], "gates_ok": [False, True, True, True],
                        "loo_max_err_pct": [1.0, 30.0, 20.0, 25.0], "lofo_max_err_pct": [1.0, 31.0, 90.0, 26.0],
                        "n_params": [2, 3, 5, 4], "aicc": [0.0, 0.0, -5.0, 1.0]})
    # c has the best LOO but its LOFO (90 %) is its score; d (26 %) beats b (31 %) by more than the tolerance
    assert list(selection.score(tab)) == [1.0, 31.0, 90.0, 26.0]
    assert selection.adoption_rule(tab) == "d" and "adopts `d`" in selection.outcome(tab)
    # within TIE_PCT: a tie, reported, and nothing adopted
    tied = tab.assign(loo_max_err_pct=[1.0, 20.0, 20.0, 25.0],
                      lofo_max_err_pct=[1.0, 26.0 + 0.9 * selection.TIE_PCT, 90.0, 26.0])
    r = selection.ranking(tied)
    assert list(r["candidate"]) == ["d", "b", "c"] and list(r["tied_with_best"]) == [True, True, False]
    assert selection.adoption_rule(tied) is None and "tie" in selection.outcome(tied)
    assert selection.adoption_rule(tab.assign(gates_ok=False)) is None
    assert "no single candidate is adopted" in selection.outcome(tab.assign(gates_ok=False))


def test_a_parameter_on_its_bound_goes_to_the_profile_and_fails():
    """floor_nr_1s with rubber.thickness fixed on its lower fitting bound: the Jacobian standard
    error is small, but the profile has no side below the bound, so the gate fails."""
    c = selection.all_candidates()["floor_nr_1s"]
    lo, hi = c.bounds["rubber.thickness"]
    assert selection.at_bound(c, {"rubber.thickness": lo, "floor_t40": 0.2, "floor_beta": 0.4}) == \
        ["rubber.thickness"]
    assert selection.at_bound(c, {"rubber.thickness": 0.5 * (lo + hi), "floor_t40": 0.2, "floor_beta": 0.4}) == []
    assert selection.at_bound(c, {"rubber.thickness": hi * (1 - 1e-6), "floor_t40": 0.2, "floor_beta": 0.4}) == \
        ["rubber.thickness"]


def test_loss_factor_of_a_kelvin_voigt_rubber_is_b_w_over_kx_at_100hz():
    p = params.load("baseline").with_values({"rubber.alpha": 1.0, "rubber.b": 30.0})
    res = calibrate.FitResult(p, {}, {}, [], calibrate.LINEAR, "exp", pd.DataFrame(), 0, 0, 11, 0, 0, 0, 0, {},
                              pd.DataFrame(), pd.DataFrame(), [], pd.DataFrame())
    kx = spring.rubber_stiffness(p.geometry, p.rubber)
    assert selection.loss_factor_max(res) == pytest.approx(30.0 * 2 * math.pi * 100 / kx, rel=1e-9)


def test_b_from_eta_gives_that_loss_factor_at_100hz():
    p = params.load("baseline").with_values({"rubber.alpha": 0.7})
    b = selection.rubber_b_from_eta(p, 0.6)
    kx = spring.rubber_stiffness(p.geometry, p.rubber)
    assert spring.loss_tangent(kx, b, 0.7, [2 * math.pi * 100])[0] == pytest.approx(0.6, rel=1e-12)
    with pytest.raises(ValueError, match="eta100"):
        selection.rubber_b_from_eta(p.with_values({"rubber.alpha": 0.1}), 0.9)


def test_undeclared_hypothesis_fails_its_gate():
    spec = ModelSpec("x", t2.CANDIDATES["paper"].model.predict, {"mystery": Extra(1.0, 0.0, 2.0)})
    c = t2.Candidate("x", "x", spec, t2.BASE_FREE + ("mystery",), t2.BASE_BOUNDS)
    r = t2.fit_candidate(c, "exp", starts=1, max_nfev=20)
    g = selection.gates("x", c, r, with_profile=False)
    assert not g["gate_hypotheses"] and "undeclared hypothesis: mystery" in g["why"] and not g["gates_ok"]


def test_cli_candidates_refuses_protocol_and_lone_recompute():
    for argv in (["table2", "--candidates", "--protocol", "paper"], ["table2", "--recompute"]):
        err = io.StringIO()
        with redirect_stderr(err), redirect_stdout(io.StringIO()):
            rc = cli.main(argv)
        assert rc == 2 and err.getvalue().count("\n") == 1


def test_sdof_under_the_paper_protocol_reaches_the_low_rows():
    """A single light resonance, 1 s from rest: the steady-state bound does not hold."""
    steady = t2.low_frequency_bound("sim")["max_abs_err_pct"].min()
    paper = selection.low_frequency_bound_paper("sim")["max_abs_err_pct"].iloc[0]
    assert paper < 10 < steady


def test_paper_set_is_the_best_reading_calibrated_on_the_simulated_column():
    from pneustudy.studies import readings

    meta = calibrate.read_meta("paper")
    tab, status = readings.readings_table()
    assert "read from" in status and meta["target"] == "sim" and meta["reading"] == tab.iloc[0]["reading"]
    assert tab.iloc[0]["reading"] in readings.READINGS and len(tab) == len(readings.READINGS)
    p = params.load("paper")
    for key in readings.READINGS[meta["reading"]].free:
        assert p.provenance[key].source == "calibrated" and "simulated column" in p.provenance[key].note
    assert p.rig.platform_mass == 0 and not p.rig.has_mount          # the paper's one-mass rig


def test_refit_of_the_paper_reading_reproduces_paper_toml():
    from pneustudy.studies import readings

    meta = calibrate.read_meta("paper")
    tab = readings.readings_table()[0].set_index("reading")
    res = readings.fit_reading(meta["reading"], starts=int(tab.loc[meta["reading"], "starts"]))
    assert res.rss == pytest.approx(meta["rss"], rel=1e-6)
    assert res.count_within(10) == tab.loc[meta["reading"], "within_10"]
    assert res.rows["model_pct"].to_numpy() == pytest.approx(meta["model_pct"], rel=1e-5)


def test_cli_paper_set_paper_protocol(tmp_path):
    from pneustudy.studies import readings

    out = tmp_path / "paper.csv"
    assert cli.main(["table2", "--set", "paper", "--protocol", "paper", "--format", "csv", "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert list(df.columns) == t2.TABLE2_COLUMNS and len(df) == 11
    best = readings.readings_table()[0].iloc[0]
    assert int((df["err_vs_sim_pct"].abs() <= 10).sum()) == best["within_10"]


def test_stored_table_has_every_candidate_the_rule_and_the_cli_columns(stored):
    assert list(stored["candidate"]) == list(selection.all_candidates())
    assert len(stored) >= 12
    assert set(selection.CLI_COLUMNS) <= set(stored.columns)
    winner = selection.adoption_rule(stored)
    assert stored["adopted"].sum() == (0 if winner is None else 1)
    if winner is not None:
        row = stored.set_index("candidate").loc[winner]
        assert row["gates_ok"] and row["gate_loss"] and row["gate_ranges"] and row["gate_identifiable"]
        assert row["gate_hypotheses"] and row["gate_runnable"]
    # every gate column is consistent with gates_ok
    g = stored[["gate_loss", "gate_ranges", "gate_hypotheses", "gate_identifiable", "gate_runnable"]].all(axis=1)
    assert (g == stored["gates_ok"]).all()
    # the gates are uniform: a parameter at a bound passes only through a bounded profile
    for r in stored.itertuples():
        if isinstance(r.at_bound, str) and r.at_bound:
            assert (not r.gate_identifiable) or r.profile_ok is True
        cand = selection.all_candidates()[r.candidate]
        assert (r.at_bound if isinstance(r.at_bound, str) else "") == \
            ", ".join(selection.at_bound(cand, json.loads(r.values)))
    # the provenance says which rows are stale (fewer starts than the budget, or older gates)
    meta = json.loads(selection.STORE_META.read_text())
    stale = {k for k, v in meta["candidates"].items()
             if v["gates"] != selection.GATES_VERSION or v["n_starts"] < selection.STARTS
             or v.get("loo_lofo_starts", v["n_starts"]) < selection.STARTS}
    assert dict(zip(stored["candidate"], stored["loo_lofo_starts"])) == \
        {k: v.get("loo_lofo_starts", v["n_starts"]) for k, v in meta["candidates"].items()}
    assert set(meta["stale"]) == stale and set(meta["candidates"]) == set(stored["candidate"])
    assert dict(zip(stored["candidate"], stored["n_starts"])) == {k: v["n_starts"] for k, v in meta["candidates"].items()}
    assert (stored["loo_max_err_pct"] >= 0).all()
    for r in stored.itertuples():
        e = np.abs(json.loads(r.loo_err_pct))
        assert r.loo_within20 == int(np.sum(e <= 20 + 1e-9)) and r.loo_max_err_pct == pytest.approx(e.max(), abs=1e-3)


def test_a_refit_reproduces_the_stored_row(stored):
    """The quickest row that is not stale: the full fit, LOO and LOFO recomputed from scratch."""
    stale = set(json.loads(selection.STORE_META.read_text())["stale"])
    fresh = stored[~stored["candidate"].isin(stale)].sort_values(["n_params", "seconds"])
    assert len(fresh), "every stored row is stale"
    key = fresh.iloc[0]["candidate"]
    row = stored.set_index("candidate").loc[key]
    ev = selection.evaluate(key, bootstrap=0, starts=int(row["n_starts"]))
    r = ev.row()
    assert r["rss"] == pytest.approx(row["rss"], rel=1e-6)
    assert r["aicc"] == pytest.approx(row["aicc"], rel=1e-6, abs=1e-6)
    assert r["in_sample_within20"] == row["in_sample_within20"]
    assert r["loo_within20"] == row["loo_within20"]
    assert r["loo_max_err_pct"] == pytest.approx(row["loo_max_err_pct"], rel=1e-4)
    assert r["lofo_max_err_pct"] == pytest.approx(row["lofo_max_err_pct"], rel=1e-4)
    assert bool(r["gates_ok"]) == bool(row["gates_ok"])


def test_first_pass_set_fails_the_loss_factor_gate_and_predicts_worse_than_it_fits(stored):
    row = stored.set_index("candidate").loc["two_mass_phys"]
    assert row["loss_factor"] > 1 and not row["gate_loss"]
    assert row["in_sample_within20"] == 10 and row["loo_within20"] == 8
    # it predicts worse than it fits, and worst when a whole frequency is left out
    assert row["in_sample_max_err_pct"] < row["loo_max_err_pct"] < row["lofo_max_err_pct"]


def test_flanking_toml_is_its_candidates_fit_and_says_whether_the_rule_adopts_it(stored):
    """data/params/flanking.toml is the fit of the candidate its [meta] names (fitted values
    calibrated, fixed ones assumed), and its [meta] selection is what the rule gives now: that
    candidate, or 'none' when no single candidate is adopted."""
    winner = selection.adoption_rule(stored)
    meta = calibrate.read_meta("flanking")
    assert meta["selection"] == (winner if winner is not None else "none")
    key = meta["candidate"]
    assert meta["model"] == key and (winner is None or key == winner)
    row = stored.set_index("candidate").loc[key]
    assert meta["protocol"] == selection.protocol_of(key)
    assert float(meta["loo_max_err_pct"]) == pytest.approx(row["loo_max_err_pct"], rel=1e-4)
    assert meta["rss"] == pytest.approx(row["rss"], rel=1e-6)
    pset = params.load("flanking")
    values = json.loads(row["values"])
    cand = selection.all_candidates()[key]
    for k, v in values.items():
        if k in cand.model.extras:
            assert meta[f"extra_{k}"] == pytest.approx(v, rel=1e-6)
        else:
            assert pset.get(k) == pytest.approx(v, rel=1e-6) and pset.provenance[k].source == "calibrated"
    for k, (v, reason) in selection.FIXED.items():
        if k in cand.start:
            assert pset.get(k) == pytest.approx(v) and pset.provenance[k].source == "assumed"
            assert pset.provenance[k].note == reason
    if winner is not None:  # no gate-passing candidate scores better
        ok = stored[stored["gates_ok"].astype(bool)]
        assert float(selection.score(stored[stored["candidate"] == key]).iloc[0]) == selection.score(ok).min()


def test_the_flanking_sets_candidate_refits_to_its_stored_row(stored):
    """The candidate of flanking.toml: its fit, LOO, LOFO and gates recomputed from scratch
    (same starts) reproduce its stored row."""
    key = calibrate.read_meta("flanking")["candidate"]
    row = stored.set_index("candidate").loc[key]
    r = selection.evaluate(key, bootstrap=0, starts=int(row["n_starts"])).row()
    assert r["rss"] == pytest.approx(row["rss"], rel=1e-6)
    assert r["in_sample_within20"] == row["in_sample_within20"] and r["loo_within20"] == row["loo_within20"]
    assert r["loo_max_err_pct"] == pytest.approx(row["loo_max_err_pct"], rel=1e-4)
    assert r["lofo_max_err_pct"] == pytest.approx(row["lofo_max_err_pct"], rel=1e-4)
    assert r["gates_ok"] == bool(row["gates_ok"])
    assert r["at_bound"] == (row["at_bound"] if isinstance(row["at_bound"], str) else "")


def test_cli_candidates_reads_and_says_so():
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = cli.main(["table2", "--candidates", "--format", "csv"])
    assert rc in (0, None)
    df = pd.read_csv(io.StringIO(out.getvalue()))
    assert list(df.columns) == selection.CLI_COLUMNS and len(df) >= 12
    assert "read from data/candidates/" in err.getvalue() and "--recompute" in err.getvalue()


def test_time_integral_reading_is_unstable_at_the_baseline_rubber():
    """Eq 21-22 integrated over time (readings' time-integral reading) at the baseline rubber
    (a = 1.45): a pole in the right half-plane, as the table2 chapter states."""
    from pneustudy import params
    from pneustudy.studies import readings

    poles = readings.time_integral_poles(params.load("baseline"))
    assert poles.real.max() > 1.0


def test_floor_size_is_the_floor_times_the_quoted_source_velocity():
    meta = calibrate.read_meta("flanking")
    fl = selection.floor_size("flanking").set_index("freq_hz")
    src = paperdata_experiments_source()
    t40, beta = float(meta["extra_floor_t40"]), float(meta["extra_floor_beta"])
    for f, r in fl.iterrows():
        assert r.floor_pct == pytest.approx(100 * t40 * (f / 40) ** -beta, rel=1e-12)
        v = r.floor_pct / 100 * src[f] / math.sqrt(2)          # peak -> RMS
        assert r.floor_rms_m_s == pytest.approx(v, rel=1e-12)
        assert r.floor_rms_g == pytest.approx(2 * math.pi * f * v / 9.81, rel=1e-9)     # units.G
    assert (fl.floor_rms_g > 1).all()   # the chapter's claim: several g, not a sensor's noise
    with pytest.raises(ValueError, match="no measurement floor"):
        selection.floor_size("two_mass_phys")


def paperdata_experiments_source():
    from pneustudy import paperdata

    return paperdata.experiments().groupby("freq_hz")["source_peak_velocity_m_s"].first()


def test_protocol_assumption_rows_are_the_set_as_fitted_and_its_steady_twin():
    pa = selection.protocol_assumption("flanking")
    assert pa["paper_pct"].to_numpy() == pytest.approx(t2.table2_frame("flanking")["model_pct"].to_numpy(), rel=1e-9)
    hi = pa[pa.freq_hz >= 40]                      # far above the resonance the transient is gone in 1 s
    assert hi["steady_pct"].to_numpy() == pytest.approx(hi["paper_pct"].to_numpy(), rel=0.01)
    lo = pa[pa.freq_hz < 40]
    assert (np.abs(lo["steady_pct"] / lo["paper_pct"] - 1) > 0.05).all()   # the low rows hang on the protocol
    with pytest.raises(ValueError, match="steady-state twin"):
        selection.protocol_assumption("two_mass_phys")


def test_family_summary_rows_are_the_members_candidates_and_sets(stored):
    fam = params.load_family("experiment")
    fs = t2.family_summary("experiment", stored, with_claims=False)
    assert list(fs["member"]) == list(fam)
    by = stored.set_index("candidate")
    for r in fs.itertuples():
        info = fam.info[r.member]
        c = by.loc[info.candidate]
        assert (r.loo_max_err_pct, r.lofo_max_err_pct, r.loo_within20) == \
            (c.loo_max_err_pct, c.lofo_max_err_pct, c.loo_within20)
        t = t2.table2_frame(info.set_name, protocol=info.protocol)
        assert r.exp_within20 == int((t.err_vs_exp_pct.abs() <= 20).sum())


def test_screen_keeps_loo_lofo_and_marks_them_stale(tmp_path, monkeypatch):
    """screen_store refits with the full budget and re-gates; the LOO/LOFO it keeps were computed
    with their own starts, and the provenance keeps the row stale if those were fewer."""
    import shutil

    store, meta = tmp_path / "c.csv", tmp_path / "c.json"
    shutil.copy(selection.STORE, store)
    shutil.copy(selection.STORE_META, meta)
    from pneustudy.studies.table2 import _store  # where the stored table's paths are read

    monkeypatch.setattr(_store, "STORE", store)
    monkeypatch.setattr(_store, "STORE_META", meta)
    before = selection.candidates_table()[0].set_index("candidate").loc["paper"]
    old = json.loads(meta.read_text())["candidates"]["paper"]
    df = selection.screen_store(["paper"], progress=False).set_index("candidate")
    r = df.loc["paper"]
    assert r["n_starts"] == selection.STARTS and r["loo_err_pct"] == before["loo_err_pct"]
    # the refit is no worse than the stored fit to within least_squares' own termination (ftol = 1e-8:
    # it stops once the cost changes by less than that relative amount), which is also how well two
    # OpenBLAS kernels agree on it (measured: Sandybridge 1.9e-9 above the Haswell-computed store)
    assert r["lofo_max_err_pct"] == before["lofo_max_err_pct"] and r["rss"] <= before["rss"] * (1 + 1e-8)
    m = json.loads(meta.read_text())
    assert m["candidates"]["paper"]["loo_lofo_starts"] == min(old["n_starts"], old.get("loo_lofo_starts", 99))
    assert ("paper" in m["stale"]) == (m["candidates"]["paper"]["loo_lofo_starts"] < selection.STARTS)
    # re-merging without recomputing keeps every row's own record
    selection.update_store([], progress=False)
    again = json.loads(meta.read_text())["candidates"]
    assert again == m["candidates"]
