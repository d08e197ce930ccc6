"""``pneustudy active``: output columns, --timing, exit status 2 on bad input, Ctrl-C."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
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
                             "peak_force_n", "peak_stroke_mm", "status", "T_payload_pct", "violations",
                             "fallbacks", "limit_hit", "failed"]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert rows[0]["failed"] is False and rows[0]["violations"] == 0
    assert rows[0]["T_pct"] < 20 and rows[0]["peak_force_n"] <= 100


@pytest.mark.parametrize("controller", ["pid", "rti"])
def test_output_byte_identical_without_timing(controller):
    # two_mass_phys: its slowest mode decays in 0.9 s (the default set's takes 57 s to settle)
    argv = ["active", "--controller", controller, "--freq", "10", "--mass", "10", "--pressure", "1.2",
            "--set", "two_mass_phys", "--format", "csv"]
    rc1, out1, _ = _run(argv)
    rc2, out2, _ = _run(argv)
    assert rc1 == rc2 == 0 and out1 == out2
    assert "solve_ms" not in out1


def test_timing_columns():
    rc, out, err = _run(["active", "--controller", "rti", "--freq", "10", "--mass", "10", "--pressure",
                         "1.2", "--set", "two_mass_phys", "--format", "json", "--timing"])
    assert rc == 0, err
    (row,) = json.loads(out)
    assert list(row)[-2:] == ["solve_ms_median", "solve_ms_p99"]
    assert 0 < row["solve_ms_median"] <= row["solve_ms_p99"]


@pytest.mark.parametrize("argv, needle", [
    (["--controller", "fuzzy"], "--controller"),
    (["--controller", "mpc", "--horizon", "0"], "--horizon"),
    (["--controller", "pid", "--horizon", "5"], "--horizon"),
    (["--controller", "pid", "--f-max", "0"], "--f-max"),
    (["--controller", "pid", "--actuator", "valve", "--mdot-max", "-1"], "--mdot-max"),
    (["--controller", "pid", "--mass", "10,20"], "--mass"),
    (["--controller", "pid", "--freq", "500"], "--freq"),
    (["--controller", "pid", "--freq", "3,250"], "--freq"),
    (["--controller", "pid", "--freq", "0.1"], "--freq"),
    (["--controller", "pid", "--freq", "3000", "--freq-unit", "rad/s"], "--freq"),
    (["--controller", "pid", "--actuator", "force", "--mdot-max", "2"], "--mdot-max"),
    (["--controller", "pid", "--actuator", "valve", "--f-max", "50"], "--f-max"),
    (["--controller", "skyhook", "--horizon", "10"], "--horizon"),
    (["--controller", "rti", "--horizon", "0"], "--horizon"),
])
def test_bad_input_exit_2(argv, needle):
    base = {"--freq": "3", "--mass": "10", "--pressure": "1.2"}
    for k, v in base.items():
        if k not in argv:
            argv = argv + [k, v]
    rc, out, err = _run(["active"] + argv)
    assert rc == 2
    assert needle in err and len(err.strip().splitlines()) == 1


def test_bad_freq_names_allowed_range():
    rc, _, err = _run(["active", "--controller", "pid", "--freq", "500", "--mass", "10", "--pressure", "1.2"])
    assert rc == 2 and "allowed [0.5, 200] Hz" in err


@pytest.mark.timeout(180)
def test_ctrl_c_during_ipopt_exit_130_no_output(tmp_path):
    """SIGINT while the NMPC runs (IPOPT solves take most of each step) stops the run."""
    out = tmp_path / "nmpc.csv"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    cmd = [sys.executable, "-c", "import sys; from pneustudy import cli; sys.exit(cli.main())", "active", "--controller", "nmpc", "--freq", "1,1,1",
           "--mass", "10", "--pressure", "1.2", "--out", str(out)]
    # the default SIGINT of a terminal's process (a suite started in the background passes it on ignored)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(8.0)  # start-up and the design take 3-5 s; three 1 Hz runs take minutes
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert not out.exists() and not list(tmp_path.iterdir())
