"""Broadband floor motion, band velocities, the vibration criteria and ``pneustudy floor``."""

from __future__ import annotations

import io
import math
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
import tomllib

from pneustudy import active, cli, params


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue(), err.getvalue()


def test_vibration_criteria_from_data_halve_per_class():
    raw = tomllib.loads((params.DATA_DIR / "active" / "vibration_criteria.toml").read_text())
    assert "Gordon" in raw["meta"]["source"] and "Ungar" in raw["meta"]["source"]
    vc = active.vibration_criteria()
    assert list(vc) == ["VC-A", "VC-B", "VC-C", "VC-D", "VC-E"]
    vals = np.array(list(vc.values()))
    assert vals[0] == pytest.approx(50e-6)
    assert np.allclose(vals[1:] / vals[:-1], 0.5, rtol=0.01)  # each class half the one before
    assert active.vc_class([40e-6, 10e-6]) == "VC-A"
    assert active.vc_class([3e-6]) == "VC-E"
    assert active.vc_class([60e-6]) == "above VC-A"
    assert active.vc_class([50e-6 * (1 + 1e-9)]) == "VC-A"


def test_band_edges_third_octave():
    lo, hi = active.band_edges(10.0)
    assert hi / lo == pytest.approx(10 ** 0.1) and math.sqrt(lo * hi) == pytest.approx(10.0)
    assert len(active.BANDS_HZ) == 21 and active.BANDS_HZ[0] == 1 and active.BANDS_HZ[-1] == pytest.approx(100)


def test_multisine_holds_the_spectrum_and_its_derivatives():
    b, v = active.spectrum("vc-a")
    rng = np.random.default_rng(1)
    v = v * rng.uniform(0.2, 2.0, len(v))
    T = 8.0
    exc = active.FloorMotion(b, v, seed=3, period=T, ramp=0.5)
    Ts = 1e-3
    t = 2.0 + np.arange(int(T / Ts)) * Ts  # one period after the ramp
    got = active.band_velocities(exc.vi(t), Ts, b, window="rect")
    assert np.allclose(got, v, rtol=1e-6)
    # vi = d xi / dt and ai = d vi / dt (central differences), through the ramp as well
    t2 = np.linspace(0.0, 1.0, 20001)
    h = t2[1] - t2[0]
    for f, df in ((exc.xi, exc.vi), (exc.vi, exc.ai)):
        y = f(t2)
        d = (y[2:] - y[:-2]) / (2 * h)
        ref = df(t2)[1:-1]
        assert np.max(np.abs(d - ref)) < 2e-3 * np.max(np.abs(ref))
    assert exc.vi(np.array([0.0]))[0] == 0.0 and exc.xi(np.array([0.0]))[0] == 0.0


def test_spectrum_file_errors(tmp_path):
    good = tmp_path / "s.csv"
    good.write_text("band_hz,velocity_um_s\n10,5\n20,3\n")
    b, v = active.spectrum(good)
    assert np.allclose(v, [5e-6, 3e-6], rtol=1e-12) and b[1] == 20
    for text, needle in (("freq,velocity_um_s\n10,5\n", "band_hz"), ("band_hz,velocity_um_s\n11,5\n", "11"),
                         ("band_hz,velocity_um_s\n10,-5\n", "velocity_um_s"),
                         ("band_hz,velocity_um_s\n", "no rows")):
        p = tmp_path / "bad.csv"
        p.write_text(text)
        with pytest.raises(ValueError, match=needle):
            active.spectrum(p)
    with pytest.raises(ValueError, match="^spectrum"):
        active.spectrum(tmp_path)  # a folder


def test_floor_friction_locks_the_platform_at_micrometres():
    """At VC-A amplitudes the bearing's Coulomb friction holds the platform to the floor
    (passive = floor above resonance), while the frictionless spring isolates."""
    plant = active.force_plant(10, 1.2, params="flanking")
    df = active.floor_table(plant, None, "vc-a", measure=4.0, settle=1.0, n_jobs=1)
    hi = df[df["band_hz"] >= 20]
    assert np.allclose(hi["passive_um_s"], hi["floor_um_s"], rtol=0.15)
    assert (hi["passive_linear_um_s"] < 0.2 * hi["floor_um_s"]).all()
    assert df["vc_floor"].iloc[0] in ("VC-A", "above VC-A")


def test_floor_cli_and_errors(tmp_path):
    rc, out, err = _run(["floor", "--spectrum", "vc-a", "--mass", "10", "--pressure", "1.2", "--duration", "4",
                         "--jobs", "1", "--format", "csv"])
    assert rc == 0, err
    lines = out.strip().splitlines()
    assert lines[0].split(",")[:4] == ["member", "band_hz", "floor_um_s", "passive_um_s"]
    assert len(lines) == 1 + len(active.BANDS_HZ)
    bad = tmp_path / "bad.csv"
    bad.write_text("band_hz,velocity_um_s\n7,5\n")
    base = ["floor", "--mass", "10", "--pressure", "1.2"]
    for extra, needle in ((["--spectrum", str(bad)], "spectrum"), (["--spectrum", "vc-z"], "spectrum"),
                          (["--spectrum", "vc-a", "--duration", "1"], "--duration"),
                          (["--spectrum", "vc-a", "--tones", "0"], "--tones"),
                          (["--spectrum", "vc-a", "--controller", "fuzzy"], "--controller")):
        out_file = tmp_path / "o.csv"
        rc, out, err = _run(base + extra + ["--out", str(out_file)])
        assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1, (extra, err)
        assert not out_file.exists()
