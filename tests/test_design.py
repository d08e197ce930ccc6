"""pneustudy.design: casadi physics == linear model, optimality, constraints at the optimum, the
paper's spring as a reference only where feasible, families, CLI."""

import re
import math

import numpy as np
import pytest

from pneustudy import cli, design, linear, params, spring, units


@pytest.fixture(scope="module")
def flanking():
    return params.load("flanking")


#: The resonance-peak bound released (a ratio of 1e4): the paper's spring is then feasible.
NO_PEAK = 1e4


def _random_design(rng, base, cons):
    lo, hi = design._box(base, cons)
    x = lo + (hi - lo) * rng.uniform(size=len(design.VARIABLES))
    x[1] = max(x[1], x[0] + 2 * cons.clearance + 1e-3)  # a valid Geometry needs nothing more
    x[5] = min(x[5], x[2])
    return dict(zip(design.VARIABLES, x))


@pytest.mark.parametrize("setname", ["baseline", "flanking", "two_mass_phys"])
def test_casadi_T_equals_linear_transmissibility(setname):
    """One physics: the casadi expression the optimiser differentiates is linear.k_eff of the
    design's set plus the support damper j w c, through the rig's bodies; without the damper it
    is linear.transmissibility itself."""
    rng = np.random.default_rng(3)
    base0 = params.load(setname)
    f = np.array([0.7, 3.0, 5.0, 11.3, 40.0, 99.0, 180.0])
    worst = worst0 = 0.0
    for i in range(20):
        vals = {"rubber.alpha": rng.uniform(0.2, 1.0), "rubber.b": 10 ** rng.uniform(0, 3),
                "rubber.h0": rng.uniform(0.0, 0.02), "gas.polytropic_index": rng.uniform(1.0, 1.6),
                "rig.n_springs": float(rng.choice([1, 2]))}
        base = base0.with_values(vals)
        cons = design.load_constraints(rubber_damping=float(i % 2))
        d = _random_design(rng, base, cons)
        m = rng.uniform(5, 60)
        T_ca = design.transmissibility(base, d, m, f, cons)
        p = design.design_params(base, d, m, cons)
        w = 2 * math.pi * f
        T_ref = np.abs(linear.body_transfer(linear.k_eff(p, w) + 1j * w * d["c_support"], p.rig, 1j * w))
        worst = max(worst, float(np.max(np.abs(T_ca / T_ref - 1))))
        d0 = {**d, "c_support": 0.0}
        T0 = design.transmissibility(base, d0, m, f, cons)
        worst0 = max(worst0, float(np.max(np.abs(T0 / linear.transmissibility(p, f) - 1))))
    assert worst < 1e-9 and worst0 < 1e-9


def test_paper_design_reproduces_the_sets_spring_on_support_springs(flanking):
    cons = design.load_constraints()
    d = design.paper_design(flanking, 10.0, cons)
    p = design.design_params(flanking, d, 10.0, cons)
    assert p.rubber.b == pytest.approx(flanking.rubber.b, rel=1e-12)   # scale factor 1 at the reference
    assert p.gas.pressure_abs / 1e5 == pytest.approx(1.195, abs=2e-3)  # Section 5.2: 1.2 bar at 10 kg
    assert d["c_support"] == 0.0
    # the softest support springs that carry the preload the spring leaves to them (spring.static_imbalance)
    assert d["k_support"] * cons.support_travel == pytest.approx(spring.static_imbalance(p), rel=1e-9)


@pytest.fixture(scope="module")
def opt10(flanking):
    return design.optimise(10.0, base=flanking, starts=3)


def test_optimum_meets_every_constraint_checked_independently(flanking, opt10):
    """Constraints at the optimum, each recomputed from the toolbox's own physics."""
    cons, p, d = opt10.cons, opt10.params, opt10.design
    assert opt10.constraints_ok
    # resonance peak: a dense grid of the linear model (not the optimiser's grid), 0.5-200 Hz
    f = np.logspace(math.log10(cons.peak_f_min), math.log10(cons.peak_f_max), 20001)
    w = 2 * math.pi * f
    T = np.abs(linear.body_transfer(linear.k_eff(p, w) + 1j * w * d["c_support"], p.rig, 1j * w))
    assert T.max() <= cons.peak_max * (1 + 1e-6)
    assert 100 * opt10.T_peak == pytest.approx(100 * T.max(), abs=1e-3)
    # static sag with isothermal gas, supports included (spring.static_stiffness adds rig.support_stiffness)
    k_iso = spring.static_stiffness(p.with_values({"gas.polytropic_index": 1.0}))
    assert cons.payload_change * 10.0 * units.G / k_iso <= cons.stroke * (1 + 1e-6)
    # the support springs carry their preload within their travel
    assert spring.static_imbalance(p) <= d["k_support"] * cons.support_travel * (1 + 1e-6) + 1e-6
    assert spring.static_imbalance(p) >= -1e-6      # they push up only
    assert 0.0 <= d["c_support"] <= cons.support_damping_max


def test_optimum_beats_random_feasible_designs(flanking, opt10):
    cons = opt10.cons
    rng = np.random.default_rng(11)
    n_feasible = 0
    for _ in range(300):
        d = _random_design(rng, flanking, cons)
        tab = design.evaluate_constraints(flanking, d, 10.0, cons)
        if not tab["ok"].all():
            continue
        n_feasible += 1
        assert design.band_transmissibility(flanking, d, 10.0) >= opt10.band_T * (1 - 1e-6)
    assert n_feasible >= 3


def test_paper_spring_breaks_the_peak_bound_and_says_by_how_much(opt10):
    assert not opt10.paper_feasible
    assert "resonance peak by" in opt10.paper_breaks
    row = opt10.paper_constraints.set_index("constraint").loc["resonance peak"]
    assert -row["margin"] == pytest.approx(100 * (opt10.T_peak_paper - opt10.cons.peak_max), rel=1e-9)
    assert f"{-row['margin']:.3g} %" in opt10.paper_breaks


def test_nonlinear_confirms_optimum_within_5_percent(opt10):
    chk = design.confirm([opt10])
    assert abs(chk["nonlinear_rel_diff"].iloc[0]) < 0.05
    assert chk["band_T_opt_linear"].iloc[0] == pytest.approx(opt10.band_T, rel=1e-9)


@pytest.mark.parametrize("mass", [10.0, 30.0, 50.0])
def test_never_worse_than_the_paper_where_it_is_feasible(flanking, mass):
    """With the peak bound released the paper's spring is feasible; the optimum is at least as good,
    and twice as good where the paper's spring leaves room under the sag limit (10, 30 kg)."""
    cons = design.load_constraints(peak_max=NO_PEAK)
    r = design.optimise(mass, base=flanking, cons=cons, starts=2)
    assert r.paper_feasible and r.paper_breaks == ""
    assert r.band_T <= r.band_T_paper * (1 + 1e-9)
    if mass <= 30.0:
        assert r.improvement >= 2.0


def test_the_paper_is_kept_when_nothing_beats_it(flanking):
    """A box that holds only the paper's geometry and pressure: the result is the paper's spring."""
    cons = design.load_constraints(peak_max=NO_PEAK, envelope=1e-6)
    paper = design.paper_design(flanking, 10.0, cons)
    cons = design.load_constraints(peak_max=NO_PEAK, envelope=1e-6, pressure_min=paper["pressure_abs"],
                                   pressure_max=paper["pressure_abs"] * (1 + 1e-9), eps2_min=0.5 - 1e-9,
                                   eps2_max=0.5 + 1e-9, support_damping_max=0.0,
                                   support_stiffness_max=paper["k_support"] * (1 + 1e-9))
    r = design.optimise(10.0, base=flanking, cons=cons, starts=1)
    assert r.band_T <= r.band_T_paper * (1 + 1e-9)


def test_family_worst_member(flanking):
    """One spring for two sets: both members' constraints hold and the objective is the worse one."""
    fam = [flanking, params.load("baseline")]
    r = design.optimise(20.0, base=fam, starts=2)
    assert r.constraints_ok and len(r.members) == 2
    assert r.band_T == pytest.approx(max(r.band_T_members), rel=1e-12)
    assert any(c.endswith("[baseline]") for c in r.constraints["constraint"])
    single = design.optimise(20.0, base=flanking, starts=2)
    assert r.band_T >= single.band_T * (1 - 1e-6)   # worst member of a family cannot beat one member alone


def test_no_damper_no_design_meets_the_peak(flanking):
    cons = design.load_constraints(support_damping_max=0.0)
    with pytest.raises(design.DesignInfeasible) as exc:
        design.optimise(10.0, base=flanking, cons=cons, starts=1)
    assert exc.value.constraint == "resonance peak" and exc.value.unit == "%" and exc.value.violation > 0


def test_infeasible_names_the_constraint_and_amount(flanking):
    cons = design.load_constraints(stroke=0.2e-3, peak_max=NO_PEAK)
    with pytest.raises(design.DesignInfeasible) as exc:
        design.optimise(50.0, base=flanking, cons=cons, starts=2)
    assert exc.value.constraint == "static stroke"
    assert exc.value.violation > 0 and "mm" in str(exc.value)


def test_constraints_file_checks(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[constraints]\npressure_min = { value = 3.5, unit = "bar", note = "x" }\n')
    with pytest.raises(ValueError, match="pressure_min"):
        design.load_constraints(f)
    f.write_text('[constraints]\nwidth = { value = 1, unit = "-" }\n')
    with pytest.raises(ValueError, match="width"):
        design.load_constraints(f)
    f.write_text('[constraints]\nstroke = { value = 5, unit = "bar" }\n')
    with pytest.raises(ValueError, match="constraints.stroke: .*unit"):
        design.load_constraints(f)
    f.write_text('[constraints]\npeak_max = { value = 80, unit = "%" }\n')
    with pytest.raises(ValueError, match="peak_max"):
        design.load_constraints(f)


def test_default_constraints_file_units():
    c = design.load_constraints()
    assert c.peak_max == pytest.approx(3.0) and c.support_travel == pytest.approx(0.02)
    assert c.peak_f_min == pytest.approx(0.5) and c.support_stiffness_max == pytest.approx(2e4)
    tab = c.table()
    assert set(tab["constraint"]) == set(design._CFIELDS) and (tab["note"] != "").all()


def test_band_grid_checks():
    g = design.band_grid((5, 100))
    assert g[0] == pytest.approx(5) and g[-1] == pytest.approx(100) and len(g) == design.N_BAND
    assert np.allclose(np.diff(np.log(g)), math.log(20) / (design.N_BAND - 1))
    for band in ((5, 5), (100, 5), (0.1, 10), (5, 300)):
        with pytest.raises(ValueError, match="band"):
            design.band_grid(band)


def test_cli_design_columns(capsys):
    code = cli.main(["design", "--mass", "10", "--starts", "2", "--format", "csv"])
    out, err = capsys.readouterr()
    assert code == 0, err
    head, row = out.splitlines()[:2]
    assert head.split(",") == design.COLUMNS
    vals = dict(zip(head.split(","), row.split(",")))
    assert vals["constraints_ok"] == "True" and vals["paper_feasible"] == "False"
    # the paper's spring is infeasible: every broken constraint is named with its excess, the
    # resonance peak among them (which others break depends on the set)
    breaks = vals["paper_breaks"].split("; ")
    assert all(re.fullmatch(r".+ by [-+0-9.e]+ \S+", b) for b in breaks), breaks
    assert any(b.startswith("resonance peak by") for b in breaks), breaks
    T_opt, T_nl = float(vals["band_T_opt_pct"]), float(vals["band_T_opt_nonlinear_pct"])
    assert abs(T_nl / T_opt - 1) < 0.05 and float(vals["T_peak_pct"]) <= 300.0 + 1e-3


@pytest.mark.parametrize("argv, code, needle", [
    (["design", "--mass", "10", "--band", "5:5"], 2, "--band"),
    (["design", "--mass", "10", "--band", ""], 2, "--band"),
    (["design", "--mass", "10", "--band", "0.2:100"], 2, "--band"),
    (["design", "--mass", "10", "--band", "5:250"], 2, "--band"),
    (["design", "--mass", "-3"], 2, "--mass"),
    (["design", "--mass", "10", "--peak", "50"], 2, "--peak"),
    (["design", "--mass", "10", "--family", "flanking,"], 2, "--family"),
    (["design", "--mass", "50", "--stroke", "0.2", "--peak", "1e6", "--no-check", "--starts", "2"], 1,
     "static stroke"),
])
def test_cli_design_bad_input(tmp_path, capsys, argv, code, needle):
    out = tmp_path / "d.csv"
    assert cli.main(argv + ["--out", str(out)]) == code
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_constraints_file_refuses_a_fifo_and_a_folder(tmp_path):
    """The constraints file goes through the one TOML reader: a FIFO does not block, a folder
    is one line naming the option."""
    import os

    fifo = tmp_path / "c.toml"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="constraints: .*FIFO"):
        design.load_constraints(fifo)
    with pytest.raises(ValueError, match="constraints: .*folder"):
        design.load_constraints(tmp_path)
