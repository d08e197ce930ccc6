"""pneustudy.uncertainty: covariance rebuilt from the set's fit record, delta-method bands."""

import math

import numpy as np
import pytest

from pneustudy import calibrate, cli, linear, params, uncertainty


@pytest.fixture(scope="module")
def cal():
    return uncertainty.calibration("flanking")


def test_covariance_reproduces_the_fits_standard_errors(cal):
    """The stored stderr_* of the flanking fit come from calibrate.fit's Jacobian; rebuilt here."""
    meta = calibrate.read_meta("flanking")
    for key in cal.free:
        stored = meta[f"stderr_{key.replace('.', '_')}"]
        assert cal.stderr[key] == pytest.approx(stored, rel=2e-3), key
    assert cal.s == pytest.approx(math.sqrt(meta["rss"] / (meta["n_rows"] - meta["k"])), rel=1e-6)
    assert np.allclose(cal.cov, cal.cov.T) and np.all(np.linalg.eigvalsh(cal.cov) > -1e-12)


def test_delta_method_matches_monte_carlo_for_a_small_covariance(cal):
    """For a covariance scaled down 1e-4 the linearisation is exact to first order: the MC spread of
    ln T equals sigma/100 within sampling error."""
    p = params.load("flanking").operating_point(mass_kg=10, pressure_bar=1.2)
    f = np.array([5.0, 40.0, 100.0])
    import dataclasses

    small = dataclasses.replace(cal, cov=cal.cov * 1e-4)
    sig = uncertainty.sigma_log_T(p, f, small)
    rng = np.random.default_rng(0)
    U = rng.multivariate_normal(cal.u, small.cov, size=300)
    lnT = np.array([np.log(linear.transmissibility(uncertainty.rig_at(p, small, u), f)) for u in U])
    assert np.allclose(lnT.std(axis=0, ddof=1), sig, rtol=0.15)


def test_band_brackets_the_model_and_widens_with_level(cal):
    p = params.load("flanking").operating_point(mass_kg=10, pressure_bar=1.2)
    f = [3.0, 10.0, 40.0, 100.0]
    lo68, T, hi68 = uncertainty.band(p, f, 0.68, cal=cal)
    lo95, _, hi95 = uncertainty.band(p, f, 0.95, cal=cal)
    assert np.all(lo95 < lo68) and np.all(lo68 < T) and np.all(T < hi68) and np.all(hi68 < hi95)
    # log-symmetric: T^2 = lo hi
    assert np.allclose(lo95 * hi95, T**2, rtol=1e-12)
    with pytest.raises(ValueError, match="level"):
        uncertainty.band(p, f, 1.0, cal=cal)


def test_stale_fit_record_is_refused(tmp_path):
    text = (params.PARAMS_DIR / "flanking.toml").read_text()
    p = params.load("flanking")
    changed = text.replace(f"alpha = {{ value = {p.provenance['rubber.alpha'].given_value!r}",
                           "alpha = { value = 0.8", 1)
    assert changed != text
    f = tmp_path / "stale.toml"
    f.write_text(changed)
    with pytest.raises(ValueError, match="stale"):
        uncertainty.calibration(f)


def test_set_without_record_is_refused():
    with pytest.raises(ValueError, match="calibration record"):
        uncertainty.calibration("baseline")


def test_cli_uncertainty_columns(capsys):
    code = cli.main(["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "3,40,100",
                     "--uncertainty", "0.95", "--format", "csv"])
    out, err = capsys.readouterr()
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == "freq_hz,mass_kg,pressure_bar,model,T_pct,T_lo_pct,T_hi_pct"
    for line in lines[1:]:
        T, lo, hi = (float(v) for v in line.split(",")[4:])
        assert lo < T < hi


@pytest.mark.parametrize("argv, needle", [
    (["--uncertainty", "1.5"], "--uncertainty"),
    (["--uncertainty", "0"], "--uncertainty"),
    (["--uncertainty", "0.9", "--set", "baseline"], "calibration record"),
])
def test_cli_uncertainty_bad_input(tmp_path, capsys, argv, needle):
    out = tmp_path / "t.csv"
    code = cli.main(["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40", *argv,
                     "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and needle in err
    assert not out.exists()


# ---- bootstrap, bounds, the measurement model, families ----------------------------------------

THICKNESS_BOUNDS = {"rubber.thickness": (0.5e-3, 10e-3)}   # the flanking candidate's fit bounds


@pytest.fixture(scope="module")
def bounded():
    cal = uncertainty.calibration("flanking", bounds=THICKNESS_BOUNDS)
    return cal, uncertainty.bootstrap(cal, 20, seed=1)


def test_parameter_at_a_bound_is_found_and_bootstrap_respects_it(bounded):
    """The flanking thickness sits on its 0.5 mm bound: at_bound says so, every refit stays inside
    the bounds, and the bootstrap interval starts at the bound (one-sided) while the delta
    method's value +- 1.96 SE would reach below it."""
    cal, boot = bounded
    assert "rubber.thickness" in cal.at_bound
    assert uncertainty.calibration("flanking").at_bound == ()        # the physical bounds are wider
    lo, hi = cal.u_bounds()
    assert np.all(boot.U >= lo - 1e-12) and np.all(boot.U <= hi + 1e-12)
    iv = uncertainty.intervals(cal, boot)
    t = iv.loc["rubber.thickness"]
    assert t.at_bound and t.lo == pytest.approx(0.5e-3, rel=1e-9) and t.hi >= t.value
    assert t.value - 1.96 * t.stderr < 0.5e-3
    for k in cal.free:
        assert iv.loc[k, "lo"] <= iv.loc[k, "value"] * (1 + 1e-9) or k in cal.at_bound


def test_measurement_model_reproduces_the_fit_rows(bounded):
    """measured_at (the fit's protocol and floor) at the set's values gives the model_pct that
    the fit stored in [meta] at each Table 2 row."""
    cal, _ = bounded
    meta = calibrate.read_meta("flanking")
    p = params.load("flanking")
    for f, m, pr, want in zip(meta["freq_hz"], meta["mass_kg"], meta["pressure_bar"], meta["model_pct"]):
        q = p.operating_point(mass_kg=m, pressure_bar=pr)
        got = 100 * uncertainty.measured_at(q, cal, cal.u, [f])[0]
        assert got == pytest.approx(want, rel=1e-5)


def test_auto_band_uses_the_bootstrap_at_a_bound(bounded):
    cal, boot = bounded
    p = params.load("flanking").operating_point(mass_kg=10, pressure_bar=1.2)
    f = [3.0, 10.0, 40.0]
    auto = uncertainty.band(p, f, 0.95, cal=cal, boot=boot)
    bs = uncertainty.band(p, f, 0.95, cal=cal, boot=boot, method="bootstrap")
    assert all(np.array_equal(a, b) for a, b in zip(auto, bs))
    lo, T, hi = auto
    assert np.all(lo <= T) and np.all(T <= hi)
    # the measured curve is the measurement model (far above the rig at 40 Hz, where the floor
    # dominates), and its band brackets it
    mlo, mT, mhi = uncertainty.band(p, f, 0.95, cal=cal, boot=boot, measurement=True, noise=False)
    assert np.allclose(mT, uncertainty.measured_at(p, cal, cal.u, f), rtol=1e-12)
    assert mT[2] > 5 * T[2] and np.all(mlo <= mT) and np.all(mT <= mhi)
    with pytest.raises(ValueError, match="bootstrap"):
        uncertainty.band(p, f, 0.95, cal=cal, method="delta", measurement=True)


def test_family_band_is_the_envelope_of_the_members():
    members = [("flanking", params.load("flanking")), ("baseline", params.load("baseline"))]
    f = np.array([5.0, 40.0])
    df = uncertainty.family_band(members, f, 10.0, 1.2, 0.9, n_boot=10)
    env = df[df.member == "envelope"].set_index("freq_hz")
    mem = df[df.member != "envelope"]
    assert not mem[mem.member == "baseline"].banded.any()            # no fit record: its curve only
    for fr in f:
        d = mem[mem.freq_hz == fr]
        assert env.loc[fr, "T_lo_pct"] == d.T_lo_pct.min() and env.loc[fr, "T_hi_pct"] == d.T_hi_pct.max()
        assert (d.T_lo_pct <= d.T_pct + 1e-12).all() and (d.T_pct <= d.T_hi_pct + 1e-12).all()
