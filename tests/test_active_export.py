"""``pneustudy export``: the generated C step, compiled by the system compiler, called through
ctypes on a recorded measurement trace, gives the Python controller's commands."""

from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

from pneustudy import active, cli
from pneustudy.studies.active import CONTROL_SET   # the plant the controllers are tuned on


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue(), err.getvalue()


class _Recorder:
    """Record what a controller sees and commands."""

    def __init__(self, ctl):
        self.ctl, self.name = ctl, ctl.name
        self.y, self.u = [], []

    def reset(self):
        self.ctl.reset()
        self.y, self.u = [], []

    def __call__(self, t, meas):
        u = self.ctl(t, meas)
        self.y.append([meas.a0, meas.ai, meas.z, meas.p])
        self.u.append(u)
        return u


#: The set of the family member ``mount`` (a second plant for the export's fidelity).
MOUNT = active.family_sets("experiment")[0]["mount"]
#: Known defects of the exported MPC on the default set (the paper's stiff spring), reported:
#: the compiled qrqp QP returns a failure at sample 64 of the force trace (the same casadi step
#: evaluated in Python agrees with the daqp controller to 1e-10), and on the valve qrqp and daqp
#: settle on commands 3.9e-6 kg/s apart (0.13 % of the limit) at one sample.
EXPORT_DEFECTS = {("paper", "mpc", "force"): "compiled qrqp fails at sample 64",
                  ("paper", "mpc", "valve"): "qrqp and daqp 3.9e-6 kg/s apart"}


@pytest.mark.timeout(240)
@pytest.mark.parametrize("setname", [CONTROL_SET, "mount"])
@pytest.mark.parametrize("name, actuator", [("mpc", "force"), ("rti", "force"), ("mpc", "valve")])
def test_compiled_export_matches_python(tmp_path, name, actuator, setname, request):
    why = EXPORT_DEFECTS.get((setname, name, actuator))
    if why:
        request.applymarker(pytest.mark.xfail(strict=True, reason=why))
    plant = active.make_plant(actuator, 10.0, 1.2, params=MOUNT if setname == "mount" else setname)
    opts = {"disturbance": "decay"} if name == "mpc" else {}  # what the C step implements
    ctl = active.make_controller(name, plant, **opts)
    rec = _Recorder(ctl)
    active.closed_loop(plant, rec, 3.0, duration=0.4, settle=0.1, seed=3)
    assert ctl.failures == 0
    u_py = np.array(rec.u)
    assert np.max(np.abs(u_py)) > 0.1 * plant.limit  # the trace exercises the controller
    ex = active.export_controller(ctl, tmp_path / "out")
    lib = active.compile_shared(ex, opt="-O0")
    c = active.CStep(lib, ex["stem"], ex["nmem"])
    u_c = np.array([c(y) for y in rec.y])
    # SI units: N for the force actuator, kg/s for the valve (limit 3e-3 kg/s); both sides use the
    # same gains, so the BLAS kernel cancels out (the C step does its own arithmetic, -O0)
    assert np.max(np.abs(u_c - u_py)) <= 1e-6
    c.reset()
    assert abs(c(rec.y[0]) - u_py[0]) <= 1e-6  # init() restarts from rest


def test_export_cli_files_header_readme(tmp_path):
    out = tmp_path / "mpc"
    rc, text, err = _run(["export", "--controller", "mpc", "--mass", "10", "--pressure", "1.2",
                          "--out", str(out)])
    assert rc == 0, err
    names = sorted(p.name for p in out.iterdir())
    # the marker lets a later export replace the folder whole (a folder without it is refused)
    assert names == [".pneustudy-output", "README.md", "pneustudy_mpc.c", "pneustudy_mpc.h", "pneustudy_mpc_casadi.c",
                     "pneustudy_mpc_casadi.h"]
    h = (out / "pneustudy_mpc.h").read_text()
    assert "int pneustudy_mpc_step(const double y[4], double mem[PNEUSTUDY_MPC_NMEM], double *u);" in h
    assert "#define PNEUSTUDY_MPC_TS 0.001" in h
    readme = (out / "README.md").read_text()
    for needle in ("0.001 s", "m/s^2", "Pa", "(N)", "+-100 N", "--mass 10"):
        assert needle in readme
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left


@pytest.mark.parametrize("argv, needle", [
    (["--controller", "nmpc"], "--controller"),
    (["--controller", "mpc", "--horizon", "0"], "--horizon"),
    (["--controller", "mpc", "--mass", "-1"], "--mass"),
    (["--controller", "rti", "--pressure", "0.5"], "--pressure"),
])
def test_export_bad_input_exit_2_no_output(tmp_path, argv, needle):
    out = tmp_path / "x"
    for k, v in (("--mass", "10"), ("--pressure", "1.2")):
        if k not in argv:
            argv = argv + [k, v]
    rc, _, err = _run(["export"] + argv + ["--out", str(out)])
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_export_out_is_a_file_or_missing_parent(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    rc, _, err = _run(["export", "--controller", "mpc", "--mass", "10", "--pressure", "1.2", "--out", str(f)])
    assert rc == 2 and "--out" in err
    rc, _, err = _run(["export", "--controller", "mpc", "--mass", "10", "--pressure", "1.2",
                       "--out", str(tmp_path / "no" / "such")])
    assert rc == 2 and "--out" in err


def test_export_refuses_the_harmonic_mpc():
    p = active.force_plant(params=CONTROL_SET)
    with pytest.raises(ValueError, match="disturbance='decay'"):
        active.step_function(active.make_controller("mpc", p, horizon=10))


def test_export_refuses_other_controllers():
    p = active.force_plant(params=CONTROL_SET)
    with pytest.raises(ValueError, match="cannot be exported"):
        active.step_function(active.make_controller("lqr", p))
