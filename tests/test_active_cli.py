"""``pneustudy active``: output columns, exit status 2 on bad input."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stderr, redirect_stdout

import pytest

from pneustudy import cli


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue(), err.getvalue()


def test_columns_json():
    rc, out, err = _run(["active", "--controller", "pid", "--actuator", "force", "--freq", "3,20",
                         "--mass", "10", "--pressure", "1.2", "--format", "json"])
    assert rc == 0, err
    rows = json.loads(out)
    assert [r["freq_hz"] for r in rows] == [3, 20]
    assert list(rows[0]) == ["freq_hz", "mass_kg", "pressure_bar", "controller", "actuator", "T_pct",
                             "peak_force_n", "peak_stroke_mm", "solve_ms_median"]
    assert rows[0]["T_pct"] < 20 and rows[0]["peak_force_n"] <= 100


@pytest.mark.parametrize("argv, needle", [
    (["--controller", "fuzzy"], "--controller"),
    (["--controller", "mpc", "--horizon", "0"], "--horizon"),
    (["--controller", "pid", "--horizon", "5"], "--horizon"),
    (["--controller", "pid", "--f-max", "0"], "--f-max"),
    (["--controller", "pid", "--actuator", "valve", "--mdot-max", "-1"], "--mdot-max"),
    (["--controller", "pid", "--mass", "10,20"], "--mass"),
])
def test_bad_input_exit_2(argv, needle):
    base = {"--freq": "3", "--mass": "10", "--pressure": "1.2"}
    for k, v in base.items():
        if k not in argv:
            argv = argv + [k, v]
    rc, out, err = _run(["active"] + argv)
    assert rc == 2
    assert needle in err and len(err.strip().splitlines()) == 1
