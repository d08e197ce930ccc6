"""Evaluation across plants (family members and the rubber's mismatch corners) and the robust controller."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pandas as pd
import pytest

from pneustudy import active, cli, params

FAM = ["flanking", "paper"]


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue(), err.getvalue()


def test_family_sets_forms():
    members, nominal = active.family_sets(FAM)
    assert list(members) == FAM and nominal == "flanking"
    members, nominal = active.family_sets({"x": params.load("paper"), "y": params.load("flanking")})
    assert nominal == "x"
    members, nominal = active.family_sets("experiment")
    assert nominal in members and len(members) >= 2
    with pytest.raises(ValueError, match="^family"):
        active.family_sets("no_such_family")
    with pytest.raises(ValueError, match="given twice"):
        active.family_sets(["paper", "paper"])


def test_mismatch_corners_move_each_field_by_frac():
    base = params.load("flanking")
    pts = active.mismatch_points(base, 0.2)
    assert len(pts) == 8 and len({lab for lab, _, _ in pts}) == 8
    for lab, ch, s in pts:
        for key, short in active.MISMATCH_FIELDS.items():
            assert s.get(key) == pytest.approx(base.get(key) * (1 + ch[short]), rel=1e-12)
            assert abs(ch[short]) == pytest.approx(0.2)
    with pytest.raises(ValueError, match="^mismatch"):
        active.mismatch_points(params.load("paper"), 0.2)  # alpha 1.74 * 1.2 > 2
    with pytest.raises(ValueError, match="^mismatch"):
        active.mismatch_points(base, 0.0)


def test_evaluate_family_rows_and_passive_reference():
    plant = active.force_plant(10, 1.2)
    df = active.evaluate(plant, "passive", [20.0], family=FAM, mismatch=0.2, n_jobs=2, settle=0.6)
    assert list(df.columns) == active.FAMILY_COLUMNS
    assert len(df) == 2 + 8
    assert list(df["member"][:2]) == FAM and (df["mismatch"][:2] == "0").all()
    # the passive controller is its own reference: same deterministic run
    assert np.allclose(df["above_passive_pt"], 0.0, atol=1e-9)
    assert not df["failed"].any()
    # the corners are different plants
    assert df["T_payload_pct"][2:].std() > 0
    worst = active.worst_case(df)
    assert list(worst.columns) == active.WORST_COLUMNS
    assert worst["T_worst_pct"].iloc[0] == pytest.approx(df["T_payload_pct"].max())
    with pytest.raises(ValueError, match="^extra: not with family"):
        active.evaluate(plant, "passive", [20.0], family=FAM, extra=True)
    with pytest.raises(ValueError, match="^n_jobs"):
        active.evaluate(plant, active.make_controller("passive", plant), [20.0], n_jobs=2)
    with pytest.raises(ValueError, match="^controller"):
        active.evaluate(plant, "passive", [20.0])
    one = active.evaluate(plant, active.make_controller("passive", plant), [20.0])
    assert list(one.columns) == active.COLUMNS


def test_limit_report_names_the_limit():
    plant = active.force_plant(10, 1.2)
    ts = pd.DataFrame({"z": [0.0, 2 * plant.stroke, 0.0], "force_n": [0.0, 0.0, 2 * plant.f_max],
                       "p_abs": [plant.P_eq] * 3})
    n, which = active.limit_report(plant, ts)
    assert n == 2 and which == "stroke+force"
    assert active.limit_report(plant, ts.iloc[[0]]) == (0, "")


def test_robust_holds_where_ff_loses_its_lead():
    """A 20 % stiffer rubber: ff's residual is about T_passive |dK/K| (issue 21); robust identifies K.

    On the flanking member's rig (set ``flanking``: rubber order 0.5, a spring force the 100 N coil
    can cancel at 3 Hz), where the actuator is not the limit; the default set ``paper`` (order
    1.74) has no +20 % order corner (it would leave (0, 2)) and its spring at 3 Hz needs more
    than the coil gives."""
    plant = active.force_plant(10, 1.2, params="flanking")
    corner = dict((lab, s) for lab, _, s in active.mismatch_points(plant.params, 0.2))["E+20% b+20% a+20%"]
    true = active.force_plant(10, 1.2, params=corner)
    T = {}
    for name in ("ff", "robust"):
        ctl = active.make_controller(name, plant)
        r = active.closed_loop(true, ctl, 3.0, settle=3.0, duration=3.0 + active.default_times(3.0)[1])
        T[name] = r.T_pct
        assert r.summary["violations"] == 0
    assert T["ff"] > 8.0
    assert T["robust"] < 5.0
    # the identified non-gas impedance is the stiffer rubber's (within 10 %)
    ctl = active.make_controller("robust", plant)
    active.closed_loop(true, ctl, 3.0, settle=3.0, duration=3.7)
    assert abs(ctl.K_id.real / (1.2 * plant.k_rubber) - 1) < 0.1


def test_robust_registered_and_options_checked():
    assert "robust" in active.CONTROLLERS
    plant = active.force_plant(10, 1.2)
    assert isinstance(active.make_controller("robust", plant, memory=1.0), active.RobustFeedforward)
    with pytest.raises(ValueError, match="^memory"):
        active.make_controller("robust", plant, memory=0.0)
    with pytest.raises(ValueError, match="^nope"):
        active.make_controller("robust", plant, nope=1)


def test_cli_family_worst_and_errors():
    rc, out, err = _run(["active", "--controller", "passive", "--family", "experiment", "--freq", "40",
                         "--mass", "10", "--pressure", "1.2", "--worst", "--jobs", "2", "--format", "json"])
    assert rc == 0, err
    rows = json.loads(out)
    assert list(rows[0]) == active.WORST_COLUMNS and rows[0]["failed_points"] == 0
    base = ["active", "--controller", "pid", "--freq", "3", "--mass", "10", "--pressure", "1.2"]
    for extra, needle in ((["--mismatch", "0"], "--mismatch"), (["--mismatch", "2"], "--mismatch"),
                          (["--jobs", "2"], "--jobs"), (["--worst"], "--worst"),
                          (["--family", "nope"], "family"),
                          (["--family", "experiment", "--set", "paper"], "--family")):
        rc, out, err = _run(base + extra)
        assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1, (extra, err)
