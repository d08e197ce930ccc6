"""One evaluation, one number; scans survive a failing point.

* ``active.evaluate`` with the passive controller, at its default (automatic) timing, equals
  ``simulate.simulate`` within 1 % or 0.1 point of T on every set in ``data/params`` (the
  closed loop settles by the simulator's rule, ``pneustudy._grid``).
* A scan (``simulate.sweep``, ``active.evaluate`` / ``score`` / ``robustness``, the
  ``transmissibility``, ``sweep`` and ``active`` commands) returns every point: a point that
  reaches an end stop or does not settle is a row with ``T_pct`` NaN and its ``status``; the
  commands count them on stderr and ``--strict`` makes them an error (exit 1).
"""

from __future__ import annotations

import io
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from pneustudy import _grid, active, cli, params, simulate, spring
from pneustudy.rig import RigError


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _balance_bar(base, m):
    pp = base.operating_point(mass_kg=m)
    return spring.equilibrium_pressure(pp.geometry, pp.rig.moving_mass, p_atm=pp.gas.p_atm,
                                       n_springs=pp.rig.n_springs) / 1e5


# --------------------------------------------------------------------------------------------
# one evaluation, one number
# --------------------------------------------------------------------------------------------

#: A small grid (the broad one, 10-50 kg x 1-100 Hz, is in the closing note): the default
#: point, a heavier payload at its static-balance pressure, below/at/above the resonance.
EVAL_GRID = [(10.0, 1.2, f) for f in (3.0, 10.0, 40.0)] + [(30.0, None, f) for f in (7.0, 100.0)]


@pytest.mark.timeout(600)
@pytest.mark.parametrize("name", params.available())
def test_evaluate_passive_equals_the_simulator(name):
    base = params.load(name)
    for m, pb, f in EVAL_GRID:
        pb = _balance_bar(base, m) if pb is None else pb
        p = base.operating_point(mass_kg=m, pressure_bar=pb)
        try:
            s = simulate.simulate(p, f, timeseries=False).summary
        except RigError as err:
            s = {"status": _grid.status_of(err), "T_pct": math.nan}
        plant = active.force_plant(m, pb, params=base)
        row = active.evaluate(plant, active.Passive(plant), [f], extra=True).iloc[0]
        assert row["status"] == s["status"], (name, m, pb, f, row["status"], s["status"])
        if s["status"] != "ok":
            assert math.isnan(row["T_pct"])
            continue
        Ts, Ta = s["T_pct"], row["T_pct"]
        assert abs(Ta / Ts - 1) <= 0.01 or abs(Ta - Ts) <= 0.1, (name, m, pb, f, Ts, Ta)
        # the settling time covers the rig's slowest mode, as the simulator's decay rule does
        assert row["settle_s"] >= _grid.transient_time(p) - 1e-9


def test_default_point_cli_prints_the_simulators_numbers(capsys):
    """The issue's case: the default set at 10 kg / 1.2 bar (40 Hz was 6.38 % vs 1.14 %)."""
    code, out, _ = run(capsys, "active", "--controller", "passive", "--mass", "10", "--pressure", "1.2",
                       "--freq", "10,40", "--format", "csv")
    assert code == 0
    df = pd.read_csv(io.StringIO(out))
    sim = simulate.sweep([10.0, 40.0], [10.0], [1.2], progress=False)
    assert (df.status == "ok").all()
    np.testing.assert_allclose(df.T_pct, sim.T_pct, rtol=0.01)


def test_shared_decay_rule():
    p = params.load("flanking").operating_point(mass_kg=10, pressure_bar=1.2)
    t = _grid.transient_time(p)
    assert t > active.default_times(40.0)[0]  # the lightly damped set rings past the old 0.6 s
    assert _grid.decay_duration(p, 40.0) == pytest.approx(t + 1.0)


def test_period_ratios_of_a_pure_sine():
    """Exact periods although the samples do not fall on them (7 Hz at 1 kHz)."""
    t = np.arange(2001) * 1e-3
    w = 2 * math.pi * 7.0
    r = active.period_ratios(t, 0.3 * np.sin(w * t + 0.4), np.cos(w * t), 7.0)
    assert r.size == 14
    np.testing.assert_allclose(r, 0.3, rtol=2e-4)


# --------------------------------------------------------------------------------------------
# scans survive a failing point
# --------------------------------------------------------------------------------------------

def test_sweep_returns_every_point_with_status():
    # the paper set at 30 kg / 1.6 bar, the paper protocol: the rig reaches its end stop at 4 Hz
    df = simulate.sweep([3.0, 4.0, 5.0], params="paper", mass_kg=30, pressure_bar=1.6, protocol="paper",
                        progress=False)
    assert list(df.status) == ["ok", "end stop", "ok"]
    assert math.isnan(df.T_pct[1]) and np.isfinite(df.T_pct[[0, 2]]).all()
    assert "end stop" in df.error[1] and df.error[0] == ""
    with pytest.raises(RigError, match="end stop"):
        simulate.sweep([4.0], params="paper", mass_kg=30, pressure_bar=1.6, protocol="paper",
                       progress=False, on_error="raise")


def test_unsettled_run_reports_no_T():
    """1e-9 kg: the simulator finds no steady window (it used to report 139 %)."""
    df = simulate.sweep([20.0], [1e-9, 10.0], [1.2], progress=False)
    assert list(df.status) == ["not settled", "ok"]
    assert math.isnan(df.T_pct[0]) and not df.settled[0] and np.isfinite(df.T_pct[1])
    assert "not settled" in df.error[0]
    # a single run keeps its (flagged) summary
    s = simulate.simulate(params.load().operating_point(mass_kg=1e-9, pressure_bar=1.2), 20.0,
                          timeseries=False).summary
    assert s["status"] == "not settled" and not s["settled"]
    # a manual window is the window asked for
    s = simulate.simulate(params.load().operating_point(mass_kg=10, pressure_bar=1.2), 20.0, duration=0.2,
                          discard=0.0, timeseries=False).summary
    assert s["status"] == "ok"


def test_transmissibility_cli_keeps_going_past_an_end_stop(capsys):
    argv = ["transmissibility", "--set", "paper", "--model", "nonlinear", "--protocol", "paper", "--mass", "30",
            "--pressure", "1.6", "--freq", "3:5:1", "--format", "csv"]
    code, out, err = run(capsys, *argv)
    assert code == 0
    df = pd.read_csv(io.StringIO(out))
    assert list(df.freq_hz) == [3, 4, 5] and list(df.status) == ["ok", "end stop", "ok"]
    assert math.isnan(df.T_pct[1])
    assert "1 of 3 points have no T (1 end stop; at 4 Hz)" in err
    code, out, err = run(capsys, *argv, "--strict")
    assert code == 1 and out == "" and "--strict" in err and "end stop" in err


def test_sweep_cli_strict_and_count(capsys, tmp_path):
    argv = ["sweep", "--mass", "1e-9,10", "--pressure", "1.2", "--freq", "20", "--format", "csv"]
    code, out, err = run(capsys, *argv)
    assert code == 0
    df = pd.read_csv(io.StringIO(out))
    assert list(df.status) == ["not settled", "ok"] and df.T_pct.isna().tolist() == [True, False]
    assert "1 of 2 points have no T (1 not settled" in err
    out_file = tmp_path / "s.csv"
    code, _, err = run(capsys, *argv, "--strict", "--out", str(out_file))
    assert code == 1 and not out_file.exists() and "not settled" in err


def test_evaluate_score_robustness_survive_an_end_stop():
    """baseline, 50 kg, 2.0 bar, 3 Hz: the passive rig reaches its lower stop (20 Hz does not)."""
    plant = active.force_plant(50, 2.0, params="baseline")
    df = active.evaluate(plant, active.Passive(plant), [3.0, 20.0], extra=True)
    assert list(df.status) == ["end stop", "ok"]
    assert math.isnan(df.T_pct[0]) and np.isfinite(df.T_pct[1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sky = active.make_controller("skyhook", plant)
        sc = active.score(plant, sky, [3.0, 20.0], against=("passive",), name="sky")
    assert set(sc.controller) == {"passive", "sky"}
    row = sc.set_index("controller").loc["passive"]
    assert row["score"] == pytest.approx(1.0) and "3 (end stop)" in row["failed_at_hz"]
    assert math.isnan(row["T_pct@3"]) and np.isfinite(row["T_pct@20"])
    rb = active.robustness(active.Passive(plant), plant, [50.0], [2.0, 2.4], [3.0])
    assert len(rb) == 2 and rb.status.iloc[0] == "end stop"


@pytest.mark.timeout(600)
def test_active_cli_unsettled_point_has_no_T(capsys):
    """skyhook on a 1e-9 kg payload at 40 Hz: no steady window (it used to report 92 494 %)."""
    code, out, err = run(capsys, "active", "--controller", "skyhook", "--mass", "1e-9", "--pressure", "1.2",
                         "--freq", "40", "--format", "csv")
    assert code == 0
    df = pd.read_csv(io.StringIO(out))
    assert df.status.tolist() == ["not settled"] and df.T_pct.isna().all()
    assert "1 not settled" in err
    code, _, _ = run(capsys, "active", "--controller", "skyhook", "--mass", "1e-9", "--pressure", "1.2",
                     "--freq", "40", "--strict")
    assert code == 1
