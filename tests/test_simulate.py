"""Time-domain simulator: accuracy (step halving, reference), consistency with the linear
model, stick-slip, energy, sweeps, closed-loop stepper, memory, bad input.

The fast kernel is compared with the plain full-memory reference on a representative
subset of the Simulation 3 grid (the reference is O(N^2) and slow); the full 125-run grid is
compared in ``benchmarks/bench_simulate.py``.
"""

import math
import multiprocessing
import tracemalloc
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from pneustudy import linear, params, simulate as S
from pneustudy.rig import RigError, RigModel, spring_force


@pytest.fixture(scope="module")
def p():
    return params.load("baseline")


@pytest.mark.parametrize("f", [3.0, 7.0, 10.0, 40.0, 100.0])
def test_halving_the_step_changes_T_below_half_a_percent(p, f):
    q = p.operating_point(mass_kg=10, pressure_bar=1.2)
    a = S.simulate(q, f, timeseries=False).summary
    h, nper, _ = S.time_grid(f)
    b = S.simulate(q, f, steps_per_period=2 * nper, timeseries=False).summary
    assert b["dt_s"] == pytest.approx(a["dt_s"] / 2)
    assert a["settled"] and b["settled"]
    assert abs(b["T_pct"] / a["T_pct"] - 1) < 0.005


def test_first_order_gl_is_worse_than_the_default_scheme(p):
    # why the default is the weighted shifted GL formula: plain GL moves T by > 1 % at 10 Hz
    q = p.operating_point(mass_kg=10, pressure_bar=1.2)
    ref = S.simulate(q, 10.0, steps_per_period=800, timeseries=False).summary["T_pct"]
    wsgd = S.simulate(q, 10.0, timeseries=False).summary["T_pct"]
    gl = S.simulate(q, 10.0, scheme="gl", timeseries=False).summary["T_pct"]
    assert abs(wsgd / ref - 1) < 0.002 < 0.01 < abs(gl / ref - 1)


SIM3_SUBSET = [(20, 10, 1.2), (20, 50, 2.0), (60, 30, 1.6), (100, 10, 2.0), (100, 50, 1.2), (40, 20, 1.4)]


def test_fast_matches_full_memory_reference_on_sim3_subset(p):
    for f, m, bar in SIM3_SUBSET:
        q = p.operating_point(mass_kg=m, pressure_bar=bar)
        fast = S.simulate(q, f, timeseries=False).summary
        ref = S.simulate(q, f, method="reference", timeseries=False).summary
        assert fast["duration_s"] == ref["duration_s"]
        assert abs(fast["T_pct"] / ref["T_pct"] - 1) < 1e-3, (f, m, bar)


def test_sweep_equals_simulate(p):
    df = S.sweep([20.0, 100.0], [10.0, 50.0], [1.2], params=p, progress=False)
    assert list(df.columns[:6]) == ["freq_hz", "mass_kg", "pressure_bar", "eps2", "model", "T_pct"]
    for col in S.SUMMARY_COLUMNS:
        assert col in df.columns
    for _, row in df.iterrows():
        q = p.operating_point(mass_kg=row.mass_kg, pressure_bar=row.pressure_bar)
        s = S.simulate(q, row.freq_hz, timeseries=False).summary
        assert row.T_pct == pytest.approx(s["T_pct"], rel=1e-12)


@pytest.mark.parametrize("f", [10.0, 20.0, 40.0, 70.0, 100.0])
def test_small_amplitude_frictionless_matches_linear_model(p, f):
    q = p.with_values({"rig.friction": 0.0, "excitation.amplitude": 0.2e-3})
    T_nl = S.simulate(q, f, timeseries=False).summary["T_pct"]
    T_lin = 100 * float(linear.transmissibility(q, [f])[0])
    assert abs(T_nl / T_lin - 1) < 0.02


def test_friction_effect_is_reported(p):
    from pneustudy.studies.friction import friction_effect

    fe = friction_effect([10.0, 40.0], 10.0, 1.2, params=p, progress=False)
    assert set(fe.columns) >= {"T_pct", "T_pct_frictionless", "dT_pct", "dT_rel_pct"}
    assert np.allclose(fe.dT_pct, fe.T_pct - fe.T_pct_frictionless)
    assert (fe.dT_pct.abs() > 0).all()  # friction does something measurable ...
    assert (fe.dT_rel_pct.abs() < 5).all()  # ... but f = 0.005 is a small effect


def test_stick_slip_platform_sticks_exactly(p):
    # friction limit 2 f m0 g = 1.96 N against a drive of the same order: periodic stick-slip
    q = p.with_values({"rig.friction": 0.01, "excitation.amplitude": 2e-4})
    r = S.simulate(q, 10.0, duration=2.0)
    ts = r.timeseries
    v = ts.v0.to_numpy()[-1000:]
    stuck = v == 0.0
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, stuck.astype(int), 0]) != 0))[::2]
    assert runs.max() >= 5  # exactly zero velocity for a stretch of >= 5 steps
    assert 0.05 < stuck.mean() < 0.95  # and it slides in between
    Fc = ts.F_friction.to_numpy()
    assert np.all(Fc * ts.v0.to_numpy() <= 0)  # friction never drives the platform
    assert np.all(np.abs(Fc) <= r.model.F_fric * (1 + 1e-9))


def test_friction_above_drive_sticks_for_good(p):
    q = p.with_values({"rig.friction": 0.5, "excitation.amplitude": 1e-4})
    r = S.simulate(q, 10.0, duration=1.0)
    assert np.all(r.timeseries.v0.to_numpy() == 0.0)
    assert np.allclose(r.timeseries.X0, 0.0)
    assert r.summary["T_pct"] == 0.0


def test_tanh_friction_close_to_coulomb(p):
    a = S.simulate(p, 40.0, timeseries=False).summary["T_pct"]
    b = S.simulate(p, 40.0, friction_model="tanh", v_smooth=1e-4, timeseries=False).summary["T_pct"]
    c = S.simulate(p, 40.0, friction_on="relative", timeseries=False).summary["T_pct"]
    assert abs(b / a - 1) < 0.01
    assert math.isfinite(c) and c != a


def test_fractional_dissipation_per_period_matches_theory(p):
    # steady state, friction off: the work of -n b D^a z over a period is
    # pi n b w^a sin(a pi/2) Z^2 (the loss of the fractional Kelvin-Voigt element, Eq 14-15)
    q = p.with_values({"rig.friction": 0.0, "excitation.amplitude": 1e-3})
    f = 40.0
    r = S.simulate(q, f, duration=2.0)
    ts, m = r.timeseries, r.model
    nper = int(round(1 / (f * r.summary["dt_s"])))
    last = ts.iloc[-4 * nper - 1:]
    z = last.z.to_numpy()
    F_visc = last.F_rubber.to_numpy() - spring_force(m, z)[1]
    W = -np.trapezoid(F_visc, z) / 4  # dissipated per period (J), > 0
    Z = math.sqrt(2) * np.sqrt(np.mean(z[1:] ** 2))
    w = 2 * math.pi * f
    theory = math.pi * m.n * m.b * w**m.alpha * math.sin(m.alpha * math.pi / 2) * Z**2
    assert W > 0
    assert W == pytest.approx(theory, rel=0.02)


def test_settle_start_reaches_static_equilibrium(p):
    from pneustudy import rig

    q = p.operating_point(mass_kg=12.0, pressure_bar=1.2).with_values({"rig.friction": 0.0})
    xi = np.zeros(3001)
    r = S.simulate(q, excitation=xi, excitation_dt=1e-3, start="settle")
    z_eq = rig.equilibrium(RigModel.from_params(q, start="settle"))["z_eq"]
    assert r.timeseries.z.iloc[0] == 0.0
    assert r.timeseries.z.iloc[-1] == pytest.approx(z_eq, rel=1e-3)
    assert r.summary["stroke_mm"] > 1e3 * abs(z_eq)  # it overshoots on the way


def test_sampled_excitation_matches_sine(p):
    f = 40.0
    a = S.simulate(p, f)
    h = a.summary["dt_s"]
    b = S.simulate(p, f, excitation=a.timeseries.Xi.to_numpy(), excitation_dt=h)
    assert b.summary["T_pct"] == pytest.approx(a.summary["T_pct"], rel=2e-3)


def test_stepper_reproduces_simulate(p):
    f = 50.0
    r = S.simulate(p, f, duration=0.4)
    ts = r.timeseries
    st = S.RigStepper(p, r.summary["dt_s"], horizon=len(ts))
    v = np.empty(len(ts))
    v[0] = st.v0
    xi, vi = ts.Xi.to_numpy(), ts.vi.to_numpy()
    for k in range(1, len(ts)):
        v[k] = st.step(xi[k], vi[k])[1]
    assert st.t == pytest.approx(ts.t.iloc[-1])
    # same method; only the exponential-sum nodes differ (horizon), 1e-3 in the tail weights
    assert np.max(np.abs(v - ts.v0.to_numpy())) < 1e-6 * np.max(np.abs(v))


def test_stepper_actuator_force_moves_platform(p):
    st = S.RigStepper(p.with_values({"rig.friction": 0.0}), 1e-3)
    for _ in range(2000):
        st.step(0.0, 0.0, 5.0)  # 5 N up for 2 s: static deflection ~ 5 N / k
    k = RigModel.from_params(p).stiffness
    assert st.z == pytest.approx(5.0 / k, rel=0.01)
    st.reset()
    assert st.t == 0.0 and st.z == 0.0


def test_end_stop_raises_with_time(p):
    with pytest.raises(RigError, match=r"end stop.*at t = "):
        S.simulate(p, 5.0, stroke=2e-3, timeseries=False)
    df = S.sweep([5.0, 40.0], [10.0], [1.2], params=p, stroke=2e-3, on_error="flag", progress=False)
    assert math.isnan(df.T_pct.iloc[0]) and "end stop" in df.error.iloc[0]


def test_process_pool_sweep_equals_serial(p):
    kw = dict(freq_hz=[20.0, 60.0, 100.0], mass_kg=[10.0, 30.0], pressure_bar=[1.2, 2.0],
              params=p, progress=False)
    serial = S.sweep(n_jobs=1, **kw)
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context(method)) as ex:
        pooled = S.sweep(executor=ex, chunk_size=3, **kw)
    threads = S.sweep(**kw)
    for other in (pooled, threads):
        assert list(other.columns) == list(serial.columns)
        num = serial.select_dtypes("number").columns
        # chunking changes only the summation order of the (vectorised) history sums
        assert np.allclose(other[num].to_numpy(), serial[num].to_numpy(), rtol=1e-12, atol=0)
        assert (other.drop(columns=num) == serial.drop(columns=num)).all().all()


def test_overrides_product_and_variants(p):
    df = S.sweep([40.0], [10.0], [1.2], overrides={"rubber.b": [10.0, 50.0]}, params=p, progress=False)
    assert list(df["rubber.b"]) == [10.0, 50.0] and df.T_pct.iloc[0] != df.T_pct.iloc[1]
    df2 = S.sweep([40.0], overrides=[{"rubber.b": 50.0}], params=p, progress=False)
    assert df2.T_pct.iloc[0] == pytest.approx(df.T_pct.iloc[1], rel=1e-12)


def test_linear_model_sweep(p):
    df = S.sweep([40.0, 100.0], [10.0], [1.2], params=p, model="linear", progress=False)
    assert list(df.model) == ["linear", "linear"]
    assert df.T_pct.to_numpy() == pytest.approx(100 * linear.transmissibility(p, [40.0, 100.0]))


def test_ten_seconds_at_100_hz_stays_under_200_MB(p):
    tracemalloc.start()
    r = S.simulate(p, 100.0, duration=10.0)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert len(r.timeseries) == 100_001
    assert peak < 200e6


def test_exponential_sum_weights_are_accurate():
    for a in (0.3, 0.9, 1.45, 1.9):
        r, d, tol = S.soe_tail(a, 32, 10**6)
        assert len(r) <= 40 and tol < 5e-3
    # the GL weights are those of the fractional module
    from pneustudy import fractional

    assert np.allclose(S.step_weights(1.45, 50, "gl"), fractional.gl_weights(1.45, 50), rtol=1e-14)
    # soe_tail checks its error on weights taken from log-gamma at the check points: the same
    # as the recurrence's
    j = np.unique(np.round(np.geomspace(33, 200_000, 400)).astype(np.int64))
    for a in (0.05, 0.5, 1.45, 1.95):
        for scheme in ("wsgd", "gl"):
            assert np.allclose(fractional._weights_at(a, j, scheme), S.step_weights(a, int(j[-1]) + 1, scheme)[j],
                               rtol=1e-8, atol=0)


@pytest.mark.parametrize("call, needle", [
    (lambda p: S.simulate(p, 40.0, duration=-1.0), "duration"),
    (lambda p: S.simulate(p, 40.0, dt=1.0 / 40 / 19), "dt"),
    (lambda p: S.simulate(p, 40.0, dt=-1e-4), "dt"),
    (lambda p: S.simulate(p, excitation=[0.0, np.nan, 0.0, 0.0], excitation_dt=1e-3), "excitation"),
    (lambda p: S.simulate(p, excitation=[0.0, 1e-3, 0.0, 0.0]), "excitation_dt"),
    (lambda p: S.simulate(p, 0.0), "freq_hz"),
    (lambda p: S.sweep([], [10.0], [1.2], params=p, progress=False), "freq_hz"),
    (lambda p: S.sweep([40.0], [], [1.2], params=p, progress=False), "mass_kg"),
    (lambda p: S.sweep([40.0], overrides={"rubber.b": []}, params=p, progress=False), "overrides"),
    (lambda p: S.sweep([40.0], params=p, dt=0.1, progress=False), "dt"),
    (lambda p: S.sweep([40.0], params=p, bogus=1, progress=False), "bogus"),
    (lambda p: S.RigStepper(p, -1e-3), "dt"),
])
def test_bad_input_raises_value_error_naming_the_argument(p, call, needle):
    with pytest.raises(ValueError, match=needle):
        call(p)


# ---------------------------------------------------------------------------- compliant mount

@pytest.fixture(scope="module")
def pa():
    """The first-pass set: payload on a compliant mount on a 2.2 kg platform."""
    q = params.load("two_mass_phys")
    assert q.rig.has_mount
    return q


@pytest.mark.parametrize("f, m", [(3.0, 10), (7.0, 10), (10.0, 10), (40.0, 10), (100.0, 10), (40.0, 50), (100.0, 50)])
def test_mount_halving_the_step_changes_T_below_half_a_percent(pa, f, m):
    q = pa.operating_point(mass_kg=m, pressure_bar=1.2)
    a = S.simulate(q, f, timeseries=False).summary
    _, nper, _ = S.time_grid(f)
    b = S.simulate(q, f, steps_per_period=2 * nper, timeseries=False).summary
    assert a["settled"] and b["settled"]
    assert abs(b["T_pct"] / a["T_pct"] - 1) < 0.005
    assert abs(b["v_payload_peak_mps"] / a["v_payload_peak_mps"] - 1) < 0.005


MOUNT_SUBSET = [(3, 10, 1.2), (7, 10, 1.2), (40, 10, 2.0), (40, 50, 1.2), (100, 50, 2.0), (20, 30, 1.6)]


def test_mount_fast_matches_full_memory_reference(pa):
    for f, m, bar in MOUNT_SUBSET:
        q = pa.operating_point(mass_kg=m, pressure_bar=bar)
        dur = 2.0 if f < 10 else 0.5
        fast = S.simulate(q, f, duration=dur)
        ref = S.simulate(q, f, duration=dur, method="reference")
        assert abs(fast.summary["T_pct"] / ref.summary["T_pct"] - 1) < 1e-3, (f, m, bar)
        assert abs(fast.summary["v_payload_peak_mps"] / ref.summary["v_payload_peak_mps"] - 1) < 1e-3
        scale = np.max(np.abs(ref.timeseries["vp"]))
        assert np.max(np.abs(fast.timeseries["vp"] - ref.timeseries["vp"])) < 1e-3 * scale


@pytest.mark.parametrize("f", [10.0, 20.0, 40.0, 70.0, 100.0])
@pytest.mark.parametrize("m", [10.0, 50.0])
def test_mount_small_amplitude_frictionless_matches_linear_model(pa, f, m):
    q = pa.operating_point(mass_kg=m, pressure_bar=1.2).with_values(
        {"rig.friction": 0.0, "excitation.amplitude": 0.2e-3})
    s = S.simulate(q, f, timeseries=False).summary
    T_lin = 100 * float(linear.transmissibility(q, [f])[0])
    assert abs(s["T_pct"] / T_lin - 1) < 0.02
    # the payload's forced motion above its mount mode is small beside the ringing of the
    # (10 % damped) mount mode, which the RMS-based window does not wait out: its peak is
    # compared over the last 10 periods of a 3 s run
    ts = S.simulate(q, f, duration=3.0).timeseries
    vp = ts["vp"].to_numpy()[ts["t"].to_numpy() > 3.0 - 10 / f]
    vp_lin = float(linear.transmissibility(q, [f], "payload")[0]) * 2 * math.pi * f * 0.2e-3
    assert abs(np.max(np.abs(vp)) / vp_lin - 1) < 0.02


def test_mount_payload_decouples_above_its_resonance(pa):
    # 50 kg on 172 kN/m: mount mode near 9 Hz; at 100 Hz the payload barely moves
    q = pa.operating_point(mass_kg=50, pressure_bar=1.2)
    s = S.simulate(q, 100.0, timeseries=False).summary
    assert s["v_payload_peak_mps"] < 0.2 * s["v_platform_peak_mps"]
    r = S.simulate(pa.with_values({"rig.mount_stiffness": 0.0}), 100.0, timeseries=False).summary
    assert r["v_payload_peak_mps"] == r["v_platform_peak_mps"]


def test_mount_rests_on_its_static_sag(pa):
    q = pa.operating_point(mass_kg=50, pressure_bar=2.0).with_values({"excitation.amplitude": 1e-9})
    r = S.simulate(q, 20.0, duration=0.2)
    m = r.model
    assert m.has_mount and m.q_static == pytest.approx(-50 * 9.81 / q.rig.mount_stiffness, rel=1e-3)
    assert np.allclose(r.timeseries["q"], m.q_static, atol=1e-9)
    assert np.max(np.abs(r.timeseries["vp"])) < 1e-6


def test_mount_sweep_equals_simulate(pa):
    df = S.sweep([7.0, 100.0], [10.0, 50.0], [1.2], params=pa, progress=False)
    for _, row in df.iterrows():
        q = pa.operating_point(mass_kg=row.mass_kg, pressure_bar=row.pressure_bar)
        s = S.simulate(q, row.freq_hz, timeseries=False).summary
        assert row.T_pct == pytest.approx(s["T_pct"], rel=1e-12)
        assert row.v_payload_peak_mps == pytest.approx(s["v_payload_peak_mps"], rel=1e-12)
    lin = S.sweep([7.0, 100.0], [10.0, 50.0], [1.2], params=pa, model="linear", progress=False)
    assert lin["v_payload_peak_mps"].notna().all()


def test_mount_stepper_reproduces_simulate(pa):
    q = pa.operating_point(mass_kg=50, pressure_bar=2.0)
    r = S.simulate(q, 40.0, duration=0.4)
    ts = r.timeseries
    st = S.RigStepper(q, r.summary["dt_s"], horizon=len(ts))
    assert st.state_fields[-2:] == ("q", "vp")
    v, vp = np.empty(len(ts)), np.empty(len(ts))
    v[0], vp[0] = st.v0, st.vp
    xi, vi = ts.Xi.to_numpy(), ts.vi.to_numpy()
    for k in range(1, len(ts)):
        out = st.step(xi[k], vi[k])
        v[k], vp[k] = out[1], out[8]
    assert np.max(np.abs(v - ts.v0.to_numpy())) < 1e-6 * np.max(np.abs(v))
    assert np.max(np.abs(vp - ts.vp.to_numpy())) < 1e-6 * np.max(np.abs(vp))
    st.reset()
    assert st.state["q"] == pytest.approx(r.model.q_static)


def test_mount_on_a_massless_platform_is_refused(pa):
    with pytest.raises(ValueError, match="^rig.platform_mass"):
        S.simulate(pa.with_values({"rig.platform_mass": 0.0}), 40.0)


# ------------------------------------------------------------------- solver and continuation

@pytest.mark.parametrize("case", ["rigid", "stick-slip", "relative", "mount", "3 Hz"])
def test_one_correction_step_is_as_exact_as_the_iteration(p, pa, case):
    # with the whole history exact (memory > steps) the fast kernel and the reference differ
    # only in the implicit solve: one Newton correction at the extrapolated velocity (with
    # its curvature bound) against the safeguarded iteration
    q, f, kw = {
        "rigid": (p.operating_point(mass_kg=10, pressure_bar=1.2), 40.0, {}),
        "stick-slip": (p.with_values({"rig.friction": 0.01, "excitation.amplitude": 2e-4}), 10.0, {}),
        "relative": (p, 40.0, {"friction_on": "relative"}),
        "mount": (pa.operating_point(mass_kg=50, pressure_bar=2.0), 40.0, {}),
        "3 Hz": (p.operating_point(mass_kg=30, pressure_bar=1.6), 3.0, {}),
    }[case]
    a = S.simulate(q, f, duration=0.3, memory=4000, **kw)
    b = S.simulate(q, f, duration=0.3, method="reference", **kw)
    v, w = a.timeseries.v0.to_numpy(), b.timeseries.v0.to_numpy()
    assert np.max(np.abs(v - w)) < 1e-8 * np.max(np.abs(w))
    assert np.max(np.abs(a.timeseries.F_friction - b.timeseries.F_friction)) < 1e-6 * a.model.F_fric + 1e-12
    assert a.summary["T_pct"] == pytest.approx(b.summary["T_pct"], rel=1e-8)


def test_continued_run_equals_the_longer_run(p):
    # an unsettled run is continued, not restarted: same T as a fresh run of the final length
    q = p.operating_point(mass_kg=50, pressure_bar=2.0)
    s = S.simulate(q, 20.0, timeseries=False).summary
    assert s["duration_s"] > 1.0  # this run needs the extension
    longer = S.simulate(q, 20.0, duration=s["duration_s"], timeseries=False).summary
    # only the exponential-sum fit differs (made for the longest possible run, 8x, against
    # this length): both are within their 1e-3 weight tolerance of the exact history
    assert s["T_pct"] == pytest.approx(longer["T_pct"], rel=5e-5)
    r = S.simulate(q, 20.0)
    assert len(r.timeseries) == round(s["duration_s"] / s["dt_s"]) + 1
    assert r.summary["T_pct"] == s["T_pct"]
    assert np.all(np.isfinite(r.timeseries.to_numpy()))
    df = S.sweep([20.0], [50.0], [2.0], params=p, progress=False)
    assert df.T_pct.iloc[0] == pytest.approx(s["T_pct"], rel=1e-12)
    assert df.duration_s.iloc[0] == s["duration_s"]


def test_mode_decay_rate_of_a_viscous_rig_is_c_over_2m():
    """alpha = 1 makes the rubber a dashpot n b: the mode decays as c / (2 m) exactly."""
    from pneustudy import protocol

    p = params.load("baseline").with_values({"rubber.alpha": 1.0}).operating_point(mass_kg=30, pressure_bar=1.2)
    rates = protocol.mode_decay_rates(p)
    c = p.rubber.b * p.rig.n_springs
    assert rates.size == 1
    assert abs(rates[0] / (c / (2 * p.rig.moving_mass)) - 1) < 1e-9


def test_lightly_damped_rig_runs_until_its_mode_has_decayed():
    """alpha = 0.5, b x 0.2, no friction: the rig rings for ~2 minutes; the automatic duration
    covers it (the runs with 8 s were 12-23 % off the linear response)."""
    from pneustudy import linear

    b0 = params.load("baseline")
    p = b0.with_values({"rig.friction": 0.0, "excitation.amplitude": 1e-4, "excitation.peak_velocity": 0.0,
                        "rubber.b": 0.2 * b0.rubber.b, "rubber.alpha": 0.5}).operating_point(mass_kg=10, pressure_bar=1.2)
    for f in (10.0, 40.0):
        s = S.simulate(p, f, timeseries=False).summary
        Tl = 100.0 * float(linear.transmissibility(p, [f])[0])
        assert s["settled"]
        assert s["duration_s"] > 60.0
        assert abs(s["T_pct"] / Tl - 1) < 0.005, (f, s["T_pct"], Tl)
    df = S.sweep([40.0], [10.0], [1.2], params=p, progress=False)  # the batch path too
    assert abs(df["T_pct"].iloc[0] / (100.0 * float(linear.transmissibility(p, [40.0])[0])) - 1) < 0.005
