"""Real-time-iteration NMPC: same problem as the NMPC, one SQP iteration per sample."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneustudy import active
from pneustudy.studies.active import CONTROL_SET   # the plant the controllers are tuned on


@pytest.fixture(scope="module")
def force():
    return active.force_plant(10.0, 1.2, params=CONTROL_SET)


def _short(plant, ctl, f=3.0):
    return active.closed_loop(plant, ctl, f, duration=1.0, settle=0.4).attrs["summary"]


def test_rti_in_registry(force):
    assert "rti" in active.CONTROLLERS
    ctl = active.make_controller("rti", force)
    assert ctl.name == "rti" and ctl.horizon == 12 and ctl.qp == "daqp"


def test_rti_T3_within_25pct_of_nmpc(force):
    """The 3 Hz transmissibility of one SQP iteration per sample is the full NMPC's (+25 %)."""
    s_rti = _short(force, active.make_controller("rti", force))
    s_nmpc = _short(force, active.make_controller("nmpc", force))
    assert s_rti["failures"] == 0 and s_rti["violations"] == 0
    assert s_rti["T_pct"] <= 1.25 * s_nmpc["T_pct"]
    assert s_rti["T_pct"] < 0.5 * _short(force, active.Passive(force))["T_pct"]


def test_rti_one_step_per_sample_and_times_whole_step(force):
    ctl = active.make_controller("rti", force)
    s = active.closed_loop(force, ctl, 10.0, duration=0.2, settle=0.1).attrs["summary"]
    assert len(ctl.solve_times) == 200  # one entry per control step (the whole step timed)
    assert s["solve_ms_median"] > 0


def test_rti_qp_plugins_agree(force):
    """daqp and qrqp (the exportable one) solve the same convex Gauss-Newton QP."""
    a = active.closed_loop(force, active.make_controller("rti", force, qp="daqp"), 3.0,
                           duration=0.3, settle=0.1)
    b = active.closed_loop(force, active.make_controller("rti", force, qp="qrqp"), 3.0,
                           duration=0.3, settle=0.1)
    assert np.max(np.abs(a["u_cmd"] - b["u_cmd"])) < 1e-6


def test_rti_at_rest_commands_nothing(force):
    ctl = active.make_controller("rti", force)
    ctl.reset()
    meas = active.Measurement(0.0, 0.0, 0.0, force.P_eq)
    assert abs(ctl(0.0, meas)) < 1e-9


def test_rti_linearisation_stable(force):
    ctl = active.make_controller("rti", force, horizon=6)
    assert np.max(np.abs(active.closed_loop_poles(force, ctl))) < 1.0


def test_rti_valve_runs_within_limits():
    p = active.valve_plant(10.0, 1.2, params=CONTROL_SET)
    s = _short(p, active.make_controller("rti", p))
    assert math.isfinite(s["T_pct"]) and s["violations"] == 0


def test_rti_bad_options(force):
    with pytest.raises(ValueError, match="qp"):
        active.make_controller("rti", force, qp="ipopt")
    with pytest.raises(ValueError, match="horizon"):
        active.make_controller("rti", force, horizon=0)


def test_nan_command_is_an_error(force):
    with pytest.raises(RuntimeError, match="nan"):
        active.closed_loop(force, lambda t, m: math.nan, 3.0, duration=0.1, settle=0.05)



def test_timing_table_columns_and_order(force):
    df = active.timing_table(force, {"rti": active.make_controller("rti", force), "passive": active.Passive(force)},
                             [40.0])
    assert list(df.columns) == active.TIMING_COLUMNS
    assert list(df["controller"]) == ["rti", "passive"]
    assert (df["wall_ms_median"] > 0).all() and (df["wall_ms_p99"] >= df["wall_ms_median"]).all()
    assert (df["cpu_ms_p99"] >= df["cpu_ms_median"]).all()
    # the RTI does an optimisation per step, the passive law a few multiplications
    assert df["cpu_ms_median"].iloc[0] > df["cpu_ms_median"].iloc[1]
