"""Time-domain simulation of the nonlinear rig (Eq 18-25) and transmissibility sweeps (Eq 28).

* :func:`simulate` - one run: a tidy time-series DataFrame and a summary (Eq 28 ``T`` over a
  steady-state window, peak velocities and pressure, stroke used).
* :func:`sweep` - the product of frequencies, payloads, pressures, eps2 and parameter
  overrides, one summary row per run, on both cores, with a progress bar; any
  :class:`concurrent.futures.Executor` (a process pool, a dask cluster) can run it.
* :class:`RigStepper` - the same integrator one step at a time, for closed-loop simulation
  with a controller written in Python.

The model is :mod:`pneustudy.rig` (its docstring states the coordinates, Eq 21 as read,
friction and the start modes).

Numerical method
----------------
Fixed step ``h``. Mechanics: the trapezoidal rule (Moreau-Jean time stepping with
``theta = 1/2``) on the smooth forces,
``X_{n+1} = X_n + h (v_n + v_{n+1})/2`` and
``m (v_{n+1} - v_n) = h (F_n + F_{n+1})/2 + h F_c + h u_n``,
solved for ``v_{n+1}`` (the gas force is nonlinear) by one evaluation of the spring forces
at the linearly extrapolated velocity ``2 v_n - v_{n-1}`` and one Newton correction, the
smooth force updated to first order in it. The residual is linear in ``v`` up to the term
``h/2 S(z)`` with ``dz = h/2 dv``, so the error of that single correction is at most
``(h/2)^3 |S''| dv^2 / (2 G')``; it is bounded with the curvature ``S''`` of the gas and
rubber forces at every step and the step is accepted only if ten times that bound is below
``1e-9 (|v| + 1 mm/s)``; otherwise (and at a stick/slip decision closer to its threshold
than the bound, across the rubber's activation kink, and always for the tanh friction) the
safeguarded Newton iteration to ``1e-6 (|v| + 1 mm/s)`` is used. Measured: with the full
history the fast kernel reproduces the reference's velocities to 1e-11 (a test checks
1e-8). The stiff implicit part of the fractional term (``n b h^-a w_0 z_{n+1}``, about 1e9 N/m at
``h = 1e-4`` s for the baseline ``a = 1.45``) is inside that implicit solve, the history is
explicit. Friction is the impulse ``h F_c`` of the step, set-valued for Coulomb friction:
if the other forces can be balanced with ``|F_c| <= 2 f m0 g`` at zero sliding velocity the
platform sticks (its velocity is exactly 0, or exactly the bogie's for relative friction),
otherwise it slides with ``F_c = -2 f m0 g sign(v)`` (an implicit, Moreau-type treatment:
no event detection, no chattering). ``friction_model="tanh"`` uses the smoothed force
implicitly instead.

Compliant mount (``rig.mount_stiffness > 0``, see :mod:`pneustudy.rig`): the payload's
equation is linear, so its trapezoidal step is eliminated exactly: the new relative
velocity ``r = v_p - v`` is affine in the platform's new velocity, and the mount's impulse on
the platform becomes an affine term ``c1 - dm v_{n+1}`` of the same scalar Newton solve
(``dm > 0`` keeps it increasing, and the stick test of the friction includes the mount
force). Same order and stability as the rigid scheme. The compiled loop serves both
(the mount's terms are zero for a rigid mount, one predictable branch per step); the
reference (:mod:`pneustudy._reference`) follows the same equations.

Fractional term ``D^a z`` (Eq 13): the second-order *weighted shifted Grunwald-Letnikov*
formula (Tian, Zhou and Deng 2015) with shifts (0, -1),
``D^a z(t_n) ~ h^-a sum_j w'_j z_{n-j}``, ``w'_j = (1 + a/2) g_j - (a/2) g_{j-1}`` where
``g_j`` are the GL weights of Eq 13 (recurrence ``g_0 = 1``, ``g_j = g_{j-1}(1 - (a+1)/j)``,
identical to :func:`pneustudy.fractional.gl_weights`). Plain first-order GL is available as
``scheme="gl"``: it shifts the phase of the rubber force by ``a omega h / 2`` and needs ten
times smaller steps for the same T accuracy (measured, see the tests). Both schemes are
order 2 / order 1 in ``h`` for smooth ``z``; the trapezoidal mechanics is order 2 and
A-stable; friction switching is order 1 at each stick/slip transition.

The history ``sum_{j>=1} w'_j z_{n+1-j}`` is split into ``K`` exact terms (default 32, the
last ``K`` samples in a ring) and a tail ``j > K`` in which the weights are replaced by a sum
of ``L`` decaying exponentials ``w'_j ~ sum_l c_l r_l^j``, each updated recursively
(``y_l <- r_l y_l + z_{n-K}``): constant cost and memory per step. The exponentials come
from the exact integral ``g_j = -sin(pi a)/pi int_0^inf e^{-(j-a)s} (1-e^{-s})^a ds``
(a Beta integral, valid for ``j > a``), discretised by the trapezoidal rule in ``log s``
with spacing 0.8 over the rates that matter for ``K < j <= N`` (``N`` the number of steps,
times ``2^auto_extend`` when an unsettled run may be continued): about 25-32 terms. Error bound: the relative error of every tail weight is below
``weight_tol`` (computed and checked for each (a, K, N), typically 1e-3), so the error of
the history is at most ``weight_tol * sum_{j>K} |w'_j| * max|z|`` <= about 2e-6 max|z| for
``a = 1.45``, ``K = 32``, i.e. below 1e-4 of the rubber's fractional force at the
simulated frequencies. Measured: T within 0.01 % of the full-memory reference
(:mod:`pneustudy._reference`) on the 125 runs of Simulation 3.

The kernel is compiled by numba (``cache=True``: 2-3 s once per machine, about 0.1 s to load
afterwards) and releases the GIL, so :func:`sweep` runs on threads without copying data.

Time grid
---------
For a sine of frequency ``f``: ``h = 1/(f N)`` with an integer number ``N`` of steps per
period, ``N = max(STEPS_PER_PERIOD, ceil(1/(f DT_MAX)))`` (``STEPS_PER_PERIOD = 100``,
``DT_MAX = 1 ms`` so that the rig's own 3-10 Hz dynamics stay resolved at low ``f``);
halving that step changes T by less than 0.5 % at 3, 7, 10, 40 and 100 Hz (a test checks
it). A given ``dt`` is rounded to the nearest whole fraction of the period and must not
exceed a twentieth of it. Duration: 1 s as in the paper, but at least ``MIN_PERIODS = 20``
periods, rounded up to whole periods.

Steady-state window (Eq 28)
---------------------------
``T = RMS(X0') / RMS(Xi')`` over whole periods. The RMS of each period is computed; the
window starts at the first period after which every period-to-period change of the
per-period T is below ``tol`` (relative, default 1e-3) and runs to the end. With a compliant
mount the payload's per-period RMS velocity ratio must have settled too (its lightly damped
mount mode can ring longer than the platform's transient), so the window starts at the later
of the two. If fewer than
``MIN_WINDOW = 3`` periods qualify the run is flagged ``settled = False`` and the last
``MIN_WINDOW`` periods (or the last half of the run, if longer) are used, and its summary's
``status`` is ``'not settled'``: :func:`sweep` then reports no T for it (NaN). ``discard=t``
overrides the automatic choice (seconds, rounded up to whole periods; the window is then the
one asked for and ``status`` is ``'ok'``). The active closed loop
(:func:`pneustudy.active.closed_loop`) uses the same window test and the same decay rule.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import Executor
from dataclasses import dataclass, field
from itertools import product
from typing import Any, Iterable, Literal, Mapping, Sequence

import numpy as np

from . import params as _params, protocol as _protocol, units
from ._batch import baseline as _baseline_set, linear_rows, run_chunk
from ._executor import execute
from ._grid import (  # noqa: F401  (MIN_WINDOW, STATUS, SOE_DX: re-exported names)
                    AUTO_EXTEND, DT_MAX, MEMORY, MIN_PERIODS, MIN_WINDOW, STATUS, STEPS_PER_PERIOD, decay_duration,
                    rig_error, steady_window, summarize, time_grid)
from ._packing import pack_rig
from ._reference import run_reference
from ._stepper import RigStepper
from ._validate import check_nonneg, check_positive, check_range
from .fractional import SOE_DX, exact_weights, soe_tail, step_weights
from .params import ParameterSet
from .rig import RigModel

__all__ = ["simulate", "sweep", "RigStepper", "SimulationResult", "SimulationSettings", "DEFAULT_SETTINGS",
           "step_weights", "soe_tail",
           "steady_window", "time_grid", "warm_up", "STEPS_PER_PERIOD", "DT_MAX", "MIN_PERIODS",
           "SUMMARY_COLUMNS", "SWEEP_COLUMNS", "TS_COLUMNS", "TS_MOUNT_COLUMNS"]

TS_COLUMNS = ["t", "Xi", "X0", "vi", "v0", "z", "F_gas", "F_rubber", "F_friction", "pressure_abs"]
#: Extra time-series columns with a compliant mount: mount deflection (m) and payload velocity (m/s).
TS_MOUNT_COLUMNS = ["q", "vp"]
SUMMARY_COLUMNS = ["v_source_peak_mps", "v_platform_peak_mps", "v_payload_peak_mps", "v_source_rms_mps",
                   "v_platform_rms_mps", "pressure_peak_bar", "pressure_min_bar", "stroke_mm",
                   "settled", "window_start_s", "window_end_s", "duration_s", "dt_s", "status"]
SWEEP_COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "eps2", "model", "T_pct"] + SUMMARY_COLUMNS


@dataclass
class SimulationResult:
    """Output of :func:`simulate`.

    Attributes
    ----------
    timeseries : pandas.DataFrame
        Columns ``t`` (s), ``Xi``, ``X0`` (m), ``vi``, ``v0`` (m/s), ``z`` (m), ``F_gas``,
        ``F_rubber`` (elastic + fractional), ``F_friction`` (N, all ``n`` springs), and
        ``pressure_abs`` (Pa); with a compliant mount also ``q`` (m, payload relative to the
        platform from the unloaded mount) and ``vp`` (m/s, payload velocity).
    summary : dict
        ``T_pct`` (Eq 28 over the window, platform velocity: the sensor) and
        :data:`SUMMARY_COLUMNS` (velocities over the window, pressure and stroke over the
        whole run; ``v_payload_peak_mps`` equals ``v_platform_peak_mps`` for a rigid mount),
        plus the operating point.
    model : RigModel
    T_periods : numpy.ndarray
        Transmissibility of each period (or block), to see the transient.
    """

    timeseries: Any
    summary: dict[str, Any]
    model: RigModel
    T_periods: np.ndarray = field(repr=False)

    def summary_frame(self):
        """The summary as a one-row :class:`pandas.DataFrame`."""
        import pandas as pd

        return pd.DataFrame([self.summary])


def _excitation_arrays(excitation: Any, excitation_dt: float | None, dt: float | None,
                       duration: float | None) -> tuple[np.ndarray, np.ndarray, float, int]:
    try:
        xs = np.asarray(excitation, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("excitation: expected a 1-D array of bogie displacements (m)") from None
    if xs.ndim != 1 or xs.size < 3:
        raise ValueError(f"excitation: expected a 1-D array of at least 3 samples, got shape {xs.shape}")
    if not np.all(np.isfinite(xs)):
        bad = int(np.nonzero(~np.isfinite(xs))[0][0])
        raise ValueError(f"excitation: sample {bad} is {xs[bad]!r}; all samples must be finite")
    if excitation_dt is None:
        raise ValueError("excitation_dt: required with a sampled excitation (sample spacing in s)")
    es = check_positive("excitation_dt", excitation_dt, unit="s")
    t_s = es * np.arange(xs.size)
    h = es if dt is None else check_positive("dt", dt, unit="s")
    T_end = t_s[-1] if duration is None else min(check_positive("duration", duration, unit="s"), t_s[-1])
    nsteps = int(math.floor(T_end / h + 1e-9))
    if nsteps < 2:
        raise ValueError(f"duration: {T_end:g} s gives fewer than 2 steps of {h:g} s")
    t = h * np.arange(nsteps + 1)
    xi = xs if (dt is None and nsteps + 1 == xs.size) else np.interp(t, t_s, xs)
    xi = xi[: nsteps + 1]
    vi = np.gradient(xi, h)
    return np.ascontiguousarray(xi), np.ascontiguousarray(vi), h, nsteps


@dataclass(frozen=True)
class SimulationSettings:
    """The rarely changed options of :func:`simulate`, frozen; :data:`DEFAULT_SETTINGS` holds the defaults.

    ``simulate(p, f, settings=s, **options)`` runs with ``s`` (default
    :data:`DEFAULT_SETTINGS`) with any of these fields given as keywords applied on top
    (``s.replace(**options)``), so calls written with the old keywords work unchanged.

    Parameters
    ----------
    excitation_dt : float, optional
        Spacing (s) of a sampled ``excitation``.
    start, friction_on, friction_model, v_smooth, inlet_damping, stroke
        See :meth:`pneustudy.rig.RigModel.from_params`.
    initial_displacement, initial_velocity : float
        ``z(0)`` (m) and ``X0'(0)`` (m/s); default at rest in equilibrium.
    discard : float, optional
        Seconds of transient to drop (rounded up to whole periods); default automatic.
    tol : float
        Period-to-period relative change of T that counts as steady (default 1e-3).
    steps_per_period : int, optional
        Override of the default step choice (``>= 20``).
    method : {'fast', 'reference'}
        Compiled kernel with the exponential-sum history (default) or the plain numpy
        full-memory reference (slow: O(N^2)).
    scheme : {'wsgd', 'gl'}
        Discrete fractional derivative: second-order weighted shifted GL or first-order GL.
    memory : int
        Exact history terms ``K`` of the fast method.
    auto_extend : int
        With the automatic duration, a run that has not settled is continued to twice the
        periods, at most this many times (default 3, i.e. up to 8x); 0 disables. The
        continued run is the longer run itself (same state, same history; the exponential
        sum is fitted for the longest possible run from the start). A run (fast method) still
        not settled after the extensions is run again, from the start, for as long as the
        rig's slowest mode needs to decay (``pneustudy._grid.decay_duration``: 7 e-folds of
        the linearised rig's slowest mode plus the default duration, at most 300 s), when
        that is longer; runs that settle are not affected.

    Examples
    --------
    >>> from pneustudy import simulate
    >>> s = simulate.SimulationSettings(friction_model="tanh", tol=1e-4)
    >>> s.replace(tol=1e-3).tol
    0.001
    """

    excitation_dt: float | None = None
    start: Literal["balanced", "settle"] = "balanced"
    friction_on: Literal["absolute", "relative"] = "absolute"
    friction_model: Literal["coulomb", "tanh"] = "coulomb"
    v_smooth: float = 1e-3
    inlet_damping: float = 0.0
    stroke: float | None = None
    initial_displacement: float = 0.0
    initial_velocity: float = 0.0
    discard: float | None = None
    tol: float = 1e-3
    steps_per_period: int | None = None
    method: Literal["fast", "reference"] = "fast"
    scheme: Literal["wsgd", "gl"] = "wsgd"
    memory: int = MEMORY
    auto_extend: int = AUTO_EXTEND

    def replace(self, **options: Any) -> "SimulationSettings":
        """A copy with ``options`` changed; an unknown name raises TypeError listing the fields.

        Parameters
        ----------
        **options
            Field values.
        """
        from dataclasses import fields, replace

        names = [f.name for f in fields(self)]
        bad = [k for k in options if k not in names]
        if bad:
            raise TypeError(f"simulate() got an unexpected keyword argument {bad[0]!r}; "
                            f"allowed: {', '.join(names)} (SimulationSettings) or the keywords of simulate")
        return replace(self, **options) if options else self


#: Most steps one task of :func:`sweep` runs by default, counting the auto-extension: a
#: fraction of a second of compiled work, what a Ctrl-C waits for.
CHUNK_STEPS = 1_000_000

#: The defaults of :class:`SimulationSettings`.
DEFAULT_SETTINGS = SimulationSettings()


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
    excitation_dt, start, friction_on, friction_model = st.excitation_dt, st.start, st.friction_on, st.friction_model
    v_smooth, inlet_damping, stroke = st.v_smooth, st.inlet_damping, st.stroke
    initial_displacement, initial_velocity, discard, tol = (st.initial_displacement, st.initial_velocity,
                                                            st.discard, st.tol)
    steps_per_period, method, scheme, memory, auto_extend = (st.steps_per_period, st.method, st.scheme,
                                                             st.memory, st.auto_extend)
    if _protocol.check_protocol(protocol) == "paper":
        given = [n for n, v, d in (("duration", duration, None), ("discard", discard, None),
                                   ("auto_extend", auto_extend, AUTO_EXTEND), ("start", start, "balanced"))
                 if v != d] + (["excitation"] if excitation is not None else [])
        if given:
            raise ValueError(f"{given[0]}: set by protocol 'paper' (1 s from rest, Eq 28 over the record, 5 mm); "
                             "allowed only with protocol 'steady'")
        o = _protocol.simulate_options("paper")
        duration, discard, auto_extend, start = o["duration"], o["discard"], o["auto_extend"], o["start"]
        p = _protocol.paper_source(p)
    if method not in ("fast", "reference"):
        raise ValueError(f"method: {method!r} is not allowed; allowed 'fast', 'reference'")
    tol = check_positive("tol", tol)
    if discard is not None:
        discard = check_nonneg("discard", discard, unit="s")
    x0 = check_range("initial_displacement", initial_displacement, -1, 1, unit="m")
    v0i = check_range("initial_velocity", initial_velocity, -100, 100, unit="m/s")
    model = RigModel.from_params(p, start=start, friction_on=friction_on, friction_model=friction_model,
                                 v_smooth=v_smooth, inlet_damping=inlet_damping, stroke=stroke)
    if excitation is None:
        f = p.excitation.frequency if freq_hz is None else freq_hz
        h, nper, nP = time_grid(f, duration, dt, steps_per_period=steps_per_period)
        f = float(f)
        nsteps = nper * nP
        amp = p.excitation.amplitude_at(f)
        omega = 2.0 * math.pi * f
        kind, xi_s, vi_s = 0, None, None
    else:
        xi_s, vi_s, h, nsteps = _excitation_arrays(excitation, excitation_dt, dt, duration)
        f = math.nan if freq_hz is None else check_range("freq_hz", freq_hz, 0, 1e5, lo_open=True)
        if math.isfinite(f):
            if h > 1.0 / f / 20.0 * (1 + 1e-9):
                raise ValueError(f"dt: {h:g} s is out of range; allowed (0, {1 / f / 20:g}] s "
                                 f"(a twentieth of the {f:g} Hz period)")
            nper = max(1, int(round(1.0 / (f * h))))
        else:
            nper = max(1, nsteps // 20)
        nP = max(1, nsteps // nper)
        amp, omega, kind = math.nan, math.nan, 1
    if u is not None:
        u = np.asarray(u, dtype=float)
        if u.shape != (nsteps + 1,):
            raise ValueError(f"u: expected {nsteps + 1} samples (one per step), got shape {u.shape}")
        if not np.all(np.isfinite(u)):
            raise ValueError("u: all samples must be finite (found NaN or inf)")
    extend = int(auto_extend) if (duration is None and kind == 0 and u is None) else 0
    if method == "fast":
        ts, acc, scal, Tk, summary, nsteps = _simulate_fast(
            model, h, nsteps, nper, nP, kind, amp, omega, xi_s, vi_s, u, x0, v0i, scheme,
            memory, timeseries, extend, tol, discard)
        if extend > 0 and not summary["settled"]:
            # not settled after the extensions: run again for as long as the slowest mode of
            # the rig needs to decay (a lightly damped rig), if that is longer
            need = decay_duration(p, f)
            if need > summary["duration_s"] * (1 + 1e-9):
                h, nper, nP = time_grid(f, need, dt, steps_per_period=steps_per_period)
                ts, acc, scal, Tk, summary, nsteps = _simulate_fast(
                    model, h, nper * nP, nper, nP, kind, amp, omega, xi_s, vi_s, u, x0, v0i, scheme,
                    memory, timeseries, 0, tol, discard)
        t = h * np.arange(nsteps + 1)
        xi, vi = _bogie(kind, amp, omega, t, xi_s, vi_s)
    else:
        for attempt in range(extend + 1):
            ts, acc, scal, t, xi, vi = _simulate_reference(
                model, h, nsteps, nper, nP, kind, amp, omega, xi_s, vi_s, u, x0, v0i, scheme)
            summary, Tk = summarize(acc, scal, nper, h, tol, discard)
            if summary["settled"] or attempt == extend:
                break
            nP *= 2
            nsteps = nper * nP
    geom = p.geometry
    head = {"freq_hz": f, "mass_kg": p.rig.payload, "pressure_bar": p.gas.pressure_abs / units.BAR,
            "eps2": geom.eps2, "model": "nonlinear"}
    summary = {**head, **summary}
    frame = None
    if timeseries:
        import pandas as pd

        cols = {"t": t, "Xi": xi, "X0": ts[0], "vi": vi, "v0": ts[1], "z": ts[2],
                "F_gas": ts[3], "F_rubber": ts[4], "F_friction": ts[5], "pressure_abs": ts[6]}
        if model.has_mount:
            cols.update({"q": ts[7], "vp": ts[8]})
        frame = pd.DataFrame(cols)
    return SimulationResult(frame, summary, model, Tk)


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
    doublings of its periods. Returns (ts, acc, scal, T_blocks, summary, nsteps)."""
    from . import _kernel  # numba: compiling/loading the kernels costs seconds, only when running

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
    return ts, acc[:, :nP], scal, Tk, summary, nsteps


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
# --------------------------------------------------------------------------------------------

def warm_up() -> float:
    """Import pandas and load (or compile, the first time on a machine) the numba kernels.

    Runs a tiny batch so that later calls start at full speed; ``sweep`` does this on its
    own, call it to keep the one-off cost out of a timing.

    Returns
    -------
    float
        Seconds it took.
    """
    t0 = time.perf_counter()
    import pandas  # noqa: F401  (start-up: every sweep and simulate builds a DataFrame)

    p = _baseline_set()
    run_chunk([(p, 50.0, {})], {"duration": 0.02, "auto_extend": 0})
    return time.perf_counter() - t0

def _variants(overrides: Mapping[str, Sequence[float]] | Sequence[Mapping[str, float]] | None
              ) -> list[dict[str, float]]:
    if overrides is None:
        return [{}]
    if isinstance(overrides, Mapping):
        keys = list(overrides)
        vals = []
        for k in keys:
            v = overrides[k]
            v = [v] if np.isscalar(v) else list(v)
            if not v:
                raise ValueError(f"overrides: {k!r} has no values; the sweep would be empty")
            vals.append(v)
        return [dict(zip(keys, combo)) for combo in product(*vals)]
    out = [dict(o) for o in overrides]
    if not out:
        raise ValueError("overrides: empty list; the sweep would be empty")
    return out


def _axis(name: str, values: Any) -> list[float | None]:
    if values is None:
        return [None]
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a scalar or 1-D sequence, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name}: empty; the sweep needs at least one value")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: all values must be finite (found NaN or inf)")
    return [float(x) for x in arr]


def sweep(freq_hz: Iterable[float] | float | None = None, mass_kg: Iterable[float] | float | None = None,
          pressure_bar: Iterable[float] | float | None = None, eps2: Iterable[float] | float | None = None,
          overrides: Mapping[str, Sequence[float]] | Sequence[Mapping[str, float]] | None = None,
          params: ParameterSet | str | None = None, duration: float | None = None, *,
          model: Literal["nonlinear", "linear"] = "nonlinear", progress: bool = True,
          executor: Executor | None = None, n_jobs: int = 2, chunk_size: int | None = None,
          on_error: Literal["raise", "flag", "keep"] = "flag", protocol: Literal["steady", "paper"] = "steady",
          settings: SimulationSettings | None = None, **options: Any):
    """Transmissibility (Eq 28) over the product of operating points, one row per run.

    Parameters
    ----------
    freq_hz, mass_kg, pressure_bar, eps2 : float or sequence, optional
        Axes of the product (Hz, kg payload, bar ABSOLUTE, eps2); ``None`` keeps the value of
        ``params``. An empty axis raises ``ValueError``.
    overrides : mapping or sequence of mappings, optional
        ``{"rubber.b": [10, 50]}`` adds axes of parameter values (SI, ``section.field``);
        a list of dicts adds one variant per dict (e.g. Monte Carlo samples). Each key becomes
        a column.
    params : ParameterSet or str
        Base set (default :data:`pneustudy.params.DEFAULT_SET`).
    duration : float, optional
        As in :func:`simulate` (default ``max(1 s, 20 periods)``).
    protocol : {'steady', 'paper'}
        ``paper``: every run as the paper ran its simulations (:mod:`pneustudy.protocol`: from
        rest, 1 s, Eq 28 over the whole record, 5 mm source); sets ``duration`` and the options
        ``discard`` and ``start`` (giving them too raises). With ``model='linear'`` T is the
        linear rig's exact 1 s record and the peak-velocity columns are NaN.
    model : {'nonlinear', 'linear'}
        Time-domain simulation, or the linearised rig's exact frequency response
        (:func:`pneustudy.linear.transmissibility`; summary columns derived from T, NaN where
        they do not apply).
    progress : bool
        ``tqdm`` bar on stderr; silent when stderr is not a terminal.
    executor : concurrent.futures.Executor, optional
        Runs chunks of runs by ``executor.submit``. Default: a thread pool of ``n_jobs``
        threads (the compiled kernel releases the GIL, so threads use both cores without
        copying). For a cluster, pass dask's ``Client(...).get_executor()``: the chunks and
        the :class:`~pneustudy.params.ParameterSet` objects pickle, and each worker compiles
        or loads the numba cache once. A ``ProcessPoolExecutor`` works the same way.
    n_jobs : int
        Threads of the default executor (default 2, both cores of this machine).
    chunk_size : int, optional
        Runs per task (default: about four tasks per job).
    on_error : {'flag', 'raise', 'keep'}
        ``keep``: as ``flag``, but a run that does not settle keeps the T of its last periods
        (its ``status`` still says ``'not settled'``), for callers that judge steadiness
        themselves (the Sobol analysis counts such runs). ``flag`` (default): every point gives a row; a run that hits an end stop (or another
        guard of the rig) or does not settle (automatic window only: no steady window even
        after the extensions) has ``T_pct = NaN``, its ``status`` (``'end stop'``,
        ``'not settled'``, ``'failed'``; ``'ok'`` otherwise) and a message in an ``error``
        column (present when some point is not ``ok``). ``raise``: such a run raises,
        :class:`~pneustudy.rig.RigError` for a guard, :class:`RuntimeError` when not settled.
    settings : SimulationSettings, optional
        As in :func:`simulate`: the fields that differ from :data:`DEFAULT_SETTINGS` apply to
        every run (a sweep refuses the per-run ones: ``excitation_dt``, the initial state,
        ``method``).
    **options
        ``dt``, ``steps_per_period``, ``tol``, ``discard``, ``start``, ``friction_on``,
        ``friction_model``, ``v_smooth``, ``inlet_damping``, ``stroke``, ``scheme``,
        ``memory``, ``auto_extend`` as in :func:`simulate`, applied on top of ``settings``.

    Returns
    -------
    pandas.DataFrame
        :data:`SWEEP_COLUMNS` (plus override columns, and ``error`` as above), one row per run
        in the order of the product: frequency outermost, then mass, pressure, eps2, overrides.

    Examples
    --------
    >>> df = sweep([20, 40], [10], [1.2], progress=False)   # doctest: +SKIP
    """
    import pandas as pd

    allowed = {"dt", "steps_per_period", "tol", "discard", "start", "friction_on", "friction_model",
               "v_smooth", "inlet_damping", "stroke", "scheme", "memory", "auto_extend"}
    if settings is not None:
        if not isinstance(settings, SimulationSettings):
            raise TypeError(f"settings: expected a SimulationSettings, got {type(settings).__name__}")
        from dataclasses import fields as _fields

        changed = {f.name: getattr(settings, f.name) for f in _fields(settings)
                   if getattr(settings, f.name) != getattr(DEFAULT_SETTINGS, f.name)}
        options = {**changed, **options}
    unknown = set(options) - allowed
    if unknown:
        raise ValueError(f"options: unknown keyword {sorted(unknown)[0]!r}; allowed: {', '.join(sorted(allowed))}")
    if model not in ("nonlinear", "linear"):
        raise ValueError(f"model: {model!r} is not allowed; allowed 'nonlinear', 'linear'")
    if on_error not in ("raise", "flag", "keep"):
        raise ValueError(f"on_error: {on_error!r} is not allowed; allowed 'raise', 'flag', 'keep'")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer)) or n_jobs < 1:
        raise ValueError(f"n_jobs: expected an integer >= 1, got {n_jobs!r}")
    if duration is not None:
        check_positive("duration", duration, unit="s")
    if params is None or isinstance(params, str):
        base = _params.load(params)
    elif isinstance(params, ParameterSet):
        base = params
    else:
        raise TypeError(f"params: expected a ParameterSet or a set name, got {type(params).__name__}")
    if _protocol.check_protocol(protocol) == "paper":
        clash = [k for k in ("discard", "auto_extend", "start") if k in options]
        if duration is not None or clash:
            raise ValueError(f"{'duration' if duration is not None else clash[0]}: set by protocol 'paper' "
                             "(1 s from rest, Eq 28 over the record, 5 mm); allowed only with protocol 'steady'")
        o = _protocol.simulate_options("paper")
        duration = o["duration"]
        options = {**options, "discard": o["discard"], "start": o["start"]}
        base = _protocol.paper_source(base)
    fs = _axis("freq_hz", freq_hz)
    fs = [base.excitation.frequency if f is None else f for f in fs]
    for f in fs:
        check_range("freq_hz", f, 0, 1e5, lo_open=True, unit="Hz")
    ms, ps, es = _axis("mass_kg", mass_kg), _axis("pressure_bar", pressure_bar), _axis("eps2", eps2)
    variants = _variants(overrides)
    specs: list[tuple[ParameterSet, float, dict]] = []
    cache: dict[tuple, ParameterSet] = {}
    for f, m, pr, e, var in product(fs, ms, ps, es, variants):
        key = (m, pr, e, tuple(sorted(var.items())))
        pp = cache.get(key)
        if pp is None:
            pp = base.operating_point(mass_kg=m, pressure_bar=pr, eps2=e)
            if var:
                pp = pp.with_values(var, note="sweep override")
            cache[key] = pp
        specs.append((pp, f, dict(var)))
    opts = {"duration": duration, "on_error": on_error, **options}
    if model == "nonlinear":  # validate the grid of every frequency before any work
        for f in sorted(set(fs)):
            time_grid(f, duration, options.get("dt"), steps_per_period=options.get("steps_per_period"))
    R = len(specs)
    if model == "linear":
        rows = linear_rows(specs)
        if protocol == "paper":  # the linear rig's exact 1 s record; peaks are not defined by it
            for r, (pp, f, _) in zip(rows, specs):
                T = float(_protocol.transmissibility(pp, [f], protocol="paper")[0])
                r.update({"T_pct": 100.0 * T, "v_platform_rms_mps": T * r["v_source_rms_mps"],
                          "v_platform_peak_mps": math.nan, "v_payload_peak_mps": math.nan})
    else:
        # longest runs first (their steps, before any extension), so that the last tasks to
        # finish are short ones and the workers end together; rows go back to product order
        steps = {f: math.prod(time_grid(f, duration, options.get("dt"),
                                        steps_per_period=options.get("steps_per_period"))[1:])
                 for f in set(fs)}
        if chunk_size is None:
            # a quarter of each worker's share, and at most CHUNK_STEPS steps a chunk counting
            # the auto-extension: a compiled chunk cannot be interrupted, so Ctrl-C waits for
            # the running ones to finish
            ext = int(options.get("auto_extend", AUTO_EXTEND)) if duration is None else 0
            mean_steps = (sum(steps[sp[1]] for sp in specs) / max(R, 1)) * (1 << max(ext, 0))
            chunk_size = max(1, min(math.ceil(R / (4 * max(n_jobs, 1))), int(CHUNK_STEPS // max(mean_steps, 1))))
        order = sorted(range(R), key=lambda i: -steps[specs[i][1]])
        chunks = [[specs[j] for j in order[i:i + chunk_size]] for i in range(0, R, chunk_size)]
        done = execute(chunks, opts, executor, n_jobs, progress, R)
        rows = [None] * R
        for j, row in zip(order, done):
            rows[j] = row
    df = pd.DataFrame(rows)
    cols = SWEEP_COLUMNS[:5] + [k for k in (variants[0] if variants else {})] + SWEEP_COLUMNS[5:]
    if on_error == "flag" and "error" in df.columns and (df["status"] != "ok").any():
        df["error"] = df["error"].fillna("")
        cols = cols + ["error"]
    for c in cols:
        if c not in df.columns:
            df[c] = math.nan
    return df[cols]
