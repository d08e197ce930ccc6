"""Reconciling Table 2: the inconsistencies, the candidates, the flanking set and the CLI.

The counts asserted here are the claims of book/table2.md; the paper's numbers are read
from data/paper through pneustudy.paperdata.
"""

from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pandas as pd
import pytest

from pneustudy import calibrate, cli, paperdata, params
from pneustudy.studies import table2 as t2

#: Claims of the chapter about the flanking set (its Table 2 as fitted: the rig under the paper
#: protocol, seen through its measurement floor).
FLANKING_WITHIN_20_EXP = 10
FLANKING_WITHIN_10_SIM = 4


@pytest.fixture(scope="module")
def flanking() -> pd.DataFrame:
    return t2.table2_frame("flanking")


def test_flanking_counts(flanking):
    t = paperdata.table2()
    err_exp = 100 * (flanking["model_pct"] - t["exp_pct"]) / t["exp_pct"]
    err_sim = 100 * (flanking["model_pct"] - t["sim_pct"]) / t["sim_pct"]
    assert int((err_exp.abs() <= 20).sum()) == FLANKING_WITHIN_20_EXP
    assert int((err_sim.abs() <= 10).sum()) == FLANKING_WITHIN_10_SIM
    # the one row outside 20 %: 10 Hz, over-predicted (the floor adds to the resonance's tail)
    bad = flanking[err_exp.abs() > 20]
    assert bad["freq_hz"].tolist() == [10.0] and float(bad["err_vs_exp_pct"].iloc[0]) > 20
    assert np.allclose(err_exp, flanking["err_vs_exp_pct"]) and np.allclose(err_sim, flanking["err_vs_sim_pct"])
    # the set was fitted under the paper protocol: asking for it explicitly gives the same rows
    assert np.allclose(t2.table2_frame("flanking", protocol="paper")["model_pct"], flanking["model_pct"], rtol=1e-9)


def test_flanking_is_plausible_and_recorded():
    from pneustudy import params
    from pneustudy.studies import selection

    meta = calibrate.read_meta("flanking")
    cand = selection.all_candidates()[meta["model"]]
    winner = selection.adoption_rule(selection.candidates_table()[0])
    assert meta["model"] == meta["candidate"] and meta["selection"] == (winner or "none")
    p = params.load("flanking")
    for key in cand.free:
        lo, hi, _ = selection.RANGES[key]
        v = float(meta[f"extra_{key}"]) if key in cand.model.extras else p.get(key)
        assert lo <= v <= hi, key
        if key not in cand.model.extras:
            assert p.provenance[key].source == "calibrated", key
    assert meta["free"].split(", ") == list(cand.free)
    assert len(meta["residual_pct"]) == 11
    assert np.allclose(meta["model_pct"], t2.table2_frame("flanking")["model_pct"], rtol=1e-6)


def test_flanking_table_is_its_rig_through_the_floor(flanking):
    """The rows are the linear rig's 1 s record (rational form, as fitted) through the floor of [meta]."""
    from pneustudy import linear, mechanisms, params, protocol

    a = params.load("flanking")
    meta = calibrate.read_meta("flanking")
    rig = np.array([protocol.transmissibility(a.operating_point(mass_kg=r.mass_kg, pressure_bar=r.pressure_bar),
                                              [r.freq_hz], protocol="paper", method="rational")[0]
                    for r in flanking.itertuples()])
    T = 100 * mechanisms.measurement_floor(rig, flanking["freq_hz"].to_numpy(float), float(meta["extra_floor_t40"]),
                                           float(meta["extra_floor_beta"]))
    assert flanking["model_pct"].to_numpy() == pytest.approx(T, rel=1e-12)
    lin = t2.table2_frame("flanking", model="linear")
    T_lin = [100 * linear.transmissibility(a.operating_point(mass_kg=r.mass_kg, pressure_bar=r.pressure_bar),
                                           [r.freq_hz])[0] for r in flanking.itertuples()]
    assert lin["model_pct"].to_numpy() == pytest.approx(T_lin, rel=1e-14)


def test_flanking_rig_alone_nonlinear_against_linear():
    """The chapter's claims: the rig alone (no floor), steady state, misses every measured row by more
    than 20 % in either model; the simulator stays within 11 % of the linear rows, the largest gap at
    50 kg / 1.2 bar / 100 Hz where T is 0.04 % and bearing friction matters."""
    lin = t2.table2_frame("flanking", model="linear")
    nl = t2.table2_frame("flanking", model="nonlinear")
    assert list(nl.columns) == t2.TABLE2_COLUMNS
    assert int((nl["err_vs_exp_pct"].abs() <= 20).sum()) == 0 and int((lin["err_vs_exp_pct"].abs() <= 20).sum()) == 0
    d = (nl["model_pct"] / lin["model_pct"] - 1).abs() * 100
    assert 5 < d.max() < 11
    i = int(d.idxmax())
    assert (lin.loc[i, "mass_kg"], lin.loc[i, "pressure_bar"], lin.loc[i, "freq_hz"]) == (50, 1.2, 100)
    assert d[lin["freq_hz"] < 40].max() < 0.5


def test_h0_slack_candidate_cannot_lift_3hz():
    res = t2.fit_candidate("h0_slack", "exp", starts=2, seed=0)
    assert res.count_within(20) == 10
    row3 = res.rows[res.rows["freq_hz"] == 3.0]["err_pct"].iloc[0]
    assert row3 < -40                                      # still 44 % low
    assert res.rss >= t2.fit_candidate(t2.ADOPTED, "exp", starts=1).rss - 1e-3
    prof = t2.h0_profile([0.048, 0.055], "two_mass_phys")
    e7 = prof.set_index(["h0_mm", "freq_hz"])["err_vs_exp_pct"]
    assert e7[(55.0, 7.0)] < e7[(48.0, 7.0)] - 15          # slack hits 7 Hz first
    assert e7[(55.0, 3.0)] < -35                           # ... while 3 Hz stays far off


def test_paper_columns_equal_data(flanking):
    t = paperdata.table2()
    assert list(flanking.columns) == t2.TABLE2_COLUMNS
    assert flanking["paper_sim_pct"].tolist() == t["sim_pct"].tolist()
    assert flanking["paper_exp_pct"].tolist() == t["exp_pct"].tolist()
    assert flanking[["freq_hz", "mass_kg", "pressure_bar"]].to_numpy().tolist() == \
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


def test_parity_plot_labels(flanking):
    import matplotlib

    matplotlib.use("Agg")
    ax = t2.parity_plot(flanking)
    assert ax.get_xlabel() == "paper T (%)" and ax.get_ylabel() == "model T (%)"


def test_bad_inputs():
    with pytest.raises(ValueError, match="unknown parameter set"):
        t2.table2_frame("no_such_set")
    with pytest.raises(ValueError, match="candidate"):
        t2.fit_candidate("astrology")
    with pytest.raises(ValueError, match="column"):
        t2.low_frequency_bound("both")


def test_cli_table2_family_gives_every_members_rows(tmp_path):
    from pneustudy import cli, params

    fam = params.load_family("experiment")
    out = tmp_path / "fam.csv"
    assert cli.main(["table2", "--family", "experiment", "--format", "csv", "--out", str(out)]) in (0, None)
    df = pd.read_csv(out)
    assert list(df.columns) == ["member"] + t2.TABLE2_COLUMNS + ["protocol"] and len(df) == 11 * len(fam)
    for name, info in fam.info.items():   # each member's set with its own [meta] model, under its protocol
        one = df[df["member"] == name]
        assert set(one["protocol"]) == {info.protocol}
        ref = t2.table2_frame(info.set_name, protocol=info.protocol)["model_pct"].to_numpy()
        assert one["model_pct"].to_numpy() == pytest.approx(ref, rel=1e-8)
    # an explicit --protocol overrides every member's
    assert cli.main(["table2", "--family", "experiment", "--protocol", "steady", "--format", "csv",
                     "--out", str(out)]) in (0, None)
    assert set(pd.read_csv(out)["protocol"]) == {"steady"}


def test_cli_table2_default_protocol_is_the_sets_own(tmp_path):
    """Without --protocol a set is computed under the protocol its [meta] records (paper: the 1 s
    protocol it was fitted under), a set without one in steady state."""
    from pneustudy import calibrate, cli
    from pneustudy.commands.table2 import fitted_protocol

    assert fitted_protocol("paper") == calibrate.read_meta("paper")["protocol"] == "paper"
    assert fitted_protocol("baseline") == calibrate.read_meta("baseline").get("protocol", "steady")
    assert fitted_protocol("paper", "steady") == "steady"
    out = tmp_path / "p.csv"
    assert cli.main(["table2", "--set", "paper", "--format", "csv", "--out", str(out)]) in (0, None)
    ref = t2.table2_frame("paper", protocol="paper")["model_pct"].to_numpy()
    assert pd.read_csv(out)["model_pct"].to_numpy() == pytest.approx(ref, rel=1e-5)
    assert cli.main(["table2", "--family", "experiment", "--candidates"]) == 2


def test_no_one_mass_spring_beats_the_pair_bound():
    """The pair bound is a bound: random springs K and the toolbox's own one-mass rig do no better."""
    from pneustudy import linear, params

    pb = t2.one_mass_pair_bound("sim")
    t = paperdata.table2()
    rng = np.random.default_rng(0)
    a = rng.uniform(-300, 300, 20000)
    b = np.abs(rng.standard_cauchy(20000)) * 10
    base = params.load("baseline")
    for r in pb.itertuples():
        g = t[(t.freq_hz == r.freq_hz) & (t.pressure_bar == r.pressure_bar)].sort_values("mass_kg")
        T10, T50 = g.sim_pct.to_numpy() / 100
        e = np.maximum(np.abs(np.hypot(a, b) / np.hypot(a - 10, b) / T10 - 1),
                       np.abs(np.hypot(a, b) / np.hypot(a - 50, b) / T50 - 1))
        assert e.min() >= r.bound_pct / 100 - 1e-9
        # the best spring's errors are the bound (one of the two rows at it)
        em = max(abs(r.model_T10_pct / r.T10_pct - 1), abs(r.model_T50_pct / r.T50_pct - 1))
        assert 100 * em == pytest.approx(r.bound_pct, rel=1e-9)
        Tr = [linear.transmissibility(base.operating_point(mass_kg=m, pressure_bar=r.pressure_bar), [r.freq_hz])[0]
              for m in (10.0, 50.0)]
        assert max(abs(Tr[0] / T10 - 1), abs(Tr[1] / T50 - 1)) >= r.bound_pct / 100 - 1e-9
    assert (pb.bound_pct > 10).all()     # the chapter's finding: no pair both within 10 % in steady state


# --------------------------------------------------------------------------------------------
# the package's shape: one registry, physics in mechanisms, no study writes a parameter set
# --------------------------------------------------------------------------------------------

def test_one_registry_the_others_are_views_of_it():
    from pneustudy import mechanisms
    from pneustudy.studies import readings, selection

    reg = t2.REGISTRY
    assert set(reg) == set(t2.CANDIDATES) | set(t2.new_candidates()) | set(t2.READINGS)
    for view in (t2.CANDIDATES, selection.all_candidates(), readings.READINGS, t2.new_candidates()):
        assert all(view[k] is reg[k] for k in view)
    assert list(selection.all_candidates()) == [k for k, c in reg.items() if c.group != "reading" and not c.slow]
    assert {c.group for c in reg.values()} == set(t2.GROUPS)
    # every candidate predicts through the physics layer (or the simulator's own model)
    for c in reg.values():
        mod = getattr(c.model.predict, "__module__", "")
        assert mod in ("pneustudy.mechanisms",), (c.key, mod)
    assert calibrate.predict_linear is mechanisms.predict_linear
    assert calibrate.row_excitation is mechanisms.row_excitation


def test_no_study_writes_a_parameter_set():
    """Nothing under pneustudy.studies writes into data/params: no calibrate.save, no PARAMS_DIR,
    no [meta] rewriting; the command does (pneustudy table2 --adopt / --record-outcome)."""
    import ast
    from pathlib import Path

    import pneustudy.studies

    def names(node):
        return {n.attr if isinstance(n, ast.Attribute) else n.id for n in ast.walk(node)
                if isinstance(n, (ast.Attribute, ast.Name))}

    writes = {"write_atomic", "write_text", "write_bytes", "to_csv", "dump"}
    found = []
    for f in Path(pneustudy.studies.__file__).parent.rglob("*.py"):
        for fn in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            used = names(fn)
            attrs = {n.attr for n in ast.walk(fn) if isinstance(n, ast.Attribute)}
            if "save" in attrs or {"save_paper", "append_meta"} & used or ("PARAMS_DIR" in used and writes & used):
                found.append(f"{f.name}:{fn.lineno} {fn.name}")
    assert not found, found


@pytest.fixture
def params_copy(tmp_path, monkeypatch):
    """data/params copied into tmp_path and used in its place (the command writes there)."""
    import shutil

    from pneustudy import params

    dst = tmp_path / "params"
    shutil.copytree(params.PARAMS_DIR, dst)
    monkeypatch.setattr(params, "PARAMS_DIR", dst)
    monkeypatch.setattr(params, "FAMILIES_DIR", dst / "families")
    return dst


def test_adopt_writes_the_candidates_set_and_its_row(params_copy):
    from pneustudy.studies import selection

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = cli.main(["table2", "--adopt", "paper", "--name", "cand_paper", "--format", "csv"])
    assert rc == 0, err.getvalue()
    meta = calibrate.read_meta("cand_paper")
    row = selection.candidates_table()[0].set_index("candidate").loc["paper"]
    assert meta["candidate"] == "paper" and meta["protocol"] == "steady" and meta["model"] == "linear"
    assert float(meta["loo_max_err_pct"]) == pytest.approx(float(row["loo_max_err_pct"]), abs=1e-4)
    printed = pd.read_csv(io.StringIO(out.getvalue()))
    assert np.allclose(printed["model_pct"], t2.table2_frame("cand_paper")["model_pct"], rtol=1e-6)
    # the refit reproduces the stored row's in-sample fit (same procedure and starts)
    assert int(meta["in_sample_within20"]) == int(row["in_sample_within20"])


def test_adopt_refuses_bad_input_and_writes_nothing(params_copy):
    before = sorted(p.name for p in params_copy.iterdir())
    for argv in (["table2", "--adopt", "liftoff", "--name", "x1"],          # not runnable by the toolbox
                 ["table2", "--adopt", "paper", "--name", "9bad"],           # not a set name
                 ["table2", "--adopt", "paper", "--candidates"],             # two modes
                 ["table2", "--name", "x2"]):                                # --name alone
        err = io.StringIO()
        with redirect_stderr(err), redirect_stdout(io.StringIO()):
            assert cli.main(argv) == 2, argv
        assert len(err.getvalue().strip().splitlines()) == 1, err.getvalue()
    assert sorted(p.name for p in params_copy.iterdir()) == before


def test_adopt_without_name_writes_the_key_and_never_a_family_members_set(params_copy):
    """--adopt KEY writes data/params/KEY.toml; a KEY whose set exists (a family member's here)
    is refused in one line naming the member, and nothing is written; --name overwrites on purpose."""
    before = {p.name: p.read_bytes() for p in params_copy.rglob("*.toml")}
    for key, member in (("two_mass_phys", "member 'mount' of the family 'experiment'"),
                        ("paper", "member 'paper' of the family 'experiment'")):
        err = io.StringIO()
        with redirect_stderr(err), redirect_stdout(io.StringIO()):
            assert cli.main(["table2", "--adopt", key]) == 2
        line = err.getvalue().strip()
        assert line.count("\n") == 0 and member in line and f"--name {key}" in line, line
    assert {p.name: p.read_bytes() for p in params_copy.rglob("*.toml")} == before
    err = io.StringIO()
    with redirect_stderr(err), redirect_stdout(io.StringIO()):
        assert cli.main(["table2", "--adopt", "two_mass", "--format", "csv"]) == 0, err.getvalue()
    assert "data/params/two_mass.toml" in err.getvalue()
    assert params.load("two_mass").name == "two_mass" and calibrate.read_meta("two_mass")["candidate"] == "two_mass"
    assert {p.name: p.read_bytes() for p in params_copy.rglob("*.toml") if p.name != "two_mass.toml"} == before


def test_record_outcome_writes_the_rules_result(params_copy):
    from pneustudy.studies import selection

    tab = selection.candidates_table()[0]
    with redirect_stderr(io.StringIO()), redirect_stdout(io.StringIO()):
        assert cli.main(["table2", "--record-outcome", "--format", "csv"]) == 0
    meta = calibrate.read_meta("flanking")   # the set of the family experiment's nominal member
    fam = params.load_family("experiment")
    assert fam.info[fam.nominal].set_name == "flanking"
    winner = selection.adoption_rule(tab)
    assert meta["selection"] == (winner if winner is not None else "none")
    assert meta["outcome"] == selection.outcome(tab)
    assert meta["description"].startswith("member 'flanking' of the family 'experiment': candidate 'floor_nr_1s'")
    assert ("not adopted" in meta["description"]) == (winner != meta["candidate"])


def test_readings_option_prints_the_stored_readings():
    from pneustudy.studies import readings

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        assert cli.main(["table2", "--readings", "--format", "csv"]) == 0
    got = pd.read_csv(io.StringIO(out.getvalue()))
    stored = readings.readings_table()[0]
    assert list(got["reading"]) == list(stored["reading"]) and set(got["reading"]) == set(readings.READINGS)
    assert "read from data/candidates/" in err.getvalue()
