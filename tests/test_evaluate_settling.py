"""The steady-state judgement of a run (``pneustudy._grid.steady_window``), shared by the simulator
and the active closed loop: periodic runs, steady states that are not periodic (a beat, a
stick-slip cycle, noise), and runs that never settle.

The sequences are per-period transmissibilities with a known long-run value; the closed-loop
cases are the issue's: a loop whose linearisation is unstable (skyhook on a 1e-9 kg payload) or
undamped (a controller with an undamped internal oscillator) reports no T.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pandas as pd
import pytest

from pneustudy import _grid, active, cli, params
from pneustudy.active._controllers import LinearController
from pneustudy.active._linear_loop import linear_loop_decays

TOL = 0.05  # the closed loop's tolerance (CLOSED_LOOP_TOL)


def test_a_periodic_run_settles_on_the_per_period_test():
    """T_k = 1 + 2^-k: the change T_k - T_{k-1} = 2^-k is within 1e-3 T_k from k = 10 on."""
    T = 1.0 + 0.5 ** np.arange(40)
    assert _grid.steady_window(T, 1e-3, with_group=True) == (10, True, 1)
    assert _grid.steady_window(T, 1e-3) == (10, True)
    # too short a tail: not settled, window the last half
    assert _grid.steady_window(T[:12], 1e-3) == (6, False)


@pytest.mark.parametrize("beat_periods", [3.7, 6.37, 11.2])
def test_a_beat_settles_on_groups_and_gives_its_rms(beat_periods):
    """A forcing beating with a second tone: T_k^2 = 1 + 0.8 sin(2 pi k / beat); the per-period
    test fails (the per-period T swings by a factor of 3), the grouped test settles and the T of
    its window is the long-run RMS, 1, within the tolerance."""
    k = np.arange(400)
    T = np.sqrt(1.0 + 0.8 * np.sin(2 * np.pi * k / beat_periods))
    assert np.max(np.abs(np.diff(T)) / T[1:]) > 2 * TOL  # the per-period test cannot pass
    k0, settled, L = _grid.steady_window(T, TOL, with_group=True)
    assert settled and L >= 2
    assert math.sqrt(np.mean(T[k0:] ** 2)) == pytest.approx(1.0, rel=TOL)


@pytest.mark.parametrize("seed", range(8))
def test_a_stationary_random_cycle_settles_and_its_T_is_within_the_tolerance(seed):
    """Per-period mean squares drawn independently from a log-normal law (sigma 1: T swings by a
    factor of 10 or more, as the stick-slip of the feed-forward on two_mass_phys): settled on
    800 periods, and the window's T within 3 standard errors (<= 3 TOL) of the law's RMS
    sqrt(E[T^2]) = exp(sigma^2 / 4)."""
    rng = np.random.default_rng(seed)
    sigma = 1.0
    T = np.sqrt(rng.lognormal(0.0, sigma, 800))
    k0, settled, L = _grid.steady_window(T, TOL, with_group=True)
    assert settled and L >= 2
    assert math.sqrt(np.mean(T[k0:] ** 2)) == pytest.approx(math.exp(sigma**2 / 4), rel=3 * TOL)


@pytest.mark.parametrize("n", [100, 400, 1600])
@pytest.mark.parametrize("kind", ["growth", "slow growth"])
def test_growth_never_settles(kind, n):
    """A growing oscillation, 5 % or 1 % per period, under 30 % per-period noise: never settled."""
    rng = np.random.default_rng(1)
    k = np.arange(n)
    T = np.exp((0.05 if kind == "growth" else 0.01) * k) * np.exp(0.3 * rng.standard_normal(n))
    assert _grid.steady_window(T, TOL)[1] is False, (kind, n)


@pytest.mark.parametrize("n", [100, 150, 200])
def test_an_unfinished_decay_does_not_settle_and_a_finished_one_does(n):
    """A transient five times the steady T decaying with a time constant of 50 periods, under 30 %
    per-period noise: not settled while it is above a tenth of T (up to 200 periods: the window,
    the last half, starts where it is 5 exp(-2) = 0.68 T); after 1600 periods it is gone, the run
    settles and its T is the noise's RMS exp(0.3^2) within the tolerance."""
    rng = np.random.default_rng(2)
    k = np.arange(1600)
    T = (1.0 + 5.0 * np.exp(-k / 50.0)) * np.exp(0.3 * rng.standard_normal(k.size))
    assert _grid.steady_window(T[:n], TOL)[1] is False, n
    k0, settled = _grid.steady_window(T, TOL)
    assert settled
    assert math.sqrt(np.mean(T[k0:] ** 2)) == pytest.approx(math.exp(0.3**2), rel=TOL)


def test_the_simulator_keeps_its_window_on_a_periodic_run():
    """The grouped test changes nothing where the per-period test settles (the simulator's runs)."""
    rng = np.random.default_rng(3)
    T = 0.2 + 1e-5 * rng.standard_normal(60)
    T[:5] += [1.0, 0.5, 0.1, 0.01, 0.001]
    k0, settled, L = _grid.steady_window(T, 1e-3, with_group=True)
    assert (k0, settled, L) == (6, True, 1)  # the last change above 1e-3 T: 0.001 between k = 4 and 5


# --------------------------------------------------------------------------------------------
# closed loops that have no steady state
# --------------------------------------------------------------------------------------------

def _oscillator(plant, radius, f_hz=13.7, gain=2.0):
    """A linear controller with an internal oscillator of ``f_hz`` and pole radius ``radius``,
    driven by the bogie acceleration and pushing the platform with ``gain`` N per unit state."""
    th = 2 * math.pi * f_hz * plant.Ts
    A = radius * np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    B = np.zeros((2, 4))
    B[0, 1] = 0.05  # from a_i (m/s^2)
    C = np.array([[gain, 0.0]])
    return LinearController(plant, A, B, C, np.zeros((1, 4)), name=f"osc{radius:g}")


@pytest.mark.timeout(600)
def test_an_undamped_ringing_loop_reports_no_T_and_a_damped_one_does():
    """The oscillator on the unit circle rings for ever at the amplitude the start gave it: its
    closed loop has a pole of radius 1, the run is 'not settled' and T is NaN. The same oscillator
    with radius 0.99 (a 10 /s decay) settles and reports a T."""
    plant = active.force_plant(10.0, 1.2)
    ring = _oscillator(plant, 1.0)
    assert np.max(np.abs(active.closed_loop_poles(plant, ring))) == pytest.approx(1.0, abs=1e-12)
    assert not linear_loop_decays(plant, ring)
    row = active.evaluate(plant, ring, [3.0]).iloc[0]
    assert row["status"] == "not settled" and math.isnan(row["T_pct"])
    damped = _oscillator(plant, 0.99)
    assert linear_loop_decays(plant, damped)
    row = active.evaluate(plant, damped, [3.0]).iloc[0]
    assert row["status"] == "ok" and np.isfinite(row["T_pct"])


@pytest.mark.timeout(600)
def test_skyhook_on_a_1e_9_kg_payload_reports_no_T(capsys):
    """The issue's case: skyhook at 1e-9 kg, 3 and 20 Hz (it reported 1.3e6 % and 1.8e5 % with
    status ok: a saturated limit cycle of a loop whose linearisation is unstable)."""
    plant = active.force_plant(1e-9, 1.2)
    sky = active.make_controller("skyhook", plant)
    assert np.max(np.abs(active.closed_loop_poles(plant, sky))) > 1.0
    code = cli.main(["active", "--controller", "skyhook", "--mass", "1e-9", "--pressure", "1.2",
                     "--freq", "3,20", "--format", "csv"])
    out, err = capsys.readouterr()
    assert code == 0
    df = pd.read_csv(io.StringIO(out))
    assert df.status.tolist() == ["not settled"] * 2 and df.T_pct.isna().all()
    assert "2 of 2 points have no T (2 not settled" in err


@pytest.mark.timeout(600)
@pytest.mark.parametrize("name", ["flanking", "paper"])
def test_nonlinear_transmissibility_of_a_1e_9_kg_payload_has_no_T(capsys, name):
    """``transmissibility --mass 1e-9 --model nonlinear`` (it reported 139 % with exit 0): rows
    with T empty and status 'not settled', counted on stderr; with --strict exit 1."""
    argv = ["transmissibility", "--set", name, "--mass", "1e-9", "--pressure", "1.2", "--freq", "3,20",
            "--model", "nonlinear", "--format", "csv"]
    code = cli.main(argv)
    out, err = capsys.readouterr()
    assert code == 0
    df = pd.read_csv(io.StringIO(out))
    assert df.status.tolist() == ["not settled"] * 2 and df.T_pct.isna().all()
    assert "2 of 2 points have no T" in err
    assert cli.main(argv + ["--strict"]) == 1


def test_undamped_modes_of_one_mass_and_of_a_mount():
    """protocol.undamped_modes: k/m for one mass; with a mount the two roots of the two-mass
    characteristic equation, whose product is k k_c / (M_p m) and sum (k + k_c)/M_p + k_c/m."""
    from pneustudy import protocol, spring

    p = params.load("paper").operating_point(mass_kg=10, pressure_bar=1.2)
    w = protocol.undamped_modes(p)
    assert w.tolist() == pytest.approx([math.sqrt(spring.static_stiffness(p) / p.rig.moving_mass)], rel=1e-12)
    q = params.load("two_mass_phys").operating_point(mass_kg=10, pressure_bar=1.2)
    k, r = spring.static_stiffness(q), q.rig
    w1, w2 = protocol.undamped_modes(q) ** 2
    assert w1 * w2 == pytest.approx(k * r.mount_stiffness / (r.platform_mass * r.payload), rel=1e-9)
    assert w1 + w2 == pytest.approx((k + r.mount_stiffness) / r.platform_mass + r.mount_stiffness / r.payload,
                                    rel=1e-9)


@pytest.mark.parametrize("name", ["paper", "flanking", "baseline", "two_mass_phys"])
def test_every_set_is_resolved_on_the_papers_grid(name):
    """No run of the paper's grid (10-50 kg, 1.2-2 bar, 1-200 Hz) is flagged for an unresolved
    mode: the fastest mode's omega * dt stays below pi, the bound, with a margin."""
    from pneustudy.simulate import DEFAULT_SETTINGS

    for m in (10.0, 50.0):
        for pr in (1.2, 2.0):
            p = params.load(name).operating_point(mass_kg=m, pressure_bar=pr)
            for f in (1.0, 3.0, 40.0, 200.0):
                h = _grid.time_grid(f, None, None, steps_per_period=DEFAULT_SETTINGS.steps_per_period)[0]
                assert _grid.unresolved_mode_hz(p, h) is None, (name, m, pr, f)
    light = params.load(name).operating_point(mass_kg=1e-9, pressure_bar=1.2)
    assert _grid.unresolved_mode_hz(light, 1e-4) is not None


def test_the_absolute_resolution_settles_a_small_scattered_T():
    """A stick-slip-like cycle around T = 0.8 % (per-period mean squares log-normal, sigma 1.5)
    over 160 periods: its T is not known to 5 % (the relative test fails) but to 0.1 point
    (atol = 1e-3, the closed loop's), and the window's T is then within 0.1 point of the law's RMS."""
    rng = np.random.default_rng(5)
    sigma, scale = 1.5, 0.008 / math.exp(1.5**2 / 4)
    T = scale * np.sqrt(rng.lognormal(0.0, sigma, 160))
    assert not _grid.steady_window(T, TOL)[1]
    k0, settled = _grid.steady_window(T, TOL, atol=1e-3)
    assert settled
    assert math.sqrt(np.mean(T[k0:] ** 2)) == pytest.approx(0.008, abs=1e-3)
