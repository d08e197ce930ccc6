"""pneustudy.design: casadi physics == linear.transmissibility, optimality, constraints, CLI."""

import math

import numpy as np
import pytest

from pneustudy import cli, design, linear, params


@pytest.fixture(scope="module")
def adopted():
    return params.load("adopted")


def _random_design(rng, base, cons):
    lo, hi = design._box(base, cons)
    x = lo + (hi - lo) * rng.uniform(size=7)
    x[1] = max(x[1], x[0] + 2 * cons.clearance + 1e-3)  # a valid Geometry needs nothing more
    x[5] = min(x[5], x[2])
    return dict(zip(design.VARIABLES, x))


@pytest.mark.parametrize("setname", ["baseline", "adopted"])
def test_casadi_T_equals_linear_transmissibility(setname):
    """One physics: the casadi expression the optimiser differentiates is linear.transmissibility."""
    rng = np.random.default_rng(3)
    base0 = params.load(setname)
    f = np.array([0.7, 3.0, 5.0, 11.3, 40.0, 99.0, 180.0])
    worst = 0.0
    for i in range(25):
        vals = {"rubber.alpha": rng.uniform(0.2, 1.8), "rubber.b": 10 ** rng.uniform(0, 3),
                "rubber.h0": rng.uniform(0.0, 0.07), "gas.polytropic_index": rng.uniform(1.0, 1.6),
                "rig.support_stiffness": rng.choice([0.0, 2000.0]), "rig.n_springs": float(rng.choice([1, 2]))}
        base = base0.with_values(vals)
        cons = design.load_constraints(rubber_damping=float(i % 2))
        d = _random_design(rng, base, cons)
        m = rng.uniform(5, 60)
        T_ca = design.transmissibility(base, d, m, f, cons)
        T_lin = linear.transmissibility(design.design_params(base, d, m, cons), f)
        worst = max(worst, float(np.max(np.abs(T_ca / T_lin - 1))))
    assert worst < 1e-9


def test_paper_design_reproduces_the_sets_spring(adopted):
    d = design.paper_design(adopted, 10.0)
    p = design.design_params(adopted, d, 10.0)
    assert p.rubber.b == pytest.approx(adopted.rubber.b, rel=1e-12)   # scale factor 1 at the reference
    assert p.gas.pressure_abs / 1e5 == pytest.approx(1.195, abs=2e-3)  # Section 5.2: 1.2 bar at 10 kg


@pytest.fixture(scope="module")
def opt10(adopted):
    return design.optimise(10.0, base=adopted, starts=4)


def test_optimum_meets_constraints_and_beats_random_feasible_designs(adopted, opt10):
    assert opt10.constraints_ok
    assert opt10.band_T < opt10.band_T_paper
    cons = opt10.cons
    rng = np.random.default_rng(11)
    n_feasible = 0
    for _ in range(400):
        d = _random_design(rng, adopted, cons)
        tab = design.evaluate_constraints(adopted, d, 10.0, cons)
        if not tab["ok"].all():
            continue
        n_feasible += 1
        assert design.band_transmissibility(adopted, d, 10.0) >= opt10.band_T * (1 - 1e-6)
    assert n_feasible >= 5


def test_optimum_static_stroke_is_binding_and_exact(adopted, opt10):
    """At the optimum the stroke constraint is active: 10 % payload sag == the limit."""
    assert "static stroke" in opt10.binding
    p = opt10.params
    from pneustudy import spring

    k_iso = spring.static_stiffness(p.with_values({"gas.polytropic_index": 1.0}))
    sag = opt10.cons.payload_change * 10.0 * 9.81 / k_iso
    assert sag == pytest.approx(opt10.cons.stroke, rel=1e-6)


def test_nonlinear_confirms_optimum_within_5_percent(opt10):
    chk = design.confirm([opt10])
    assert abs(chk["nonlinear_rel_diff"].iloc[0]) < 0.05
    assert chk["band_T_opt_linear"].iloc[0] == pytest.approx(opt10.band_T, rel=1e-9)


def test_infeasible_names_the_constraint_and_amount(adopted):
    cons = design.load_constraints(stroke=0.2e-3)
    with pytest.raises(design.DesignInfeasible) as exc:
        design.optimise(50.0, base=adopted, cons=cons, starts=2)
    assert exc.value.constraint == "static stroke"
    assert exc.value.violation > 0 and "mm" in str(exc.value)


def test_constraints_file_lower_above_upper(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[constraints]\npressure_min = { value = 3.5, unit = "bar", note = "x" }\n')
    with pytest.raises(ValueError, match="pressure_min"):
        design.load_constraints(f)
    f.write_text('[constraints]\nwidth = { value = 1, unit = "-" }\n')
    with pytest.raises(ValueError, match="width"):
        design.load_constraints(f)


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
    assert head.split(",") == ["mass_kg", "band_T_paper_pct", "band_T_opt_pct", "band_T_opt_nonlinear_pct",
                               "D1_mm", "D2_mm", "L1_mm", "L2_mm", "eps2", "lm_mm", "pressure_bar",
                               "constraints_ok"]
    vals = row.split(",")
    assert vals[-1] == "True"
    T_paper, T_opt, T_nl = (float(v) for v in vals[1:4])
    assert T_opt < T_paper and abs(T_nl / T_opt - 1) < 0.05


@pytest.mark.parametrize("argv, code, needle", [
    (["design", "--mass", "10", "--band", "5:5"], 2, "--band"),
    (["design", "--mass", "10", "--band", ""], 2, "--band"),
    (["design", "--mass", "10", "--band", "0.2:100"], 2, "--band"),
    (["design", "--mass", "10", "--band", "5:250"], 2, "--band"),
    (["design", "--mass", "-3"], 2, "--mass"),
    (["design", "--mass", "50", "--stroke", "0.2", "--no-check", "--starts", "2"], 1, "static stroke"),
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
