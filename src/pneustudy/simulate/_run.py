"""One run of the rig: :func:`simulate`, by the compiled kernel or the full-memory reference."""

from __future__ import annotations

import math
from typing import Any, Literal, Sequence

import numpy as np

from .. import protocol as _protocol, units
from .._grid import AUTO_EXTEND, decay_duration, rig_error, summarize, time_grid, unresolved_mode_hz
from .._packing import pack_rig
from .._reference import run_reference
from .._validate import check_nonneg, check_positive, check_range
from ..fractional import exact_weights, soe_tail, step_weights
from ..params import ParameterSet
from ..rig import RigModel
from . import DEFAULT_SETTINGS
from ._settings import SimulationResult, SimulationSettings, excitation_arrays



def simulate(p: ParameterSet, freq_hz: float | None = None, duration: float | None = None,
             dt: float | None = None, *, excitation: Sequence[float] | np.ndarray | None = None,
             u: Sequence[float] | np.ndarray | None = None, timeseries: bool = True,
             protocol: Literal["steady", "paper"] = "steady", settings: SimulationSettings | None = None,
             **options: Any) -> SimulationResult:
    """Simulate the rig of Eq 18-25 driven by the bogie; transmissibility by Eq 28.

    Parameters
    ----------
    p : ParameterSet
        Operating point (payload, pressure, eps2 ...); see :meth:`~pneustudy.params.ParameterSet.operating_point`.
    freq_hz : float, optional
        Sine frequency (Hz), default ``p.excitation.frequency``; the amplitude is
        ``p.excitation.amplitude_at(freq_hz)`` (by displacement or by peak velocity).
        ``Xi = A sin(2 pi f t)``.
    duration : float, optional
        Seconds; default ``max(1 s, 20 periods)``; rounded up to whole periods.
    dt : float, optional
        Step (s); default ``period / max(100, period / 1 ms)``. At most a twentieth of the
        period.
    excitation : array, optional
        Arbitrary sampled bogie displacement ``Xi`` (m) at spacing ``excitation_dt`` (s, a
        setting), instead of the sine (linearly interpolated if ``dt`` differs; velocity by
        central differences). Blocks for the steady-state test are periods of ``freq_hz`` if
        given, else a twentieth of the record.
    u : array, optional
        Actuator force (N) per step (zero-order hold), length ``nsteps + 1``.
    timeseries : bool
        Build the time-series DataFrame (set False to save memory in long runs).
    protocol : {'steady', 'paper'}
        ``steady`` (default): T over the settled window. ``paper``: the paper's protocol
        (:mod:`pneustudy.protocol`): from rest at static equilibrium, 1 s, Eq 28 over the whole
        record, the stated 5 mm source; it sets ``duration``, ``discard``, ``auto_extend`` and
        ``start`` and may not be combined with them or with a sampled ``excitation``.
    settings : SimulationSettings, optional
        The other options (friction model, start, stroke, initial state, steady-state
        tolerance, method, scheme, memory, auto-extension ...); default
        :data:`DEFAULT_SETTINGS`.
    **options
        Any field of :class:`SimulationSettings` (e.g. ``friction_model="tanh"``), applied on
        top of ``settings``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        Bad input (names the argument).
    pneustudy.rig.RigError
        End stop, non-positive chamber volume or non-finite state, with the time.
    """
    if not isinstance(p, ParameterSet):
        raise TypeError(f"p: expected a ParameterSet, got {type(p).__name__}")
    if settings is None:
        settings = DEFAULT_SETTINGS
    elif not isinstance(settings, SimulationSettings):
        raise TypeError(f"settings: expected a SimulationSettings, got {type(settings).__name__}")
    st = settings.replace(**options)
    if _protocol.check_protocol(protocol) == "paper":
        p, st, duration = _paper_protocol(p, st, duration, excitation)
    if st.method not in ("fast", "reference"):
        raise ValueError(f"method: {st.method!r} is not allowed; allowed 'fast', 'reference'")
    tol = check_positive("tol", st.tol)
    discard = None if st.discard is None else check_nonneg("discard", st.discard, unit="s")
    x0 = check_range("initial_displacement", st.initial_displacement, -1, 1, unit="m")
    v0i = check_range("initial_velocity", st.initial_velocity, -100, 100, unit="m/s")
    model = RigModel.from_params(p, start=st.start, friction_on=st.friction_on, friction_model=st.friction_model,
                                 v_smooth=st.v_smooth, inlet_damping=st.inlet_damping, stroke=st.stroke)
    f, h, nper, nP, nsteps, bogie = _drive(p, freq_hz, duration, dt, excitation, st)
    u = _check_u(u, nsteps)
    extend = int(st.auto_extend) if (duration is None and bogie[0] == 0 and u is None) else 0
    if st.method == "fast":
        ts, Tk, summary, nsteps = _simulate_fast(model, h, nsteps, nper, nP, *bogie, u, x0, v0i, st.scheme,
                                                 st.memory, timeseries, extend, tol, discard)
        if extend > 0 and not summary["settled"]:
            # not settled after the extensions: run again for as long as the slowest mode of
            # the rig needs to decay (a lightly damped rig), if that is longer
            need = decay_duration(p, f)
            if need > summary["duration_s"] * (1 + 1e-9):
                h, nper, nP = time_grid(f, need, dt, steps_per_period=st.steps_per_period)
                ts, Tk, summary, nsteps = _simulate_fast(model, h, nper * nP, nper, nP, *bogie, u, x0, v0i,
                                                         st.scheme, st.memory, timeseries, 0, tol, discard)
        t = h * np.arange(nsteps + 1)
        xi, vi = _bogie(*bogie[:3], t, *bogie[3:])
    else:
        for attempt in range(extend + 1):
            ts, acc, scal, t, xi, vi = _simulate_reference(model, h, nsteps, nper, nP, *bogie, u, x0, v0i, st.scheme)
            summary, Tk = summarize(acc, scal, nper, h, tol, discard)
            if summary["settled"] or attempt == extend:
                break
            nP *= 2
            nsteps = nper * nP
    summary = _resolved(summary, p, h)
    head = {"freq_hz": f, "mass_kg": p.rig.payload, "pressure_bar": p.gas.pressure_abs / units.BAR,
            "eps2": p.geometry.eps2, "model": "nonlinear"}
    frame = _frame(model, ts, t, xi, vi) if timeseries else None
    return SimulationResult(frame, {**head, **summary}, model, Tk)


def _resolved(summary: dict[str, Any], p: ParameterSet, h: float) -> dict[str, Any]:
    """``summary``, flagged not settled (no T) when the step ``h`` does not resolve the rig's
    fastest undamped mode (``omega h`` above :data:`pneustudy.protocol.MAX_OMEGA_DT`): its T
    would be the step's artefact, however steady."""
    if unresolved_mode_hz(p, h) is None:
        return summary
    return {**summary, "settled": False, "status": "not settled"}


def _paper_protocol(p: ParameterSet, st: SimulationSettings, duration: float | None, excitation):
    """The set, settings and duration of the paper's protocol (:mod:`pneustudy.protocol`);
    refuses the options it sets."""
    given = [n for n, v, d in (("duration", duration, None), ("discard", st.discard, None),
                               ("auto_extend", st.auto_extend, AUTO_EXTEND), ("start", st.start, "balanced"))
             if v != d] + (["excitation"] if excitation is not None else [])
    if given:
        raise ValueError(f"{given[0]}: set by protocol 'paper' (1 s from rest, Eq 28 over the record, 5 mm); "
                         "allowed only with protocol 'steady'")
    o = _protocol.simulate_options("paper")
    st = st.replace(discard=o["discard"], auto_extend=o["auto_extend"], start=o["start"])
    return _protocol.paper_source(p), st, o["duration"]


def _drive(p: ParameterSet, freq_hz, duration, dt, excitation, st: SimulationSettings):
    """The time grid and the bogie's motion: ``(f, h, nper, nP, nsteps, (kind, amp, omega, xi_s, vi_s))``,
    ``kind`` 0 for the sine of the set's excitation at ``freq_hz``, 1 for a sampled record."""
    if excitation is None:
        f = p.excitation.frequency if freq_hz is None else freq_hz
        h, nper, nP = time_grid(f, duration, dt, steps_per_period=st.steps_per_period)
        f = float(f)
        return f, h, nper, nP, nper * nP, (0, p.excitation.amplitude_at(f), 2.0 * math.pi * f, None, None)
    xi_s, vi_s, h, nsteps = excitation_arrays(excitation, st.excitation_dt, dt, duration)
    f = math.nan if freq_hz is None else check_range("freq_hz", freq_hz, 0, 1e5, lo_open=True)
    if math.isfinite(f):
        if h > 1.0 / f / 20.0 * (1 + 1e-9):
            raise ValueError(f"dt: {h:g} s is out of range; allowed (0, {1 / f / 20:g}] s "
                             f"(a twentieth of the {f:g} Hz period)")
        nper = max(1, int(round(1.0 / (f * h))))
    else:
        nper = max(1, nsteps // 20)
    nP = max(1, nsteps // nper)
    return f, h, nper, nP, nsteps, (1, math.nan, math.nan, xi_s, vi_s)


def _check_u(u, nsteps: int):
    """The actuator force as a float array of one sample per step (or None)."""
    if u is None:
        return None
    u = np.asarray(u, dtype=float)
    if u.shape != (nsteps + 1,):
        raise ValueError(f"u: expected {nsteps + 1} samples (one per step), got shape {u.shape}")
    if not np.all(np.isfinite(u)):
        raise ValueError("u: all samples must be finite (found NaN or inf)")
    return u


def _frame(model: RigModel, ts: np.ndarray, t: np.ndarray, xi: np.ndarray, vi: np.ndarray):
    """The time series of a run as a DataFrame (``TS_COLUMNS``, and ``TS_MOUNT_COLUMNS`` with a mount)."""
    import pandas as pd

    cols = {"t": t, "Xi": xi, "X0": ts[0], "vi": vi, "v0": ts[1], "z": ts[2],
            "F_gas": ts[3], "F_rubber": ts[4], "F_friction": ts[5], "pressure_abs": ts[6]}
    if model.has_mount:
        cols.update({"q": ts[7], "vp": ts[8]})
    return pd.DataFrame(cols)


def _bogie(kind, amp, omega, t, xi_s, vi_s):
    if kind == 0:
        return amp * np.sin(omega * t), amp * omega * np.cos(omega * t)
    return xi_s, vi_s


def _simulate_reference(model, h, nsteps, nper, nP, kind, amp, omega, xi_s, vi_s, u, x0, v0i,
                        scheme):
    t = h * np.arange(nsteps + 1)
    xi, vi = _bogie(kind, amp, omega, t, xi_s, vi_s)
    w = step_weights(model.alpha, nsteps + 1, scheme)
    ts, status, step = run_reference(model, h, nsteps, w, xi, vi, u, xi[0] + x0, v0i)
    if status != 0:
        raise rig_error(status, step, h)
    acc, scal = _accumulate(ts, xi, vi, nper, nP)
    return ts, acc, scal, t, xi, vi


def _simulate_fast(model, h, nsteps, nper, nP, kind, amp, omega, xi_s, vi_s, u, x0, v0i, scheme,
                   memory, timeseries, extend, tol, discard):
    """The compiled kernel; an unsettled run is continued (not restarted) up to ``extend``
    doublings of its periods. Returns (ts, T_blocks, summary, nsteps)."""
    from .. import _kernel  # numba: compiling/loading the kernels costs seconds, only when running

    w_ex = exact_weights(model.alpha, memory, scheme)
    # the exponential sum must hold for the longest run the extension may reach
    r, d, _ = soe_tail(model.alpha, memory, nsteps << extend, scheme)
    r, d = np.ascontiguousarray(r), np.ascontiguousarray(d)
    rows = 9 if model.has_mount else 7
    ts = np.zeros((rows, nsteps + 1 if timeseries else 0))
    acc = np.zeros((6, nP << extend))
    scal = np.zeros(3)
    state = np.zeros(_kernel.state_size(memory, r.size))
    empty = np.zeros(0)
    prm = pack_rig(model)
    X0init = (0.0 if kind == 0 else float(xi_s[0])) + x0
    i0 = 0
    for attempt in range(extend + 1):
        status, step = _kernel.run(
            prm, h, i0, nsteps, kind, 0.0 if kind else amp, 0.0 if kind else omega,
            empty if kind == 0 else xi_s, empty if kind == 0 else vi_s,
            empty if u is None else u, w_ex, r, d, X0init, v0i, nper, nP, bool(timeseries), ts,
            acc, scal, state)
        if status != 0:
            raise rig_error(status, step, h)
        if not model.has_mount:
            acc[4, :nP], acc[5, :nP] = acc[2, :nP], acc[0, :nP]
        summary, Tk = summarize(acc[:, :nP], scal, nper, h, tol, discard)
        if summary["settled"] or attempt == extend:
            break
        i0, nP = nsteps, 2 * nP
        nsteps = nper * nP
        if timeseries:
            grown = np.zeros((rows, nsteps + 1))
            grown[:, : i0 + 1] = ts
            ts = grown
    return ts, Tk, summary, nsteps


def _accumulate(ts: np.ndarray, xi: np.ndarray, vi: np.ndarray, nper: int,
                nP: int) -> tuple[np.ndarray, np.ndarray]:
    v0 = ts[1, : nper * nP].reshape(nP, nper)
    vb = vi[: nper * nP].reshape(nP, nper)
    vp = ts[8, : nper * nP].reshape(nP, nper) if ts.shape[0] > 8 else v0
    acc = np.stack([(v0**2).sum(1), (vb**2).sum(1), np.abs(v0).max(1), np.abs(vb).max(1), np.abs(vp).max(1),
                    (vp**2).sum(1)])
    scal = np.array([np.abs(ts[2]).max(), ts[6].max(), ts[6].min()])
    return acc, scal

# --------------------------------------------------------------------------------------------
# sweeps