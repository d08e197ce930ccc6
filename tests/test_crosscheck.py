"""One rig model, many consumers: each consumer is compared with the others here.

* The active plant (``pneustudy.active``) under the passive controller equals the nonlinear
  simulator (``pneustudy.simulate``) within 1 % or 0.1 point of T over payload x pressure x
  frequency, for every parameter set in ``data/params``, and raises the same guard
  (:class:`~pneustudy.rig.RigError`: end stop, volume, non-finite state) where it does.
* The force laws of :mod:`pneustudy.laws` give the same numbers called from numpy, compiled
  by numba (as the kernels call them) and as casadi expressions.
* The packed layouts the kernels hold equal the ones generated from the dataclass fields.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pneustudy import _kernel, _packing, active, laws, linear, params, rig, simulate
from pneustudy.active import _kernel as active_kernel

GRID = list(itertools.product([10.0, 30.0, 50.0], [1.2, 2.0], [3.0, 10.0, 40.0, 100.0]))


def _simulate(p, f):
    try:
        return simulate.simulate(p, f, timeseries=False).summary, None
    except rig.RigError as exc:
        return None, exc


def _active(name, p, m, pb, f):
    plant = active.force_plant(m, pb, params=name)
    # the closed loop's automatic timing is the simulator's rule (pneustudy._grid): it settles
    # until the rig's slowest linear mode has decayed, then tests the steady window
    try:
        res = active.closed_loop(plant, active.Passive(plant), active.Sine(f, p.excitation.amplitude_at(f)),
                                 noise=False)
    except rig.RigError as exc:
        return None, exc
    return res.attrs["summary"], None


#: Known misses, stated in the closing note and reported to the rig's owner (not a tolerance: every
#: other point of the set is still checked; the test xfails only if one of these points misses).
KNOWN_MISSES = {
    ("flanking", 10.0, 2.0, 10.0): "flanking set (floor_nr_1s): 10 kg / 2.0 bar driven at 10 Hz, twice its ~5 Hz "
                                  "mode, grows a subharmonic at 5 Hz (parametric resonance of the nonlinear "
                                  "spring) from rounding-level seeds: no steady T exists and two bit-different "
                                  "integrators disagree (simulator 47.06 % vs active 161.5 %; the simulator "
                                  "reports settled=False)",
}


# the lightly damped flanking set settles for 57-205 s of simulated time per point (seven e-folds
# of its slowest mode, the simulator's rule): 331 s for this set measured on the shared machine
@pytest.mark.timeout(1200)
@pytest.mark.parametrize("name", params.available())
def test_active_plant_under_passive_control_equals_the_simulator(name):
    base = params.load(name)
    worst, known = [], []
    for m, pb, f in GRID:
        p = base.operating_point(mass_kg=m, pressure_bar=pb)
        s, s_err = _simulate(p, f)
        a, a_err = _active(name, p, m, pb, f)
        assert (s_err is None) == (a_err is None), (name, m, pb, f, s_err, a_err)
        if s_err is not None:
            assert str(s_err).split(" at t =")[0] == str(a_err).split(" at t =")[0], (s_err, a_err)
            continue
        Ts, Ta = s["T_pct"], a["T_pct"]
        rel, pts = abs(Ta / Ts - 1.0), abs(Ta - Ts)
        if (name, m, pb, f) in KNOWN_MISSES and not (rel <= 0.01 or pts <= 0.1):
            known.append(f"{KNOWN_MISSES[(name, m, pb, f)]}; now {Ts:.4g} % vs {Ta:.4g} %")
            continue
        worst.append((min(rel / 0.01, pts / 0.1), rel, pts, m, pb, f))
        assert rel <= 0.01 or pts <= 0.1, (name, m, pb, f, Ts, Ta)
    assert worst  # at least some points ran
    print(name, "worst (fraction of the limit, rel, points, kg, bar, Hz):", max(worst), "largest rel:",
          max(worst, key=lambda w: w[1]))
    if known:
        pytest.xfail("; ".join(known))


def test_same_end_stop_guard_as_the_simulator():
    """The issue's case: baseline, 50 kg, 2.0 bar, 3 Hz, 5 mm: the rig hits its lower stop."""
    p = params.load("baseline").operating_point(mass_kg=50, pressure_bar=2.0)
    with pytest.raises(rig.RigError) as sim_err:
        simulate.simulate(p, 3.0, timeseries=False)
    plant = active.force_plant(50, 2.0, params="baseline")
    with pytest.raises(rig.RigError) as act_err:
        active.closed_loop(plant, active.Passive(plant), 3.0, noise=False)
    assert "end stop" in str(sim_err.value) and "end stop" in str(act_err.value)


# --------------------------------------------------------------------------------------------
# the force laws: numpy, numba, casadi
# --------------------------------------------------------------------------------------------

def _law_cases():
    rng = np.random.default_rng(0)
    H = rng.uniform(0.0, 0.12, 50)
    return [
        ("polytropic_pressure", lambda f, x: f(1.5e5, 1e-3, 1e-3 * (0.5 + x / 0.12), 1.3), H),
        ("gas_force_dz", lambda f, x: f(1.5e5 + 1e6 * x, 1e-3, 1.3, 4e-3, 5e-3), H),
        ("rubber_elastic_force", lambda f, x: f(x, 2e4, 2.5e-4, 0.05), H),
        ("rubber_elastic_dz", lambda f, x: f(x, 2e4, 2.5e-4, 0.05), H),
        ("rubber_curvature_bound", lambda f, x: f(x, 2e4, 2.5e-4, 0.05), H),
        ("friction_smooth", lambda f, x: f(12.0, x - 0.06, 1e-3), H),
        ("friction_smooth_dv", lambda f, x: f(12.0, (x - 0.06) / 30.0, 1e-3), H),
        ("rubber_constant", lambda f, x: f(2e6, 2e-3, 0.3 + 4 * x, 0.04), H),
        ("iso6358_psi", lambda f, x: f(x / 0.12, 0.3), H),
        ("delivered_flow", lambda f, x: f(3e-3 * (x / 0.06 - 1), 1e5 + 1e7 * x, 7e5, 1.01325e5, 2.8e-8, 1.185, 0.3), H),
    ]


@pytest.mark.parametrize("law, call, xs", _law_cases(), ids=[c[0] for c in _law_cases()])
def test_force_laws_equal_in_numpy_numba_and_casadi(law, call, xs):
    import casadi as ca
    from numba import njit

    f = getattr(laws, law)
    ref = np.array([float(call(f, float(x))) for x in xs])
    vec = np.asarray(call(f, xs), dtype=float)
    assert np.allclose(vec, ref, rtol=1e-14, atol=0)
    compiled = njit(f)  # importing pneustudy._kernel made every law callable from compiled code
    jit = np.array([call(compiled, float(x)) for x in xs])
    assert np.allclose(jit, ref, rtol=1e-12, atol=1e-300)
    xsym = ca.SX.sym("x")
    F = ca.Function("F", [xsym], [call(f, xsym)])
    cas = np.array([float(F(float(x))) for x in xs])
    assert np.allclose(cas, ref, rtol=1e-12, atol=1e-300)


def test_friction_smooth_dv_is_the_derivative():
    v = np.linspace(-5e-3, 5e-3, 41)
    e = 1e-9
    fd = (laws.friction_smooth(12.0, v + e, 1e-3) - laws.friction_smooth(12.0, v - e, 1e-3)) / (2 * e)
    np.testing.assert_allclose(laws.friction_smooth_dv(12.0, v, 1e-3), fd, rtol=1e-5, atol=1e-6)


def test_rig_forces_and_the_spring_use_the_laws():
    p = params.load("flanking").operating_point(mass_kg=30, pressure_bar=1.6)
    model = rig.RigModel.from_params(p)
    from pneustudy import spring

    H = np.linspace(0.3 * model.L2, 1.5 * model.L2, 7)
    Fg, Fr, P = rig.spring_force(model, H - model.L2)
    assert np.allclose(Fr, model.n * spring.rubber_elastic_force(p.geometry, p.rubber, H), rtol=1e-13)
    assert np.allclose(P, spring.gas_pressure(p.geometry, p.gas, H), rtol=1e-13)
    assert model.C_rub == laws.rubber_constant(p.rubber.E, p.rubber.thickness, p.geometry.eps2, p.geometry.dm)


# --------------------------------------------------------------------------------------------
# packing
# --------------------------------------------------------------------------------------------

def test_kernel_layouts_are_the_generated_ones():
    assert _kernel.LAYOUT == _packing.RIG_LAYOUT == _packing.rig_layout(), (
        "paste pneustudy._packing.rig_layout() into pneustudy._kernel.LAYOUT")
    assert active_kernel.ACT_LAYOUT == _packing.ACT_LAYOUT == _packing.actuator_layout(), (
        "paste pneustudy._packing.actuator_layout() into pneustudy.active._kernel.ACT_LAYOUT")
    assert _kernel.N_PRM == len(_packing.pack_rig(rig.RigModel.from_params(params.load("baseline"))))


def test_packed_values_are_the_fields_by_name():
    model = rig.RigModel.from_params(params.load("flanking"))
    prm = _packing.pack_rig(model)
    assert prm[_kernel.I_M] == model.m_plat and prm[_kernel.I_NB] == model.n * model.b
    assert prm[_kernel.I_KC] == model.k_mount and prm[_kernel.I_H0] == model.h0
    act = _packing.pack_actuator(rig.Valve(p_supply=6e5))
    assert act[active_kernel.A_KIND] == 2.0 and act[active_kernel.A_PS] == 6e5


# --------------------------------------------------------------------------------------------
# the linearisations: pneustudy.linear and the active design models
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", params.available())
@pytest.mark.parametrize("actuator", ["force", "valve"])
def test_design_model_equals_linear_ss_model(name, actuator):
    """The active design model (passive: no command) and linear.ss_model are one linearisation:
    at the same Oustaloup order and band their T(jw) agree to 1e-9 (measured ~1e-12); the
    exact fractional response is linear.transmissibility, which both approximate."""
    for m, pb in [(10.0, 1.2), (50.0, 2.0)]:
        pl = active.make_plant(actuator, m, pb, params=name)
        order, band = 3, (1.0, 6.0e3)
        dm = active.design_model(pl, order=order, band=band, delay=0, leak_hz=1e-9)
        Ac, _, Gc = dm.cont
        iv, ivi = dm.names.index("v0"), dm.names.index("vi")
        G = linear.ss_model(pl.params, order=order, w_low=band[0], w_high=band[1])
        for f in (1.0, 3.0, 7.0, 10.0, 40.0, 100.0, 300.0):
            s = 1j * 2 * math.pi * f
            x = np.linalg.solve(s * np.eye(Ac.shape[0]) - Ac, Gc)
            T_dm = abs(x[iv] / x[ivi])
            T_lin = abs(complex(G(s)))
            assert T_dm == pytest.approx(T_lin, rel=1e-9), (name, actuator, m, pb, f)


# --------------------------------------------------------------------------------------------
# the casadi rig step (pneustudy.casadi_rig, NMPC/RTI model="rig") == the compiled step
# --------------------------------------------------------------------------------------------

#: state groups compared against the largest magnitude of their group over the run
_GROUPS = {"X": "m", "q": "m", "W": "m", "v": "m/s", "vp": "m/s", "Fn": "N", "Fm": "N", "P": "Pa",
           "Pref": "Pa", "ua": "N", "md": "kg/s", "Y": "m"}


def _group(name):
    return _GROUPS.get(name) or _GROUPS[name.rstrip("0123456789")]


def _casadi_vs_kernel(name, actuator, mass, pres, freq, amp, cmd_amp, nsamples):
    from pneustudy import casadi_rig
    from pneustudy._packing import pack_actuator

    plant = active.make_plant(actuator, mass_kg=mass, pressure_bar=pres, params=name)
    nsub, dt = plant.substeps, plant.dt_sub
    stepper = simulate.RigStepper(plant.params, dt, horizon=nsamples * nsub + 10)
    arr = stepper.kernel_arrays()
    act = pack_actuator(plant.actuator_model())
    xa = np.array([0.0, 0.0, plant.P_eq])
    F = casadi_rig.step_function(arr["prm"], act, arr["w"], arr["r"], arr["d"], dt, nsub)
    names = casadi_rig.state_names(arr["prm"], act, arr["w"].size - 1, arr["r"].size)
    t = np.arange(nsamples * nsub + 1) * dt
    w = 2 * math.pi * freq
    xi_s, vi_s = amp * np.sin(w * t), amp * w * np.cos(w * t)
    meas = np.zeros(2)
    x = casadi_rig.state_from_kernel(names, arr["st"], arr["zz"], arr["y"], arr["out"], xa)
    diff = np.zeros(len(names))
    scale = {}
    stick = slip = 0
    for k in range(nsamples):
        c = cmd_amp * math.sin(0.05 * k)
        s = slice(k * nsub + 1, (k + 1) * nsub + 1)
        xn, y = F(x, c, xi_s[s], vi_s[s])
        xn, y = np.asarray(xn).ravel(), np.asarray(y).ravel()
        code, _ = active_kernel.advance(arr["prm"], act, arr["st"], arr["zz"], arr["y"], arr["w"], arr["r"],
                                        arr["d"], arr["Bh"], dt, xa, c, xi_s, vi_s, k * nsub, nsub, arr["out"],
                                        meas)
        assert code == 0
        xk = casadi_rig.state_from_kernel(names, arr["st"], arr["zz"], arr["y"], arr["out"], xa)
        diff = np.maximum(diff, np.abs(xn - xk))
        for nm, v in zip(names, xk):
            scale[_group(nm)] = max(scale.get(_group(nm), 0.0), abs(v))
        np.testing.assert_allclose(y[:7], arr["out"][:7], rtol=1e-9, atol=1e-9 * np.abs(arr["out"][:7]).max())
        if arr["out"][1] == 0.0:
            stick += 1
        else:
            slip += 1
        x = xn  # the casadi model runs on its own state: differences would accumulate
    rel = np.array([dv / (scale[_group(nm)] or 1.0) for nm, dv in zip(names, diff)])
    return rel, names, stick, slip


@pytest.mark.parametrize("name", params.available())
@pytest.mark.parametrize("actuator", ["force", "valve"])
def test_casadi_rig_step_equals_the_compiled_step(name, actuator):
    """The casadi expression of the step (model of NMPC/RTI ``model="rig"``) and the compiled
    step, run side by side from the same state with the same commands and bogie motion, agree
    to 1e-9 of each quantity's range, step for step, through stick and slip phases."""
    lim = 20.0 if actuator == "force" else 1e-4
    total_stick = total_slip = 0
    for mass, pres, freq, amp, cmd in [(30.0, 1.2, 3.0, 2e-5, lim), (50.0, 2.0, 10.0, 1e-3, 10 * lim)]:
        rel, names, stick, slip = _casadi_vs_kernel(name, actuator, mass, pres, freq, amp, cmd, 300)
        i = int(np.argmax(rel))
        assert rel[i] <= 1e-9, (name, actuator, mass, pres, freq, names[i], rel[i])
        total_stick += stick
        total_slip += slip
    assert total_slip > 0
    if rig.RigModel.from_params(params.load(name)).F_fric > 0:  # a set with friction: both phases were run
        assert total_stick > 0, total_stick


def test_casadi_rig_step_refuses_tanh_friction():
    from pneustudy import casadi_rig

    model = rig.RigModel.from_params(params.load("baseline"), friction_model="tanh")
    with pytest.raises(ValueError, match="tanh"):
        casadi_rig.step_function(_packing.pack_rig(model), _packing.pack_actuator(None), np.array([1.0, -0.5]),
                                 np.zeros(0), np.zeros(0), 1e-4, 1)
