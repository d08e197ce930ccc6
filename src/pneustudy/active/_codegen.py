"""Controllers exported as C: the whole control step as one casadi Function (private module).

:func:`step_function` writes the control step of a linear MPC
(:class:`~pneustudy.active._controllers._mpc.LinearMPC`) or of the real-time-iteration NMPC
(:class:`~pneustudy.active._controllers._rti.RTI`) as one casadi ``Function`` ``step(y, mem) -> (u,
mem_next)``: the Kalman update of :meth:`~pneustudy.active.ObserverController.estimate`
(with the pressure tare), the actuator's deliverable range
(:meth:`~pneustudy.active.Controller.command_bounds`, for the valve the ISO 6358
capacity at the measured pressure), the optimisation (the MPC's QP; the RTI's one
``sqpmethod`` iteration from the shifted plan) with casadi's qrqp (the QP solver casadi
generates self-contained C for) and the clipping. :func:`export_controller` generates C
from it with ``casadi.CodeGenerator``, adds a wrapper with fixed-size static work arrays
(no allocation at run time), a header and a README. :func:`compile_shared` builds a shared
library with the system compiler; :class:`CStep` calls it through ctypes.

The controller state lives in the caller's ``mem`` array (``nx`` estimate, previous
command, previous bogie acceleration, pressure tare, a started flag and, for the RTI, the
shifted plan): one array per controller instance, all zeros at start.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ._plants import Plant

#: Controllers :func:`export_controller` accepts.
EXPORTABLE = ("mpc", "rti")
#: qrqp options of the exported MPC QP (tolerances tighter than the defaults of 1e-8).
_QRQP_OPTS = {"print_iter": False, "print_header": False, "print_info": False,
              "constr_viol_tol": 1e-12, "dual_inf_tol": 1e-12}


def _bounds(plant: Plant, p, ca):
    """``(lo, hi)`` of :meth:`Controller.command_bounds` as casadi expressions."""
    return plant.actuator.command_bounds_casadi(plant.rig, p, ca)


def _estimate(ctl, y, mem, ca):
    """Kalman update of :meth:`ObserverController.estimate`; returns ``(x, p0, u_prev)``."""
    m = ctl.model
    nx = m.nx
    x, u_prev, ai_prev, p0, started = mem[:nx], mem[nx], mem[nx + 1], mem[nx + 2], mem[nx + 3]
    xp = ca.mtimes(ca.DM(m.A), x) + ca.DM(m.B[:, 0]) * u_prev + ca.DM(m.G[:, 0]) * ai_prev
    p0 = ca.if_else(started > 0.5, p0, y[3])  # tare: the first pressure sample is the reference
    yy = ca.vertcat(y[0], y[1], y[2], y[3] - p0)
    ysel = ca.vertcat(*[yy[i] for i in ctl.yidx])
    x = xp + ca.mtimes(ca.DM(ctl.M), ysel - ca.mtimes(ca.DM(ctl.Cy), xp))
    return x, p0, u_prev


def _mpc_law(ctl, x, ai, lo, hi, u_prev, ca):
    """The LinearMPC's QP (qrqp) from the estimate; a non-finite solution keeps ``u_prev``."""
    if getattr(ctl, "disturbance", "decay") != "decay":
        raise ValueError("controller: the C export implements the MPC's decaying disturbance "
                         "prediction; build it with disturbance='decay' (the harmonic one tracks "
                         "the frequency in Python only)")
    N, su = ctl.horizon, ctl._su
    aiu = ai if ctl.feedforward else 0.0
    g = ca.vertcat(2.0 * (ca.mtimes(ca.DM(ctl._Fx), x) + ca.DM(ctl._Fa) * aiu) * su, ctl._g_lin_e)
    zfree = ca.mtimes(ca.DM(ctl._Az), x) + ca.DM(ctl._Lz) * aiu
    lba, uba = [], []
    if ctl._rate:
        up = x[ctl.model.index("uprev")] / su if ctl.model.delay else 0.0
        e0 = np.zeros(ctl._n_rate)
        e0[0] = 1.0
        lba.append(ca.DM(ctl._lo_rate) + ca.DM(e0) * up)
        uba.append(ca.DM(ctl._hi_rate) + ca.DM(e0) * up)
    for j in range(zfree.shape[0]):
        lba += [-ca.inf, -ctl._zmax - zfree[j]]
        uba += [ctl._zmax - zfree[j], ca.inf]
    lbx = ca.vertcat(ca.repmat(lo / su, N, 1), 0.0)
    ubx = ca.vertcat(ca.repmat(hi / su, N, 1), ca.inf)
    qp = ca.conic("mpc_qp", "qrqp", {"h": ctl._H.sparsity(), "a": ctl._A.sparsity()},
                  dict(_QRQP_OPTS, error_on_fail=False))
    sol = qp(h=ctl._H, a=ctl._A, g=g, lba=ca.vertcat(*lba), uba=ca.vertcat(*uba), lbx=lbx, ubx=ubx)
    u = sol["x"][0] * su
    return ca.if_else(ca.fabs(u) < ca.inf, u, u_prev), []  # NaN fails the comparison too


def _rti_law(ctl, x, ai, lo, hi, u_prev, plan, ca):
    """One RTI iteration (sqpmethod + qrqp) from the shifted plan; returns ``(u, plan_next)``."""
    from ._controllers._rti import rti_solver

    N, lim = ctl.horizon, ctl.plant.limit
    w_plan, has = plan[: 2 * N], plan[2 * N]
    w_init = ca.vertcat(ca.repmat(u_prev / lim, N, 1), ca.DM.zeros(N, 1))
    w0 = ca.if_else(has > 0.5, w_plan, w_init)
    lbv = ca.vertcat(ca.repmat(lo / lim, N, 1), ca.DM(ctl._lbv[N:]))
    ubv = ca.vertcat(ca.repmat(hi / lim, N, 1), ca.DM(ctl._ubv[N:]))
    S = rti_solver(ctl.rti_nlp, ctl.rti_hess, "qrqp", ca, name="rti_sqp")
    sol = S(x0=w0, p=ca.vertcat(x, ai), lbx=lbv, ubx=ubv, lbg=ca.DM(ctl._lbg_r), ubg=ca.DM(ctl._ubg_r))
    wv = sol["x"]
    bad = ca.logic_not(ca.sum1(ca.fabs(wv)) < ca.inf)  # a sum keeps NaN and inf; NaN fails "<"
    us = ca.fmin(ca.fmax(wv[:N], lbv[:N]), ubv[:N])
    shifted = ca.vertcat(wv[1:N], wv[N - 1], wv[N + 1:], wv[2 * N - 1])
    # a non-finite step keeps the previous command and drops the plan (the next step starts
    # from the previous command held, as after a reset)
    u = ca.if_else(bad, u_prev, us[0] * lim)
    plan_next = ca.if_else(bad, ca.DM.zeros(2 * N + 1, 1), ca.vertcat(shifted, 1.0))
    return u, [plan_next]


def step_function(ctl, ca=None, name: str = "step"):
    """The control step of ``ctl`` as one casadi Function ``step(y, mem) -> (u, mem_next)``.

    Parameters
    ----------
    ctl : LinearMPC or RTI
        A built-in MPC or RTI controller (designed for its plant).
    ca : module, optional
        ``casadi``.
    name : str
        Name of the Function (the C symbol).

    Returns
    -------
    step : casadi.Function
        Inputs ``y`` (4: platform acceleration m/s^2, bogie acceleration m/s^2, relative
        displacement m, chamber pressure Pa absolute) and ``mem``; outputs ``u`` (N, or kg/s
        for the valve) and ``mem_next``.
    nmem : int
        Length of ``mem`` (zeros at start).
    """
    if ca is None:
        import casadi as ca
    from ._controllers._mpc import LinearMPC
    from ._controllers._rti import RTI

    if not isinstance(ctl, (LinearMPC, RTI)):
        raise ValueError(f"controller: {getattr(ctl, 'name', ctl)!r} cannot be exported; allowed: "
                         f"{', '.join(EXPORTABLE)}")
    nx = ctl.model.nx
    rti = isinstance(ctl, RTI)
    nplan = 2 * ctl.horizon + 1 if rti else 0
    nmem = nx + 4 + nplan
    y = ca.MX.sym("y", 4)
    mem = ca.MX.sym("mem", nmem)
    x, p0, u_prev = _estimate(ctl, y, mem, ca)
    lo, hi = _bounds(ctl.plant, y[3], ca)
    if rti:
        u, extra = _rti_law(ctl, x, y[1], lo, hi, u_prev, mem[nx + 4:], ca)
    else:
        u, extra = _mpc_law(ctl, x, y[1], lo, hi, u_prev, ca)
    u = ca.fmin(ca.fmax(u, lo), hi)
    mem_next = ca.vertcat(x, u, y[1], p0, 1.0, *extra)
    step = ca.Function(name, [y, mem], [u, mem_next], ["y", "mem"], ["u", "mem_next"])
    return step, nmem


_HEADER = """/* {stem}.h: {title}, generated by pneustudy {version} (casadi {casadi}).
 * Plant: {actuator} actuator, {mass:g} kg payload, {pressure:g} bar absolute, parameter set '{pset}'.
 * Sample time {Ts:g} s: call {stem}_step once per sample. See README.md. */
#ifndef {guard}
#define {guard}
#ifdef __cplusplus
extern "C" {{
#endif

/* Length of the controller memory (one array per controller instance). */
#define {STEM}_NMEM {nmem}
/* Sample time (s). */
#define {STEM}_TS {Ts!r}

/* Zero the memory: call once before the first step (the rig at rest). */
void {stem}_init(double mem[{STEM}_NMEM]);

/* One control step. y[4] = platform acceleration (m/s^2), bogie acceleration (m/s^2),
 * relative displacement X0 - Xi (m, 0 at the static equilibrium), chamber pressure (Pa,
 * absolute). Writes the command to *u ({unit}) and updates mem in place.
 * Returns 0 on success, nonzero if the generated code failed (then *u is the previous command). */
int {stem}_step(const double y[4], double mem[{STEM}_NMEM], double *u);

#ifdef __cplusplus
}}
#endif
#endif
"""

_WRAPPER = """/* {stem}.c: fixed-size wrapper around the casadi-generated {stem}_casadi.c. */
#include <string.h>
#include "{stem}.h"
#include "{stem}_casadi.h"

static const casadi_real *ps_arg[{sz_arg}];
static casadi_real *ps_res[{sz_res}];
static casadi_int ps_iw[{sz_iw} + 1];
static casadi_real ps_w[{sz_w} + 1];
static double ps_mem_next[{STEM}_NMEM];

void {stem}_init(double mem[{STEM}_NMEM]) {{
  memset(mem, 0, sizeof(double) * {STEM}_NMEM);
}}

int {stem}_step(const double y[4], double mem[{STEM}_NMEM], double *u) {{
  int flag, m;
  double u_prev = mem[{iu_prev}];
  ps_arg[0] = y;
  ps_arg[1] = mem;
  ps_res[0] = u;
  ps_res[1] = ps_mem_next;
  m = {fname}_checkout();
  flag = {fname}(ps_arg, ps_res, ps_iw, ps_w, m);
  {fname}_release(m);
  if (flag) {{
    *u = u_prev;
    return flag;
  }}
  memcpy(mem, ps_mem_next, sizeof(double) * {STEM}_NMEM);
  return 0;
}}
"""

_README = """# {title}

Generated by `pneustudy export --controller {name} --actuator {actuator} --mass {mass:g} --pressure {pressure:g}`
(pneustudy {version}, casadi {casadi}); parameter set `{pset}`. The code is plain C99 with
no allocation at run time and no dependency beyond `libm`.

## Files
- `{stem}.h`: the interface (`{stem}_init`, `{stem}_step`, `{STEM}_NMEM`, `{STEM}_TS`).
- `{stem}.c`: the wrapper (static work arrays of fixed size).
- `{stem}_casadi.c`, `{stem}_casadi.h`: the control step generated by casadi's CodeGenerator.

Build a shared library: `gcc -O2 -fPIC -shared {stem}.c {stem}_casadi.c -o lib{stem}.so -lm`
(or compile the two C files into the real-time target's firmware).

## Timing
Sample time **{Ts:g} s** ({fs:g} Hz). Call `{stem}_step` once per sample with the newest
measurement; apply the returned command at the next sample (the design assumes the
one-sample delay of a 1 kHz loop). Call `{stem}_init` once with the rig at rest at its
static pressure (the first pressure sample is taken as the reference).

## Inputs `y[4]` (SI)
| index | quantity | unit |
| --- | --- | --- |
| 0 | platform acceleration | m/s^2 |
| 1 | bogie (base) acceleration | m/s^2 |
| 2 | relative displacement `X0 - Xi`, 0 at the static equilibrium | m |
| 3 | chamber pressure, absolute | Pa |

## Output
`*u`: {output} ({unit}), within {limits}.

## Memory
`double mem[{STEM}_NMEM]` ({nmem} values) holds the Kalman estimate ({nx} states: {states}),
the previous command, the previous bogie acceleration, the pressure tare and a started
flag{plan}. One array per controller instance; do not modify it between steps.

## What the step computes
{what}
"""


def _describe(ctl) -> dict:
    from ._controllers._rti import RTI

    plant = ctl.plant
    rti = isinstance(ctl, RTI)
    if rti:
        what = (f"The Kalman update of the design model, then one Gauss-Newton SQP iteration "
                f"(casadi sqpmethod, qrqp) of the nonlinear MPC over {ctl.horizon} samples from "
                f"the previous plan shifted by one sample (the bogie acceleration predicted as "
                f"ai {ctl.ai_decay:g}^j), then the first command clipped to what the actuator "
                f"can deliver. A non-finite result holds the previous command and restarts the "
                f"plan from it (the Python controller takes the next command of its last plan).")
    else:
        what = (f"The Kalman update of the design model, then the linear MPC's condensed QP over "
                f"{ctl.horizon} samples (casadi qrqp; the bogie acceleration predicted as "
                f"ai {ctl.ai_decay:g}^j), then the first command clipped to what the actuator can "
                f"deliver. A non-finite result holds the previous command.")
    limits = plant.actuator.describe_limits()
    return dict(
        title=f"pneustudy {ctl.name.upper()} controller step ({plant.actuator} actuator)",
        output=plant.actuator.command_text, unit=plant.actuator.unit, limits=limits, what=what,
        plan=f" and the shifted plan ({2 * ctl.horizon + 1} values)" if rti else "",
    )


def export_controller(ctl, out_dir: str | os.PathLike, *, stem: str | None = None,
                      meta: dict | None = None) -> dict:
    """Write ``ctl``'s control step as C source, header and README into ``out_dir``.

    The files are written to a temporary folder first and moved into ``out_dir`` (created if
    missing) only when all of them exist, so a failure leaves no partial export.

    Parameters
    ----------
    ctl : LinearMPC or RTI
        The controller (designed for its plant).
    out_dir : path
        Output folder (created if missing; its parent must exist).
    stem : str, optional
        File and symbol prefix; default ``pneustudy_<name>``.
    meta : dict, optional
        ``set`` (the parameter set's name) for the README.

    Returns
    -------
    dict
        ``stem``, ``nmem``, ``Ts`` and the written paths (``c``, ``h``, ``casadi_c``,
        ``casadi_h``, ``readme``).
    """
    import casadi as ca

    from .. import __version__

    stem = stem or f"pneustudy_{ctl.name}"
    if not stem.isidentifier():
        raise ValueError(f"stem: {stem!r} is not a C identifier")
    fname = f"{stem}_casadi_step"
    step, nmem = step_function(ctl, ca, name=fname)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out: {str(out)!r} exists and is not a folder")
    plant = ctl.plant
    fields = dict(stem=stem, STEM=stem.upper(), guard=f"{stem.upper()}_H", name=ctl.name, nmem=nmem,
                  Ts=plant.Ts, fs=1.0 / plant.Ts, actuator=plant.actuator.name, mass=plant.mass_kg,
                  pressure=plant.pressure_bar, pset=(meta or {}).get("set", "?"), version=__version__,
                  casadi=ca.__version__, nx=ctl.model.nx, states=", ".join(ctl.model.names),
                  sz_arg=step.sz_arg(), sz_res=step.sz_res(), sz_iw=step.sz_iw(), sz_w=step.sz_w(),
                  fname=fname, iu_prev=ctl.model.nx, **_describe(ctl))
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"out_dir: folder {str(parent)!r} does not exist")
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=parent))
    try:
        cg = ca.CodeGenerator(f"{stem}_casadi.c", {"with_header": True, "casadi_real": "double",
                                                   "casadi_int": "long long int"})
        cg.add(step)
        cg.generate(str(tmp) + os.sep)
        (tmp / f"{stem}.h").write_text(_HEADER.format(**fields))
        (tmp / f"{stem}.c").write_text(_WRAPPER.format(**fields))
        (tmp / "README.md").write_text(_README.format(**fields))
        names = [f"{stem}.c", f"{stem}.h", f"{stem}_casadi.c", f"{stem}_casadi.h", "README.md"]
        for n in names:
            if not (tmp / n).is_file():
                raise RuntimeError(f"export: {n} was not generated")
        out.mkdir(exist_ok=True)
        for n in names:
            os.replace(tmp / n, out / n)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"stem": stem, "nmem": nmem, "Ts": plant.Ts, "c": out / f"{stem}.c", "h": out / f"{stem}.h",
            "casadi_c": out / f"{stem}_casadi.c", "casadi_h": out / f"{stem}_casadi.h",
            "readme": out / "README.md"}


def compile_shared(export: dict, lib: str | os.PathLike | None = None, *, cc: str | None = None,
                   opt: str = "-O1") -> Path:
    """Compile an export (:func:`export_controller`) into a shared library with the system compiler.

    Parameters
    ----------
    export : dict
        What :func:`export_controller` returned.
    lib : path, optional
        Library path; default ``lib<stem>.so`` beside the sources.
    cc : str, optional
        Compiler; default ``$CC`` or ``cc``.
    opt : str
        Optimisation flag.
    """
    cc = cc or os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise RuntimeError("compile: no C compiler found (set CC)")
    lib = Path(lib) if lib else Path(export["c"]).parent / f"lib{export['stem']}.so"
    cmd = [cc, opt, "-fPIC", "-shared", str(export["c"]), str(export["casadi_c"]), "-o", str(lib), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"compile: {' '.join(cmd)} failed: {r.stderr.strip()[:500]}")
    return lib


class CStep:
    """A compiled export called through ctypes: ``u = CStep(lib, stem, nmem)(y)``.

    Parameters
    ----------
    lib : path
        Shared library from :func:`compile_shared`.
    stem : str
        Symbol prefix.
    nmem : int
        Memory length.
    """

    def __init__(self, lib: str | os.PathLike, stem: str, nmem: int) -> None:
        self._lib = ctypes.CDLL(str(lib))
        dp = ctypes.POINTER(ctypes.c_double)
        self._init = getattr(self._lib, f"{stem}_init")
        self._init.argtypes = [dp]
        self._init.restype = None
        self._step = getattr(self._lib, f"{stem}_step")
        self._step.argtypes = [dp, dp, dp]
        self._step.restype = ctypes.c_int
        self.mem = (ctypes.c_double * nmem)()
        self._y = (ctypes.c_double * 4)()
        self._u = ctypes.c_double()
        self.reset()

    def reset(self) -> None:
        """Zero the memory (``<stem>_init``)."""
        self._init(self.mem)

    def __call__(self, y) -> float:
        for i in range(4):
            self._y[i] = float(y[i])
        flag = self._step(self._y, self.mem, ctypes.byref(self._u))
        if flag:
            raise RuntimeError(f"C step returned {flag}")
        return float(self._u.value)
