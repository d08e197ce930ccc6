"""The paper's numbers in data/paper: loading, validation, and the errata computations.

Each errata test mirrors one computation of ``book/errata.md`` (item ids E1-E24), so that
a chapter claim that stops being true fails here.
"""

from __future__ import annotations

import math
import shutil

import numpy as np
import pandas as pd
import pytest
from scipy import integrate, special

from pneustudy import paperdata, params, spring, units

CASE = ["freq_hz", "mass_kg", "pressure_bar"]


@pytest.fixture(scope="module")
def p():
    return params.load("baseline")


@pytest.fixture(scope="module")
def t2():
    return paperdata.table2()


@pytest.fixture(scope="module")
def ex():
    return paperdata.experiments()


q = paperdata.quoted


# ---------------------------------------------------------------- loading and validation

def test_all_files_load_with_required_columns():
    for name, loader in [("table1", paperdata.table1), ("table2", paperdata.table2),
                         ("text_numbers", paperdata.text_numbers), ("experiments", paperdata.experiments)]:
        df = loader()
        assert set(paperdata.SCHEMAS[name]["required"]) <= set(df.columns)
        for col in paperdata.SCHEMAS[name]["numeric"]:
            assert df[col].dtype == float and not df[col].isna().any()


def test_table2_shape_and_labels(t2):
    assert len(t2) == 11
    assert list(t2.row_in_paper) == list(range(1, 12))
    assert t2.freq_hz.value_counts().to_dict() == {40.0: 4, 100.0: 4, 10.0: 1, 7.0: 1, 3.0: 1}
    # the printed label differs from the reading on exactly one row: row 8
    differs = t2[t2.row_label_in_paper != t2.freq_hz.map(lambda f: f"{f:g} Hz")]
    assert list(differs.row_in_paper) == [8]
    assert (t2.pressure_ref == "absolute").all()


def test_table2_values_spot_check(t2):
    r = t2.set_index("row_in_paper")
    assert (r.loc[1, "sim_pct"], r.loc[1, "exp_pct"]) == (22.1, 23.6)
    assert (r.loc[10, "sim_pct"], r.loc[10, "exp_pct"]) == (90.19, 94.4)
    assert (r.loc[11, "sim_pct"], r.loc[11, "exp_pct"]) == (233.3, 276.8)


def test_table1_matches_baseline_toml(p):
    t1 = paperdata.table1().set_index("key")
    for key in ["L1", "L2", "D1", "D2", "eps2"]:
        assert getattr(p.geometry, key) == pytest.approx(t1.loc[key, "value_si"], rel=1e-12), key
        assert p.provenance[f"geometry.{key}"].source == "paper"


def test_text_numbers_keys_unique_and_units_known():
    tx = paperdata.text_numbers()
    assert tx.key.is_unique
    assert len(tx) >= 90
    both = set(tx.key) & set(paperdata.table1().key)
    assert not both


def test_quoted_si_and_unknown_key():
    assert q("sim1.amplitude") == pytest.approx(5e-3)
    assert q("sim1.pressure") == pytest.approx(1.6e5)
    assert q("sim2.t_20hz") == pytest.approx(0.059)
    assert q("D1") == pytest.approx(0.080)
    row = paperdata.quoted_row("sim1.amplitude")
    assert row["unit"] == "mm" and row["value"] == 5
    with pytest.raises(ValueError, match="sim1.amplitud"):
        q("sim1.amplitud")
    with pytest.raises(ValueError, match="key"):
        q(3)


@pytest.fixture
def copy_dir(tmp_path):
    for f in paperdata.PAPER_DIR.glob("*.csv"):
        shutil.copy(f, tmp_path / f.name)
    return tmp_path


def test_validation_missing_column(copy_dir):
    df = pd.read_csv(copy_dir / "table2.csv").drop(columns=["exp_pct"])
    df.to_csv(copy_dir / "table2.csv", index=False)
    with pytest.raises(ValueError, match="exp_pct"):
        paperdata.table2(copy_dir)


def test_validation_nan_value(copy_dir):
    text = (copy_dir / "table2.csv").read_text().replace(",22.1,23.6,", ",,23.6,")
    (copy_dir / "table2.csv").write_text(text)
    with pytest.raises(ValueError, match=r"sim_pct.*row 1"):
        paperdata.table2(copy_dir)


def test_validation_bad_unit_and_gauge_and_duplicates(copy_dir):
    t = (copy_dir / "table1.csv").read_text().replace(",23,mm,", ",23,furlong,")
    (copy_dir / "table1.csv").write_text(t)
    with pytest.raises(ValueError, match="furlong"):
        paperdata.table1(copy_dir)
    e = (copy_dir / "experiments.csv").read_text().replace("absolute", "gauge", 1)
    (copy_dir / "experiments.csv").write_text(e)
    with pytest.raises(ValueError, match="pressure_ref"):
        paperdata.experiments(copy_dir)
    lines = (copy_dir / "text_numbers.csv").read_text().splitlines()
    (copy_dir / "text_numbers.csv").write_text("\n".join(lines + [lines[1]]) + "\n")
    with pytest.raises(ValueError, match="more than once"):
        paperdata.text_numbers(copy_dir)
    with pytest.raises(ValueError, match="does not exist"):
        paperdata.table2(copy_dir / "nowhere")


# ---------------------------------------------------------------- absolute pressure (E15)

def test_equilibrium_pressures_support_absolute_reading(p):
    g = p.geometry
    assert units.pa_to_bar(spring.equilibrium_pressure(g, q("exp.mass_low"))) == pytest.approx(
        units.pa_to_bar(q("exp.pressure_low")), abs=0.01)
    assert units.pa_to_bar(spring.equilibrium_pressure(g, q("exp.mass_high"))) == pytest.approx(
        units.pa_to_bar(q("exp.pressure_high")), abs=0.03)
    assert spring.equilibrium_pressure(g, q("sim1.payload")) == pytest.approx(q("sim1.pressure"), abs=0.02e5)
    m = np.arange(q("sim3.mass_start"), q("sim3.mass_stop") + 1, q("sim3.mass_step"))
    grid = np.arange(q("sim3.pressure_start"), q("sim3.pressure_stop") + 1, q("sim3.pressure_step"))
    assert len(m) == len(grid) == 5
    assert np.allclose([spring.equilibrium_pressure(g, x) for x in m], grid, atol=0.03e5)
    # read as gauge, 1.2 bar would carry far more than 10 kg
    assert spring.equilibrium_payload(g, q("exp.pressure_low") + units.P_ATM) == pytest.approx(61.5, abs=0.5)


# ---------------------------------------------------------------- results (E1-E11)

def test_e1_swapped_sentences(ex, t2):
    study = ex.merge(t2, on=CASE)
    assert len(study) == 8 and (study.t_quoted_pct == study.exp_pct).all()
    printed = ex.assign(freq_hz=ex.t_sentence_freq_printed_hz).merge(t2, on=CASE)
    assert (printed.t_quoted_pct != printed.exp_pct).all()
    assert (ex.t_sentence_freq_printed_hz != ex.freq_hz).all()


def test_e2_row8_belongs_to_100hz(t2, ex):
    for f in (40.0, 100.0):
        g = t2[t2.freq_hz == f]
        assert sorted(zip(g.mass_kg, g.pressure_bar)) == [(10, 1.2), (10, 2), (50, 1.2), (50, 2)]
    assert len(t2[t2.row_label_in_paper == "100 Hz"]) == 3
    row8 = t2[t2.row_in_paper == 8]
    assert ex.merge(row8[CASE], on=CASE).t_quoted_pct.item() == row8.exp_pct.item()
    low = t2[t2.freq_hz < 40]
    assert (low.mass_kg == q("exp.lowfreq_mass")).all()
    assert np.allclose(low.pressure_bar * units.BAR, q("exp.lowfreq_pressure"))


def test_e3_source_velocity_vs_amplitude(ex):
    v5 = 2 * math.pi * q("sim1.frequency") * q("sim1.amplitude")
    assert v5 == pytest.approx(0.628, abs=1e-3)
    assert q("sim1.source_peak_velocity") / v5 > 1.8
    amp = q("sim1.source_peak_velocity") / (2 * math.pi * q("sim1.frequency"))
    assert amp == pytest.approx(9.18e-3, abs=0.01e-3)
    src = ex.groupby("freq_hz").source_peak_velocity_m_s.first()
    implied = src / (2 * math.pi * src.index)
    assert implied[40.0] == pytest.approx(5.82e-3, abs=0.01e-3)
    assert implied[100.0] == pytest.approx(2.35e-3, abs=0.01e-3)


def test_e4_peak_ratio_exceeds_rms_t(ex):
    ratio = 100 * ex.platform_peak_velocity_m_s / ex.source_peak_velocity_m_s
    assert ratio.iloc[0] == pytest.approx(0.3952 / 1.462 * 100)
    cf = ratio / ex.t_quoted_pct
    assert (cf > 1.1).all() and (cf < 1.3).all()
    assert cf.min() == pytest.approx(1.145, abs=1e-3) and cf.max() == pytest.approx(1.264, abs=1e-3)


def test_e5_low_t_of_sim1_2_vs_table2(t2):
    assert q("sim2.t_20hz") < q("sim1.t_max") < t2[t2.freq_hz == 40].sim_pct.min() / 100
    assert q("sim3.t_100hz") > q("sim2.t_20hz")
    assert q("sim2.stable_velocity") / q("sim1.source_peak_velocity") == pytest.approx(0.0867, abs=1e-3)
    grid = np.arange(q("sim3.pressure_start"), q("sim3.pressure_stop") + 1, q("sim3.pressure_step"))
    assert np.isclose(grid, q("sim1.pressure")).any()


def test_e6_sim3_platform_faster_than_source(p):
    assert q("sim3.v_high_20hz") / q("sim1.source_peak_velocity") == pytest.approx(2.13, abs=0.01)
    g = p.geometry
    assert spring.equilibrium_payload(g, q("sim3.v_low_20hz_pressure")) == pytest.approx(q("sim3.v_low_20hz_mass"), abs=1)
    assert spring.equilibrium_payload(g, q("sim3.v_high_20hz_pressure")) > 5 * q("sim3.v_high_20hz_mass")


def test_e7_ratio_100_over_40(t2):
    w = t2[t2.freq_hz.isin([40, 100])].pivot_table(index=["mass_kg", "pressure_bar"], columns="freq_hz",
                                                    values=["sim_pct", "exp_pct"])
    r = np.array([w[(c, 100.0)] / w[(c, 40.0)] for c in ["sim_pct", "exp_pct"]])
    assert r.mean() == pytest.approx(0.56, abs=0.01)
    assert (r > 0.5).all() and (r > 3 * (40 / 100) ** 2).all()
    a = 2 + np.log(r).mean() / np.log(100 / 40)
    assert 1.3 < a < 1.45


def test_e8_crossing_between_6_and_7_hz(t2):
    lo = t2[t2.freq_hz < 40].set_index("freq_hz")
    for c in ["sim_pct", "exp_pct"]:
        a, b = lo.loc[3.0, c], lo.loc[7.0, c]
        assert a > 100 > b
        f = 3 * (7 / 3) ** (np.log(a / 100) / np.log(a / b))
        assert q("sim2.effective_above") < f < q("abstract.effective_beyond")


def test_e9_error_rates_row_by_row(t2):
    err = 100 * (t2.sim_pct - t2.exp_pct).abs() / t2.exp_pct
    by = dict(zip(t2.freq_hz.astype(int).astype(str) + "/" + t2.mass_kg.astype(int).astype(str) + "/"
                  + t2.pressure_bar.astype(str), err))
    assert by["3/10/1.2"] == pytest.approx(15.7, abs=0.05)
    assert by["10/10/1.2"] == pytest.approx(16.2, abs=0.05)
    assert t2.loc[err.idxmax(), "freq_hz"] == 10
    assert err.max() < 100 * q("s52.error_max")
    err_sim = 100 * (t2.sim_pct - t2.exp_pct).abs() / t2.sim_pct
    assert err_sim.max() == pytest.approx(19.3, abs=0.05) and err_sim.max() < 100 * q("s52.error_max")


def test_e10_t_lower_at_100_than_40(t2):
    w = t2[t2.freq_hz.isin([40, 100])].set_index(["mass_kg", "pressure_bar", "freq_hz"])
    for c in ["sim_pct", "exp_pct"]:
        assert (w[c].xs(100.0, level="freq_hz") < w[c].xs(40.0, level="freq_hz")).all()


def test_e11_few_periods_in_one_second():
    assert q("sim2.effective_above") * q("sim2.duration") < 10


# ---------------------------------------------------------------- equations (E12-E24)

def test_e12_eq11_factor_3_not_4(p):
    g, gas = p.geometry, p.gas
    for H in (0.8 * g.L2, g.L2, 1.2 * g.L2):
        dH = 1e-7
        dF = (spring.gas_force(g, gas, H + dH) - spring.gas_force(g, gas, H - dH)) / (2 * dH)
        assert dF < 0
        assert spring.gas_stiffness(g, gas, H) == pytest.approx(-dF, rel=1e-5)
        assert spring.gas_stiffness(g, gas, H, paper_form=True) / -dF == pytest.approx(0.75, rel=1e-5)


def test_e13_eq17_printed_sign_negative(p):
    for e2 in np.linspace(0.2, 0.9, 8):
        g = p.with_values({"geometry.eps2": e2}).geometry
        assert spring.rubber_stiffness(g, p.rubber, paper_form=True) < 0
        assert spring.rubber_stiffness(g, p.rubber) == pytest.approx(-spring.rubber_stiffness(g, p.rubber, paper_form=True))


def test_e14_eq16_as_printed_is_twice_eq17(p):
    g, r = p.geometry, p.rubber
    for H in (0.03, g.L2, 0.08):
        L = math.hypot(H, (g.D1 - g.dm) / 2)
        inner, _ = integrate.quad(lambda l: 1 / (r.E * (g.D1 * l - g.dm * l + g.dm * L) / L * r.thickness), 0, L)
        eq16 = 2 * math.pi * (H / L) / inner
        assert eq16 / spring.rubber_stiffness(g, r, H) == pytest.approx(2.0, rel=1e-8)


def test_e16_forces_are_integrals_of_stiffness(p):
    g = p.geometry
    for H in g.L2 + np.array([-5e-3, 0, 5e-3]):
        fr = -integrate.quad(lambda h: spring.rubber_stiffness(g, p.rubber, h), p.rubber.h0, H)[0]
        assert spring.rubber_elastic_force(g, p.rubber, H) == pytest.approx(fr, rel=1e-8, abs=1e-9)
        fp = -integrate.quad(lambda h: spring.gas_stiffness(g, p.gas, h), g.L2, H)[0]
        assert spring.gas_force(g, p.gas, H) - spring.gas_force(g, p.gas) == pytest.approx(fp, rel=1e-7, abs=1e-9)
    assert spring.rubber_elastic_force(g, p.rubber, 0.5 * p.rubber.h0) == 0.0


def _dim(**e):
    base = {"kg": np.array([1, 0, 0]), "m": np.array([0, 1, 0]), "s": np.array([0, 0, 1])}
    return sum((base[k] * v for k, v in e.items()), np.zeros(3))


def test_e17_eq24_dimensions():
    kg, m, s = _dim(kg=1), _dim(m=1), _dim(s=1)
    pa, area, vel, grav, rho = kg - m - 2 * s, 2 * m, m - s, m - 2 * s, kg - 3 * m
    assert np.allclose(area + (rho + pa) / 2, kg - s)              # orifice mass flow: kg/s
    assert np.allclose((kg + m - 2 * s) + s - m, kg - s)           # N*s/m = kg/s as well
    printed = area + vel + (grav + rho + pa - s) / 2
    assert np.allclose(printed, [1, 1.5, -3.5])
    # Eq 21/22 as printed: a force integrated over a length is N*m, not N
    newton = kg + m - 2 * s
    assert not np.allclose(newton + m, newton)


def test_e18_gravity_magnitude(p):
    m0 = q("exp.mass_low")
    pe = p.operating_point(mass_kg=m0, pressure_bar=units.pa_to_bar(spring.equilibrium_pressure(p.geometry, m0)))
    assert spring.gas_force(pe.geometry, pe.gas) / m0 == pytest.approx(units.G, rel=1e-9)


def test_e19_friction_force_scale(p):
    n = q("eq19.bearing_factor")
    assert n == 2
    assert n * p.rig.friction * q("exp.mass_low") * units.G < 0.05 * q("exp.mass_low") * units.G


def test_e20_eq26_hz_and_eq14_15_angular(p):
    fn = spring.natural_frequency(p)
    k = spring.static_stiffness(p)
    assert 2 * math.pi * fn == pytest.approx(math.sqrt(k / p.rig.moving_mass))
    w = 2 * math.pi * q("exp.freq_low")
    kv = spring.fractional_kv(k, p.rubber.b, p.rubber.alpha, w)
    assert spring.dynamic_stiffness(k, p.rubber.b, p.rubber.alpha, w) == pytest.approx(abs(kv))
    assert spring.loss_tangent(k, p.rubber.b, p.rubber.alpha, w) == pytest.approx(kv.imag / kv.real)


def test_e21_gas_mass_needs_specific_constant(p):
    pv = p.gas.pressure_abs * spring.chamber_volume(p.geometry)
    n_mol = pv / (8.314 * 293.15)
    m_kg = pv / (8.314 / 0.02897 * 293.15)
    assert m_kg == pytest.approx(n_mol * 0.02897)
    assert 1e-4 < m_kg < 1e-2        # under a gram of air; molar R gives moles, not a mass


def test_e22_energy_ratio_is_t_squared(t2):
    assert ((t2.exp_pct / 100) ** 2 < t2.exp_pct / 100).sum() == (t2.exp_pct < 100).sum()


def test_e23_typos_recorded():
    tx = paperdata.text_numbers()
    hits = tx[tx.printed.str.contains(r"7 H\b", regex=True)]
    assert set(hits.key) == {"abstract.effective_beyond", "s52.effective_beyond", "concl.effective_beyond"}
    assert (hits.value == 7).all() and (hits.unit == "Hz").all()
    i, a = np.arange(10), 0.5
    assert np.allclose((-1.0) ** i * special.binom(a, i), special.gamma(i - a) / (special.gamma(-a) * special.gamma(i + 1)))


def test_e24_eq5_eq7_eq9(p):
    g = p.with_values({"geometry.lm": 5e-3}).geometry
    assert g.eps4 > 0
    cone = integrate.quad(lambda h: math.pi * (g.dm / 2 + (g.D1 - g.dm) / (2 * g.L2) * h) ** 2, 0, g.L2)[0]
    assert cone == pytest.approx(spring.chamber_volume_var(g, g.L2), rel=1e-10)
    for H in (0.0, 0.03, g.L2):
        assert spring.chamber_volume(g, H, dimensionless=True) == pytest.approx(spring.chamber_volume(g, H), rel=1e-12)
    assert math.pi * g.D1**2 / 12 * (1 + g.eps2 + g.eps2**2) == pytest.approx(spring.volume_slope(g))
