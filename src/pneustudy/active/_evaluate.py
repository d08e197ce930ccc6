"""Closed-loop evaluation on the nonlinear plant: one run, a frequency table, comparisons (private module).

The linear closed loop is :mod:`pneustudy.active._linear_loop`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np

from .._validate import check_array, check_nonneg, check_positive
from .._grid import (AUTO_EXTEND, MAX_AUTO_DURATION, MIN_WINDOW, rig_error, settle_window, status_of,
                     transient_time)
from .._packing import pack_actuator
from .._stepper import RigStepper
from . import _kernel
from ._controllers import Measurement, as_controller
from ._plants import Plant
from ._linear_loop import linear_loop_decays
from ._registry import make_controller

#: Columns of :func:`evaluate` (and of the ``pneustudy active`` command), in order.
COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "controller", "actuator", "T_pct", "peak_force_n",
           "peak_stroke_mm", "solve_ms_median", "status"]
EXTRA_COLUMNS = ["rms_force_n", "peak_flow_g_s", "p_min_bar", "p_max_bar", "saturated_pct",
                 "solve_ms_p95", "failures", "violations", "settle_s", "measure_s"]
#: Period-to-period relative change of T that counts as steady in the closed loop (the
#: simulator's test, :func:`pneustudy._grid.steady_window`, with a wider tolerance): the sensor
#: noise and the beat between the excitation period and the 1 kHz control samples move a
#: controlled run's per-period T by up to about 1 % (measured for the built-ins at 3-40 Hz,
#: 10 kg / 1.2 bar); the passive loop's moves by less than 1e-4. A run whose per-period T moves
#: more (the feed-forward on a set with bearing friction sticks and slips: its per-period T
#: swings by a factor of 20) is judged on groups of periods: its T to this relative standard error,
#: or to ``CLOSED_LOOP_ATOL``.
CLOSED_LOOP_TOL = 0.05
#: Absolute resolution of a closed-loop T (ratio) judged on groups of periods: 0.1 point, the
#: resolution at which the evaluation and the simulator count as one number (1 % or 0.1 point).
CLOSED_LOOP_ATOL = 1e-3


@dataclass(frozen=True)
class Sine:
    """Sinusoidal bogie motion starting from rest: ``Xi = X (1 - cos(2 pi f t))``.

    Starting with zero velocity (rather than ``X sin``, whose velocity jumps to ``X omega``
    at ``t = 0``) gives the estimators, which integrate accelerations, nothing to forget.
    After the transient the motion is the paper's sinusoid of amplitude ``X`` about a shifted
    mean; the transmissibility (Eq 28, velocities) is unaffected.

    Attributes
    ----------
    freq_hz : float
        Frequency (Hz), > 0.
    amplitude : float
        Displacement amplitude ``X`` (m), default 5 mm (the paper's Section 5.1).
    """

    freq_hz: float
    amplitude: float = 5e-3

    def __post_init__(self) -> None:
        check_positive("freq_hz", self.freq_hz, unit="Hz")
        check_positive("amplitude", self.amplitude, unit="m")

    @property
    def omega(self) -> float:
        """Angular frequency (rad/s)."""
        return 2 * math.pi * self.freq_hz

    def xi(self, t: np.ndarray) -> np.ndarray:
        """Bogie displacement (m) at times ``t`` (s).

        Parameters
        ----------
        t : numpy.ndarray
        """
        return self.amplitude * (1.0 - np.cos(self.omega * t))

    def vi(self, t: np.ndarray) -> np.ndarray:
        """Bogie velocity (m/s).

        Parameters
        ----------
        t : numpy.ndarray
        """
        return self.amplitude * self.omega * np.sin(self.omega * t)

    def ai(self, t: np.ndarray) -> np.ndarray:
        """Bogie acceleration (m/s^2).

        Parameters
        ----------
        t : numpy.ndarray
        """
        return self.amplitude * self.omega**2 * np.cos(self.omega * t)


@dataclass
class ClosedLoopResult:
    """Output of :func:`closed_loop`: the trace and its summary (like :class:`pneustudy.simulate.SimulationResult`).

    For code written against the former DataFrame result, indexing and DataFrame attributes
    reach ``timeseries`` (``res["t"]``, ``res.iloc``, ``len(res)``) and
    ``res.attrs["summary"]`` is ``summary``.

    Attributes
    ----------
    timeseries : pandas.DataFrame
        One row per control sample (columns in :func:`closed_loop`).
    summary : dict
        The row of :func:`evaluate`: ``COLUMNS`` and ``EXTRA_COLUMNS``.
    plant : Plant
        The plant that was run.
    """

    timeseries: Any
    summary: dict
    plant: Plant

    @property
    def T_pct(self) -> float:
        """Transmissibility (Eq 28, %) over the measuring window."""
        return float(self.summary["T_pct"])

    @property
    def attrs(self) -> dict:
        """``{"summary": summary}``, as the former DataFrame result carried it."""
        return {"summary": self.summary}

    def summary_frame(self):
        """The summary as a one-row :class:`pandas.DataFrame`."""
        import pandas as pd

        return pd.DataFrame([self.summary])

    def __getitem__(self, key):
        return self.timeseries[key]

    def __len__(self) -> int:
        return len(self.timeseries)

    def __getattr__(self, name: str):
        if name.startswith("__") or name in ("timeseries", "summary", "plant"):
            raise AttributeError(name)
        return getattr(self.timeseries, name)


def default_times(freq_hz: float) -> tuple[float, float]:
    """Shortest settling time and the measuring time (s) of a transmissibility point at ``freq_hz``.

    Settling at least ``max(0.6 s, 3 periods)`` (:func:`closed_loop` settles longer when the
    rig's slowest mode needs it); measuring an integer number of periods of at least
    ``max(0.4 s, 2 periods)``.

    Parameters
    ----------
    freq_hz : float
    """
    T = 1.0 / freq_hz
    settle = max(0.6, 3 * T)
    n = math.ceil(max(0.4, 2 * T) / T - 1e-9)
    return settle, n * T


def closed_loop(plant: Plant, controller: Any, excitation: Sine | float, *, duration: float | None = None,
                settle: float | None = None, seed: int = 0, noise: bool = True,
                name: str | None = None, friction_on: str = "absolute"):
    """Run ``controller`` on the nonlinear plant under ``excitation``; return the trace.

    Every control period ``Ts`` the controller gets the noisy :class:`Measurement` and
    returns a command, which the actuator receives ``plant.sensors.delay_steps`` periods
    later (one by default). The plant is its rig (``plant.rig``, with any change made through
    ``plant.with_``) stepped by the simulator's compiled step
    (:class:`pneustudy.simulate.RigStepper`) in sub-steps of ``plant.dt_sub``,
    with the actuator add-on (see ``_kernel``); it raises the simulator's
    :class:`~pneustudy.rig.RigError` at an end stop, a non-positive volume or a non-finite state.

    Parameters
    ----------
    plant : Plant
    controller : controller or callable
        Anything :func:`as_controller` accepts; ``prepare(excitation)`` is called first if
        the controller has it (the open-loop OCP does), then ``reset()``.
    excitation : Sine or float
        Bogie motion; a float is a frequency (Hz) with the default 5 mm amplitude. Any
        object with ``freq_hz`` and ``xi``, ``vi``, ``ai`` of a time array works too
        (:class:`pneustudy.active.FloorMotion`).
    duration : float, optional
        Total simulated time (s); default ``settle`` + the measuring window of
        :func:`default_times`.
    settle : float, optional
        Time (s) excluded from the transmissibility. Default: the simulator's rule
        (:mod:`pneustudy.simulate`, Steady-state window): at least the settling time of
        :func:`default_times` and the time the rig's slowest linear mode needs to decay
        (:func:`pneustudy._grid.transient_time`, 7 e-folds of
        :func:`pneustudy.protocol.mode_decay_rates`); the per-period T is then tested by the
        simulator's steady-state window (:func:`pneustudy._grid.settle_window`, tolerance
        ``CLOSED_LOOP_TOL``; a periodic run steady over at least the default measuring window,
        and its two halves within that tolerance; a steady state that is not periodic, such as
        a stick-slip cycle of the bearing or a beat, on the RMS over groups of whole periods,
        :func:`pneustudy._grid.steady_window`); a run that fails is run again for twice as long,
        ``AUTO_EXTEND`` times and on while the run stays within ``MAX_AUTO_DURATION``, as the
        simulator continues its runs, and is reported with ``status = 'not settled'`` if it
        never passes. The window starts at the later of the
        settling time and the start of the steady window. Giving ``settle`` or ``duration``
        turns the automatic choice off (``status`` is then ``'ok'``).
    seed : int
        Seed of the sensor noise.
    noise : bool
        Add sensor noise (default True).
    name : str, optional
        Controller name in the summary; default its ``name`` attribute.
    friction_on : {'absolute', 'relative'}
        What the bearing's friction acts on: the platform's velocity (default, the rig's
        fixed frame) or its velocity relative to the bogie (a guide standing on the floor).

    Returns
    -------
    ClosedLoopResult
        ``timeseries``: one row per sample: ``t`` (s), ``xi`` (m), ``vi`` (m/s), ``z`` (m),
        ``v0`` (m/s), ``x0`` (m), ``u_cmd`` (N or kg/s), ``force_n`` (actuator force on the
        platform, N), ``flow_kg_s`` (delivered valve flow), ``p_abs`` (Pa), ``vp`` (payload
        velocity, m/s; equal to ``v0`` with a rigid mount); ``summary``: the row of
        :func:`evaluate` (T_pct over the window after ``settle``, peaks, timings, failures and
        limit violations, ``status``: ``'ok'`` or ``'not settled'``).
    """
    ctl = as_controller(controller)
    exc = Sine(float(excitation)) if isinstance(excitation, (int, float)) else excitation
    if not isinstance(plant, Plant):
        raise ValueError(f"plant: expected a Plant, got {type(plant).__name__}")
    f = exc.freq_hz
    s_def, m_def = default_times(f)
    auto = settle is None and duration is None
    if settle is None:
        # the simulator's rule (pneustudy._grid): the rig's own free motion must have decayed
        settle = max(s_def, transient_time(plant.params))
    else:
        settle = check_nonneg("settle", settle, unit="s")
    duration = settle + m_def if duration is None else check_positive("duration", duration, unit="s")
    if duration <= settle:
        raise ValueError(f"duration: {duration:g} s must exceed settle = {settle:g} s")
    # a loop whose linearisation has a pole on or outside the unit circle has no steady state of
    # its own (what it reaches is set by the saturation, or it rings at the amplitude the start
    # gave it): run once, for the effort columns, and report it not settled
    no_steady = auto and not linear_loop_decays(plant, ctl)
    attempt = 0
    while True:
        res, settled = _run(plant, ctl, exc, settle, duration, seed, noise, name, auto, friction_on)
        attempt += 1
        # the simulator's extension: twice the periods, AUTO_EXTEND times, and on up to its longest
        # automatic duration (a steady state that is not periodic needs many periods to be judged)
        if settled or not auto or no_steady or (attempt > AUTO_EXTEND and 2.0 * duration > MAX_AUTO_DURATION):
            break
        duration = 2.0 * duration
    if no_steady:
        res.summary["status"] = "not settled"
    return res


def period_ratios(t: np.ndarray, v: np.ndarray, vi: np.ndarray, freq_hz: float) -> np.ndarray:
    """RMS velocity ratio of each whole excitation period of a sampled run.

    The squared velocities are integrated by the trapezoidal rule and the integral is
    interpolated at the period boundaries (the control samples need not fall on them).

    Parameters
    ----------
    t : numpy.ndarray
        Sample times (s), from 0.
    v, vi : numpy.ndarray
        Platform (or payload) and bogie velocity at ``t`` (m/s).
    freq_hz : float
        Excitation frequency (Hz).

    Returns
    -------
    numpy.ndarray
        One ratio per whole period.
    """
    t = np.asarray(t, float)
    P = 1.0 / freq_hz
    n = int(math.floor(t[-1] / P + 1e-9))
    if n < 1:
        return np.zeros(0)
    b = np.minimum(np.arange(n + 1) * P, t[-1])

    def cum(x):
        x2 = np.asarray(x, float) ** 2
        c = np.concatenate([[0.0], np.cumsum(0.5 * (x2[1:] + x2[:-1]) * np.diff(t))])
        return np.diff(np.interp(b, t, c))

    with np.errstate(divide="ignore", invalid="ignore"):
        return np.sqrt(cum(v) / cum(vi))


def _sensor_noise(s, N: int, seed: int, noise: bool) -> tuple[np.ndarray, ...]:
    """White noise of the platform and bogie accelerometers, the displacement and pressure sensors
    and the payload accelerometer over ``N`` samples (zeros without noise)."""
    if not noise:
        z = np.zeros(N)
        return z, z, z, z, z
    rng = np.random.default_rng(seed)
    na, nai = rng.normal(0, s.acc_noise, N), rng.normal(0, s.acc_noise, N)
    nz, npr = rng.normal(0, s.z_noise, N), rng.normal(0, s.p_noise, N)
    return na, nai, nz, npr, rng.normal(0, s.acc_noise, N)


def _steady(t: np.ndarray, V0: np.ndarray, VP: np.ndarray | None, vi: np.ndarray, f: float, settle: float,
            auto: bool) -> tuple[float, bool]:
    """The simulator's steady window of the per-period transmissibility: ``(settle, settled)``."""
    Tk = period_ratios(t, V0, vi, f)
    k0, settled, group = settle_window(Tk, period_ratios(t, VP, vi, f) if VP is not None else None,
                                       CLOSED_LOOP_TOL, with_group=True, atol=CLOSED_LOOP_ATOL)
    # the closed loop's tolerance is wider, so the per-period test asks more: steady for at least
    # the default measuring window (not only MIN_WINDOW periods), and no drift across it (the T of
    # its two halves within the tolerance: a slow growth passes the period-to-period test); the
    # grouped test (a steady state that is not periodic) has its own drift test
    n_win = max(MIN_WINDOW, int(round(default_times(f)[1] * f)))
    settled = settled and Tk.size - k0 >= n_win
    if settled and group == 1:
        tail = Tk[max(k0, Tk.size - max(n_win, (Tk.size - k0) // 2)):]
        first, second = (np.sqrt(np.mean(half ** 2)) for half in (tail[:tail.size // 2], tail[tail.size // 2:]))
        settled = bool(abs(second - first) <= CLOSED_LOOP_TOL * abs(second))
    if auto and settled and k0 / f > settle * (1 + 1e-9):
        settle = k0 / f  # the steady window starts after the settling time: measure from there
    return settle, settled


def _summary(plant: Plant, ctl: Any, name: str | None, f: float, w: slice, T: float, tr: dict,
             call_times: np.ndarray, bad: int, settle: float, duration: float, status: str) -> dict:
    """The summary row of one run: T, effort, solve times, limits, violations (``tr``: the traces)."""
    U, Z, UA, P, force, flow = (tr[k] for k in ("U", "Z", "UA", "P", "force", "flow"))
    st = list(getattr(ctl, "solve_times", []) or [])
    times = np.array(st) if st else call_times
    lim = plant.limit
    sat = np.mean(np.abs(U[w]) >= lim * (1 - 1e-9)) * 100.0
    viol = int(np.sum(np.abs(Z) > plant.stroke))
    viol += sum(plant.actuator.limit_hits(plant.rig, UA, P).values())
    summary = {
        "freq_hz": f, "mass_kg": plant.mass_kg, "pressure_bar": plant.pressure_bar,
        "controller": name or getattr(ctl, "name", "controller"), "actuator": plant.actuator.name,
        "T_pct": 100.0 * T, "peak_force_n": float(np.max(np.abs(force[w]))),
        "peak_stroke_mm": 1e3 * float(np.max(np.abs(Z[w]))),
        "solve_ms_median": 1e3 * float(np.median(times)),
        "rms_force_n": float(np.sqrt(np.mean(force[w] ** 2))),
        "peak_flow_g_s": 1e3 * float(np.max(np.abs(flow[w]))),
        "p_min_bar": float(np.min(P[w])) / 1e5, "p_max_bar": float(np.max(P[w])) / 1e5,
        "saturated_pct": float(sat), "solve_ms_p95": 1e3 * float(np.percentile(times, 95)),
        "failures": int(getattr(ctl, "failures", 0) or 0) + bad, "violations": viol,
        "settle_s": settle, "measure_s": duration - settle,
    }
    summary["status"] = status
    return summary


def _plant_stepper(plant: Plant, dt: float, horizon: int, friction_on: str) -> RigStepper:
    """The simulated plant: the plant's rig (``plant.rig``, as changed by ``plant.with_``) stepped by
    the simulator's compiled step (the actuator add-on goes in between, see ``_kernel``), its
    friction on ``friction_on``."""
    from ..rig import FRICTION_ON

    if friction_on not in FRICTION_ON:
        raise ValueError(f"friction_on: {friction_on!r} is not allowed; allowed: {', '.join(FRICTION_ON)}")
    rig = plant.rig if plant.rig.friction_on == friction_on else replace(plant.rig, friction_on=friction_on)
    return RigStepper.from_model(rig, dt, horizon=horizon)


def _run(plant: Plant, ctl: Any, exc: Sine, settle: float, duration: float, seed: int, noise: bool,
         name: str | None, auto: bool, friction_on: str = "absolute"):
    """One closed-loop run of ``duration`` s and whether it settled (the simulator's steady window
    of its per-period transmissibility); T over the samples after ``settle``, or, with ``auto``,
    after the start of the steady window if that is later."""
    import pandas as pd

    f = exc.freq_hz
    Ts, nsub, dt = plant.Ts, plant.substeps, plant.dt_sub
    N = int(round(duration / Ts))
    stepper = _plant_stepper(plant, dt, N * nsub + 10, friction_on)
    arr = stepper.kernel_arrays()
    prm, out = arr["prm"], arr["out"]
    act = pack_actuator(plant.actuator_model())
    xa = np.array([0.0, 0.0, plant.P_eq])
    meas_k = np.zeros(2)
    t_s = np.arange(N * nsub + 1) * dt
    xi_s, vi_s = exc.xi(t_s), exc.vi(t_s)
    t = np.arange(N + 1) * Ts
    ai = exc.ai(t)
    s = plant.sensors
    na, nai, nz, npr, nap = _sensor_noise(s, N, seed, noise)
    mount = plant.has_mount
    Z, V0, P, UA, MD, U, VP = (np.empty(N + 1) for _ in range(7))
    Z[0], V0[0], P[0], UA[0], MD[0] = out[2], out[1], out[6], xa[0], xa[1]
    VP[0] = out[8] if mount else out[1]
    ap = 0.0
    U[0] = 0.0
    queue = [0.0] * s.delay_steps
    prep = getattr(ctl, "prepare", None)
    if callable(prep):
        prep(exc)
    bind = getattr(ctl, "bind_plant", None)
    if callable(bind):  # a controller predicting with the plant's own step reads its state
        bind({"arrays": arr, "act": act, "xa": xa, "xi": xi_s, "vi": vi_s, "h": dt, "nsub": nsub})
    ctl.reset()
    a0 = 0.0
    call_times = np.empty(N)
    perf = time.perf_counter
    bad = 0
    for k in range(N):
        meas = Measurement(a0 + na[k], ai[k] + nai[k], Z[k] + nz[k], P[k] + npr[k],
                           (ap if mount else a0) + nap[k])
        t0 = perf()
        u = ctl(t[k], meas)
        call_times[k] = perf() - t0
        try:
            u = float(u)
        except (TypeError, ValueError):
            raise ValueError(f"controller: returned {u!r} at t = {t[k]:g} s; expected a float") from None
        if not math.isfinite(u):  # an error, not a command: holding or zeroing it would hide it
            raise RuntimeError(f"controller {getattr(ctl, 'name', '?')!r} returned {u!r} at "
                               f"t = {t[k]:g} s; expected a finite command")
        U[k + 1] = u
        if queue:
            queue.append(u)
            applied = queue.pop(0)
        else:
            applied = u
        code, j = _kernel.advance(prm, act, arr["st"], arr["zz"], arr["y"], arr["w"], arr["r"], arr["d"],
                                  arr["Bh"], dt, xa, applied, xi_s, vi_s, k * nsub, nsub, out, meas_k)
        if code != 0:  # the simulator's guards: end stop, chamber volume, non-finite state
            raise rig_error(int(code), k * nsub + int(j) + 1, dt,
                            f" with controller {getattr(ctl, 'name', '?')!r} at {f:g} Hz, {plant.mass_kg:g} kg, "
                            f"{plant.pressure_bar:g} bar")
        a0, ap = float(meas_k[0]), float(meas_k[1])
        Z[k + 1], V0[k + 1], P[k + 1], UA[k + 1], MD[k + 1] = out[2], out[1], out[6], xa[0], xa[1]
        VP[k + 1] = out[8] if mount else out[1]
    xi = exc.xi(t)
    vi = exc.vi(t)
    flow, force = plant.actuator.trace_flow_force(plant.rig, Z, P, UA, MD)
    if not mount:
        VP = V0
    df = pd.DataFrame({"t": t, "xi": xi, "vi": vi, "z": Z, "v0": V0, "x0": Z + xi, "u_cmd": U,
                       "force_n": force, "flow_kg_s": flow, "p_abs": P, "vp": VP})
    settle, settled = _steady(t, V0, VP if mount else None, vi, f, settle, auto)
    i0 = int(round(settle / Ts))
    w = slice(i0 + 1, N + 1)
    T = math.sqrt(np.mean(V0[w] ** 2) / np.mean(vi[w] ** 2))
    summary = _summary(plant, ctl, name, f, w, T, dict(U=U, Z=Z, UA=UA, P=P, force=force, flow=flow),
                       call_times, bad, settle, duration, "ok" if settled or not auto else "not settled")
    df.attrs["summary"] = summary
    return ClosedLoopResult(df, summary, plant), settled


def evaluate(plant: Plant, controller: Any, freqs_hz: Sequence[float] | float, *, amplitude: float = 5e-3,
             seed: int = 0, noise: bool = True, extra: bool = False, name: str | None = None):
    """Transmissibility and effort of one controller at each frequency (nonlinear closed loop).

    Parameters
    ----------
    plant : Plant
    controller : controller or callable
    freqs_hz : array_like
        Excitation frequencies (Hz).
    amplitude : float
        Bogie displacement amplitude (m).
    seed : int
        Noise seed (the same for every frequency).
    noise : bool
        Add sensor noise.
    extra : bool
        Also return ``EXTRA_COLUMNS``.
    name : str, optional
        Controller name in the table.

    Returns
    -------
    pandas.DataFrame
        ``COLUMNS`` (+ ``EXTRA_COLUMNS``), one row per frequency, every frequency: a run that
        reaches an end stop or does not settle has ``T_pct`` NaN and says so in ``status``
        (``'ok'``, ``'end stop'``, ``'not settled'``, ``'failed'``; see :func:`scan_row`).
    """
    import pandas as pd

    f = check_array("freqs_hz", freqs_hz, positive=True)
    rows = [scan_row(plant, controller, Sine(float(fi), amplitude), seed=seed, noise=noise, name=name)
            for fi in f]
    return pd.DataFrame(rows)[COLUMNS + (EXTRA_COLUMNS if extra else [])]


def scan_row(plant: Plant, controller: Any, excitation: Sine | float, *, with_result: bool = False,
             **options: Any) -> dict | tuple[dict, ClosedLoopResult | None]:
    """The summary of :func:`closed_loop` as one row of a scan: every point gives a row.

    A run that stops at a guard of the rig (:class:`~pneustudy.rig.RigError`) gives a row
    with ``status`` ``'end stop'`` (or ``'failed'`` for the other guards) and NaN values; a
    run that did not settle keeps its effort columns but its ``T_pct`` is NaN (status
    ``'not settled'``): it has no steady transmissibility to report.

    Parameters
    ----------
    plant : Plant
    controller : controller or callable
    excitation : Sine or float
    with_result : bool
        Also return the :class:`ClosedLoopResult` (None for a run stopped by a guard).
    **options
        Keywords of :func:`closed_loop` (``seed``, ``noise``, ``name`` ...).

    Returns
    -------
    dict
        ``COLUMNS`` and ``EXTRA_COLUMNS`` (and ``error``, the message, for a failed run);
        with ``with_result`` the pair ``(row, result)``.
    """
    from ..rig import RigError

    exc = Sine(float(excitation)) if isinstance(excitation, (int, float)) else excitation
    try:
        res = closed_loop(plant, controller, exc, **options)
        row = dict(res.summary)
    except RigError as err:
        ctl = as_controller(controller)
        row = {c: math.nan for c in COLUMNS + EXTRA_COLUMNS}
        row.update({"freq_hz": exc.freq_hz, "mass_kg": plant.mass_kg, "pressure_bar": plant.pressure_bar,
                    "controller": options.get("name") or getattr(ctl, "name", "controller"),
                    "actuator": plant.actuator.name, "status": status_of(err), "error": str(err)})
        return (row, None) if with_result else row
    if row["status"] != "ok":
        row["T_pct"] = math.nan
    return (row, res) if with_result else row


def compare(plant: Plant, controllers: Sequence[str] | dict, freqs_hz: Sequence[float], *,
            seed: int = 0, extra: bool = True, options: dict | None = None):
    """Evaluate several controllers on one plant: one tidy table.

    Parameters
    ----------
    plant : Plant
    controllers : list of str or dict
        Built-in names (designed for ``plant`` by :func:`pneustudy.active.make_controller`)
        or ``{name: controller}``.
    freqs_hz : array_like
        Frequencies (Hz).
    seed : int
        Noise seed.
    extra : bool
        Include ``EXTRA_COLUMNS``.
    options : dict, optional
        ``{name: keyword arguments}`` for the built-ins.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    opts = options or {}
    items = controllers.items() if isinstance(controllers, dict) else \
        ((n, make_controller(n, plant, **opts.get(n, {}))) for n in controllers)
    return pd.concat([evaluate(plant, c, freqs_hz, seed=seed, extra=extra, name=n) for n, c in items],
                     ignore_index=True)


def robustness(controller: Any, plant: Plant, masses_kg: Sequence[float], pressures_bar: Sequence[float],
               freqs_hz: Sequence[float], *, seed: int = 0):
    """Evaluate one controller, designed once, on plants at other payloads and pressures.

    Parameters
    ----------
    controller : Controller
        Designed for ``plant`` and left unchanged.
    plant : Plant
        The design plant (actuator, limits, sensors are kept; the operating point changes).
    masses_kg, pressures_bar : array_like
        Grid of payloads (kg) and absolute pressures (bar).
    freqs_hz : array_like
        Frequencies (Hz).
    seed : int
        Noise seed.

    Returns
    -------
    pandas.DataFrame
        ``COLUMNS`` and ``EXTRA_COLUMNS``, one row per grid point and frequency (every point:
        a failing one has ``T_pct`` NaN and its ``status``, as in :func:`evaluate`).
    """
    import pandas as pd

    rows = []
    for m in check_array("masses_kg", masses_kg, positive=True):
        for pb in check_array("pressures_bar", pressures_bar, positive=True):
            rows.append(evaluate(plant.at(float(m), float(pb)), controller, freqs_hz, seed=seed, extra=True))
    return pd.concat(rows, ignore_index=True)
