"""Linearised rig: exact fractional transmissibility and rational python-control models."""

import math

import control
import numpy as np
import pytest

from pneustudy import linear, params, spring

BASE = params.load("baseline")


def point(mass=10.0, bar=1.2, **values):
    p = BASE.operating_point(mass_kg=mass, pressure_bar=bar)
    return p.with_values(values) if values else p


def _mkba(p):
    return p.rig.moving_mass, spring.static_stiffness(p), p.rubber.b * p.rig.n_springs, p.rubber.alpha


# ---------------------------------------------------------------------------- closed forms

@pytest.mark.parametrize("mass, bar", [(10, 1.2), (50, 2.0), (30, 1.6)])
def test_undamped_limit_equals_sdof(mass, bar):
    p = point(mass, bar, **{"rubber.b": 0.0})
    fn = linear.natural_frequency_hz(p)
    f = np.concatenate([np.geomspace(0.05, 0.97 * fn, 50), np.geomspace(1.03 * fn, 500, 50)])
    expected = 1.0 / np.abs(1.0 - (f / fn) ** 2)
    assert linear.transmissibility(p, f) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("mass, bar, b", [(10, 1.2, 50.0), (50, 2.0, 50.0), (10, 1.2, 400.0)])
def test_alpha_one_equals_viscous_closed_form(mass, bar, b):
    p = point(mass, bar, **{"rubber.alpha": 1.0, "rubber.b": b})
    m, k, c, _ = _mkba(p)
    zeta = c / (2 * math.sqrt(k * m))
    f = np.geomspace(0.1, 500, 200)
    r = f / linear.natural_frequency_hz(p)
    expected = np.sqrt((1 + (2 * zeta * r) ** 2) / ((1 - r**2) ** 2 + (2 * zeta * r) ** 2))
    assert linear.transmissibility(p, f) == pytest.approx(expected, rel=1e-12)


def test_two_springs_double_the_damping_coefficient():
    p = point(**{"rig.n_springs": 2})
    m, k, _, a = _mkba(p)
    w = 2 * math.pi * np.array([3.0, 40.0])
    K = k + 2 * p.rubber.b * (1j * w) ** a
    assert linear.k_eff(p, w) == pytest.approx(K, rel=1e-14)
    assert linear.transmissibility_complex(p, w / (2 * math.pi)) == pytest.approx(K / (K - m * w**2), rel=1e-12)


def test_natural_frequency_matches_spring():
    p = point()
    m, k, _, _ = _mkba(p)
    assert linear.natural_frequency_hz(p) == pytest.approx(math.sqrt(k / m) / (2 * math.pi), rel=1e-14)
    assert linear.natural_frequency_hz(p) == spring.natural_frequency(p)


def test_low_frequency_limit_is_one():
    p = point()
    assert linear.transmissibility(p, 0.0)[0] == 1.0
    T = linear.transmissibility(p, [1e-4, 1e-3])
    assert T == pytest.approx(1.0, abs=1e-5)
    assert abs(T[0] - 1) < abs(T[1] - 1)


def test_frd_holds_the_exact_response():
    p = point()
    f = np.array([1.0, 10.0, 100.0])
    d = linear.frd(p, f)
    assert isinstance(d, control.FrequencyResponseData)
    assert d.omega == pytest.approx(2 * math.pi * f)
    assert np.asarray(d.frdata).ravel() == pytest.approx(linear.transmissibility_complex(p, f), rel=1e-14)


# ---------------------------------------------------------------------------- paper's numbers

def test_baseline_acceptance_numbers():
    p = point(10, 1.2)
    T40, T100 = linear.transmissibility(p, [40.0, 100.0])
    fc = linear.crossing_frequency_hz(p)
    assert 0.15 <= T40 <= 0.30, T40          # measured 0.196
    assert 0.08 <= T100 <= 0.16, T100        # measured 0.130
    assert 5.0 <= fc <= 8.0, fc              # measured 6.48 Hz


def test_crossing_frequency_is_where_T_equals_one():
    p = point(10, 1.2)
    fc = linear.crossing_frequency_hz(p)
    assert linear.transmissibility(p, fc)[0] == pytest.approx(1.0, abs=1e-10)
    below, above = linear.transmissibility(p, [0.99 * fc, 1.01 * fc])
    assert below > 1.0 > above
    undamped = point(10, 1.2, **{"rubber.b": 0.0})
    assert linear.crossing_frequency_hz(undamped) == pytest.approx(
        math.sqrt(2) * linear.natural_frequency_hz(undamped), rel=1e-10)


# ---------------------------------------------------------------------------- rational models

def _response(sys, f):
    return np.asarray(sys.frequency_response(2 * math.pi * f).complex).ravel()


F_BAND = np.geomspace(0.5, 200.0, 500)
CASES = [(10, 1.2, 0.5), (10, 1.2, 1.45), (50, 2.0, 0.5), (50, 2.0, 1.45)]


@pytest.mark.parametrize("mass, bar, alpha", CASES)
@pytest.mark.parametrize("kind", ["tf", "ss"])
def test_rational_matches_exact_within_1_percent(mass, bar, alpha, kind):
    p = point(mass, bar, **{"rubber.alpha": alpha})
    sys = linear.tf_model(p) if kind == "tf" else linear.ss_model(p)
    exact = linear.transmissibility(p, F_BAND)
    assert np.max(np.abs(np.abs(_response(sys, F_BAND)) / exact - 1)) < 0.01


@pytest.mark.parametrize("alpha", [0.5, 1.45])
def test_matsuda_model_matches_exact_within_1_percent(alpha):
    p = point(**{"rubber.alpha": alpha})
    sys = linear.tf_model(p, approx="matsuda", order=12)
    exact = linear.transmissibility(p, F_BAND)
    assert np.max(np.abs(np.abs(_response(sys, F_BAND)) / exact - 1)) < 0.01


def test_rational_model_can_miss_with_a_poor_band():
    # the 1 % check is sensitive: a band ending at 200 Hz misses it
    p = point()
    sys = linear.tf_model(p, w_low=2 * math.pi * 0.5, w_high=2 * math.pi * 200.0)
    exact = linear.transmissibility(p, F_BAND)
    assert np.max(np.abs(np.abs(_response(sys, F_BAND)) / exact - 1)) > 0.01


@pytest.mark.parametrize("mass, bar, alpha", CASES + [(10, 1.2, 1.0)])
def test_rational_poles_in_open_left_half_plane(mass, bar, alpha):
    p = point(mass, bar, **{"rubber.alpha": alpha})
    tf_poles = linear.tf_model(p).poles()
    ss_poles = linear.ss_model(p).poles()
    assert np.all(tf_poles.real < 0) and np.all(ss_poles.real < 0)
    assert np.sort_complex(tf_poles) == pytest.approx(np.sort_complex(ss_poles), rel=1e-6)


def test_state_space_is_minimal_and_balancing_is_exact():
    p = point()
    sys = linear.ss_model(p)
    assert sys.nstates == 2 + 11
    assert sys.state_labels[:3] == ["z", "v", "xi0"]
    assert control.minreal(sys, verbose=False).nstates == sys.nstates
    bal = linear.ss_model(p, balance=True)
    assert np.linalg.cond(bal.A) < np.linalg.cond(sys.A) / 10
    f = np.geomspace(0.5, 200, 50)
    assert _response(bal, f) == pytest.approx(_response(sys, f), rel=1e-10)


def test_plant_model_channels():
    p = point()
    m, _, _, _ = _mkba(p)
    plant = linear.plant_model(p)
    assert plant.input_labels == ["v_b", "F"] and plant.output_labels == ["v", "acc", "z"]
    f = np.array([2.0, 6.0, 40.0])
    s = 2j * math.pi * f
    H = plant.frequency_response(2 * math.pi * f).complex  # (outputs, inputs, freq)
    T = linear.transmissibility_complex(p, f)
    assert H[0, 0] == pytest.approx(T, rel=0.01)
    assert H[1, 0] == pytest.approx(s * H[0, 0], rel=1e-9)
    assert H[2, 0] == pytest.approx((H[0, 0] - 1) / s, rel=1e-9)  # z = x - x_b (the rig's sign)
    K = linear.k_eff(p, 2 * math.pi * f)
    assert H[0, 1] == pytest.approx(s / (m * s**2 + K), rel=0.01)


def test_undamped_rational_model_is_exact_sdof():
    p = point(**{"rubber.b": 0.0})
    sys = linear.tf_model(p)
    f = np.array([1.0, 3.0, 20.0])
    assert np.abs(_response(sys, f)) == pytest.approx(linear.transmissibility(p, f), rel=1e-12)
    assert linear.ss_model(p).nstates == 2


# ---------------------------------------------------------------------------- bad inputs

@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: linear.transmissibility(point(), [-1.0]), "freq_hz"),
        (lambda: linear.transmissibility(point(), [math.nan]), "freq_hz"),
        (lambda: linear.k_eff(point(), [math.inf]), "omega"),
        (lambda: linear.crossing_frequency_hz(point(), 10.0, 1.0), "f_hi"),
        (lambda: linear.crossing_frequency_hz(point(), 0.0, 1.0), "f_lo"),
        (lambda: linear.crossing_frequency_hz(point(), 0.1, 2.0), "f_hi"),
        (lambda: linear.crossing_frequency_hz(point(), 8.0, 100.0), "f_lo"),
        (lambda: linear.tf_model(point(), approx="pade"), "approx"),
        (lambda: linear.tf_model(point(), order=0), "order"),
        (lambda: linear.ss_model(point(), w_low=10.0, w_high=1.0), "w_high"),
        (lambda: linear.transmissibility({"m": 1}, [1.0]), "p"),
    ],
)
def test_bad_inputs_raise_one_line_value_error(call, name):
    with pytest.raises(ValueError) as exc:
        call()
    msg = str(exc.value)
    assert msg.startswith(name) and "\n" not in msg


# ---------------------------------------------------------------------------- compliant mount

MOUNTED = params.load("two_mass_phys")   # the first-pass set: the study's mount example


def mounted(mass=10.0, bar=1.2, **values):
    p = MOUNTED.operating_point(mass_kg=mass, pressure_bar=bar)
    return p.with_values(values) if values else p


def _two_mass_closed_form(p, f):
    """The formula of the Table 2 study's former private predictor, written out naively."""
    w = 2 * math.pi * np.asarray(f, float)
    K = linear.k_eff(p, w)
    m, kc, zeta = p.rig.payload, p.rig.mount_stiffness, p.rig.mount_damping_ratio
    Zc = kc + 1j * w * 2 * zeta * math.sqrt(kc * m)
    Hc = Zc / (Zc - m * w**2)
    return np.abs(K / (K - p.rig.platform_mass * w**2 - m * w**2 * Hc))


def test_first_pass_set_has_a_mount():
    assert MOUNTED.rig.has_mount and MOUNTED.rig.mount_stiffness > 1e5
    assert not BASE.rig.has_mount and BASE.rig.mount_stiffness == 0


@pytest.mark.parametrize("mass, bar", [(10, 1.2), (10, 2.0), (50, 1.2), (50, 2.0)])
def test_mount_agrees_with_the_two_mass_closed_form(mass, bar):
    p = mounted(mass, bar)
    f = np.array([3.0, 7.0, 10.0, 40.0, 100.0])
    assert linear.transmissibility(p, f) == pytest.approx(_two_mass_closed_form(p, f), rel=1e-12)


@pytest.mark.parametrize("mass", [10.0, 50.0])
def test_stiff_mount_limit_is_the_one_mass_model(mass):
    p = mounted(mass)
    rigid = p.with_values({"rig.mount_stiffness": 0.0})
    stiff = p.with_values({"rig.mount_stiffness": 1e13})
    f = np.geomspace(0.5, 200, 100)
    assert linear.transmissibility(stiff, f) == pytest.approx(linear.transmissibility(rigid, f), rel=1e-5)
    assert linear.natural_frequency_hz(stiff) == pytest.approx(linear.natural_frequency_hz(rigid), rel=1e-6)
    assert linear.crossing_frequency_hz(stiff) == pytest.approx(linear.crossing_frequency_hz(rigid), rel=1e-5)


def test_rigid_mount_is_bit_identical_to_before():
    p = point(30, 1.6)
    f = np.geomspace(0.5, 200, 50)
    w = 2 * math.pi * f
    m = p.rig.moving_mass
    K = linear.k_eff(p, w)
    assert np.array_equal(linear.transmissibility_complex(p, f), K / (K - m * w**2))
    assert linear.ss_model(p).nstates == 13 and linear.plant_model(p).output_labels == ["v", "acc", "z"]


def test_mount_natural_frequency_is_the_lower_undamped_mode():
    p = mounted(50, 2.0)
    Mp, m, kc = p.rig.platform_mass, p.rig.payload, p.rig.mount_stiffness
    k = spring.static_stiffness(p)
    Mm = np.diag([Mp, m])
    Kk = np.array([[k + kc, -kc], [-kc, kc]])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(Mm, Kk)).real)
    assert linear.natural_frequency_hz(p) == pytest.approx(math.sqrt(w2[0]) / (2 * math.pi), rel=1e-10)
    assert linear.natural_frequency_hz(p) < spring.natural_frequency(p.with_values({"rig.mount_stiffness": 0.0}))


@pytest.mark.parametrize("mass, bar", [(10, 1.2), (50, 2.0)])
def test_mount_crossing_is_where_T_falls_through_one_for_good(mass, bar):
    p = mounted(mass, bar)
    fc = linear.crossing_frequency_hz(p)
    assert linear.transmissibility(p, fc)[0] == pytest.approx(1.0, abs=1e-10)
    assert fc > linear.natural_frequency_hz(p)
    assert np.all(linear.transmissibility(p, np.geomspace(1.001 * fc, 1000, 400)) < 1)


@pytest.mark.parametrize("mass, bar", [(10, 1.2), (50, 2.0)])
@pytest.mark.parametrize("kind", ["tf", "ss"])
def test_mount_rational_matches_exact_within_1_percent(mass, bar, kind):
    p = mounted(mass, bar)
    sys = linear.tf_model(p) if kind == "tf" else linear.ss_model(p)
    exact = linear.transmissibility(p, F_BAND)
    assert np.max(np.abs(np.abs(_response(sys, F_BAND)) / exact - 1)) < 0.01
    assert np.all(sys.poles().real < 0)


def test_mount_plant_model_states_and_payload_channel():
    p = mounted(50, 1.2)
    plant = linear.plant_model(p)
    assert plant.state_labels[-2:] == ["q", "v_p"] and plant.nstates == 2 + 11 + 2
    assert plant.output_labels == ["v", "acc", "z", "v_p"]
    f = np.array([2.0, 9.0, 40.0])
    H = plant.frequency_response(2 * math.pi * f).complex
    assert H[0, 0] == pytest.approx(linear.transmissibility_complex(p, f), rel=0.01)
    assert H[3, 0] == pytest.approx(linear.transmissibility_complex(p, f, "payload"), rel=0.01)
    with pytest.raises(ValueError, match="^p: rig.platform_mass"):
        linear.plant_model(p.with_values({"rig.platform_mass": 0.0}))
