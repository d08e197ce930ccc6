"""pneustudy.uncertainty: covariance rebuilt from the set's fit record, delta-method bands."""

import math

import numpy as np
import pytest

from pneustudy import calibrate, cli, linear, params, uncertainty


@pytest.fixture(scope="module")
def cal():
    return uncertainty.calibration("adopted")


def test_covariance_reproduces_the_fits_standard_errors(cal):
    """The stored stderr_* of the adopted fit come from calibrate.fit's Jacobian; rebuilt here."""
    meta = calibrate.read_meta("adopted")
    for key in cal.free:
        stored = meta[f"stderr_{key.replace('.', '_')}"]
        assert cal.stderr[key] == pytest.approx(stored, rel=2e-3), key
    assert cal.s == pytest.approx(math.sqrt(meta["rss"] / (meta["n_rows"] - meta["k"])), rel=1e-6)
    assert np.allclose(cal.cov, cal.cov.T) and np.all(np.linalg.eigvalsh(cal.cov) > -1e-12)


def test_delta_method_matches_monte_carlo_for_a_small_covariance(cal):
    """For a covariance scaled down 1e-4 the linearisation is exact to first order: the MC spread of
    ln T equals sigma/100 within sampling error."""
    p = params.load("adopted").operating_point(mass_kg=10, pressure_bar=1.2)
    f = np.array([5.0, 40.0, 100.0])
    import dataclasses

    small = dataclasses.replace(cal, cov=cal.cov * 1e-4)
    sig = uncertainty.sigma_log_T(p, f, small)
    rng = np.random.default_rng(0)
    U = rng.multivariate_normal(cal.u, small.cov, size=300)
    lnT = np.array([np.log(linear.transmissibility(uncertainty.rig_at(p, small, u), f)) for u in U])
    assert np.allclose(lnT.std(axis=0, ddof=1), sig, rtol=0.15)


def test_band_brackets_the_model_and_widens_with_level(cal):
    p = params.load("adopted").operating_point(mass_kg=10, pressure_bar=1.2)
    f = [3.0, 10.0, 40.0, 100.0]
    lo68, T, hi68 = uncertainty.band(p, f, 0.68, cal=cal)
    lo95, _, hi95 = uncertainty.band(p, f, 0.95, cal=cal)
    assert np.all(lo95 < lo68) and np.all(lo68 < T) and np.all(T < hi68) and np.all(hi68 < hi95)
    # log-symmetric: T^2 = lo hi
    assert np.allclose(lo95 * hi95, T**2, rtol=1e-12)
    with pytest.raises(ValueError, match="level"):
        uncertainty.band(p, f, 1.0, cal=cal)


def test_stale_fit_record_is_refused(tmp_path):
    text = (params.PARAMS_DIR / "adopted.toml").read_text()
    p = params.load("adopted")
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
