"""Time grid, steady-state window, run summary and status messages of the rig simulator; private.

Shared by :func:`pneustudy.simulate.simulate`, the batch runner (:mod:`pneustudy._batch`) and
:class:`pneustudy.simulate.RigStepper`; the method is described in :mod:`pneustudy.simulate`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import units
from ._validate import check_positive, check_range
from .rig import RigError

STEPS_PER_PERIOD = 100
#: Largest default step (s): resolves the rig's own dynamics at low excitation frequency.
DT_MAX = 1e-3
#: Default duration is ``max(1 s, MIN_PERIODS / f)``.
MIN_PERIODS = 20
#: With an automatic duration, unsettled runs are continued (from their state, not from
#: scratch) to 2x, 4x ... up to 2^AUTO_EXTEND x the periods.
AUTO_EXTEND = 3
#: Fewest periods in a steady-state window.
MIN_WINDOW = 3
#: Exact history terms of the fast method.
MEMORY = 32

#: Kernel status codes and what they mean.
STATUS = {1: "end stop: floating height reached its lower limit",
           2: "end stop: floating height reached its upper limit",
           3: "chamber volume non-positive", 4: "non-finite state",
           5: "implicit step did not converge"}


#: e-folds of the slowest linear mode a run must cover before its steady window, when the
#: automatic duration with its extensions (``AUTO_EXTEND``) has not settled (see :func:`decay_duration`).
DECAY_EFOLDS = 7.0
#: Longest automatic duration (s) :func:`decay_duration` asks for.
MAX_AUTO_DURATION = 300.0


def transient_time(p) -> float:
    """Seconds the linearised rig's slowest mode needs to decay by :data:`DECAY_EFOLDS` e-folds.

    ``DECAY_EFOLDS / sigma`` with ``sigma`` the slowest decay rate of
    :func:`pneustudy.protocol.mode_decay_rates`, at most :data:`MAX_AUTO_DURATION`; 0 when
    no mode is found. The simulator's :func:`decay_duration` adds its measuring window to it;
    the active closed loop (:func:`pneustudy.active.closed_loop`) settles at least this long
    before its window.

    Parameters
    ----------
    p : ParameterSet
        Operating point.

    Returns
    -------
    float
    """
    from .protocol import mode_decay_rates

    rates = mode_decay_rates(p)
    if rates.size == 0 or not rates[0] > 0:
        return 0.0
    return float(min(MAX_AUTO_DURATION, DECAY_EFOLDS / rates[0]))


def decay_duration(p, freq_hz: float) -> float:
    """Duration (s) a sine run at ``freq_hz`` needs for the rig's own free motion to decay.

    :func:`transient_time` (``DECAY_EFOLDS / sigma`` with ``sigma`` the slowest decay rate
    of the linearised rig's modes, :func:`pneustudy.protocol.mode_decay_rates`), plus the
    default duration as the measuring window, at most :data:`MAX_AUTO_DURATION`; 0 when no
    mode is found. The simulator asks for it only when a run with the automatic duration has
    not settled after its extensions: a lightly damped rig (a small fractional order with
    little damping) rings at its natural frequency for longer than the default run.

    Parameters
    ----------
    p : ParameterSet
        Operating point.
    freq_hz : float
        Excitation frequency (Hz).

    Returns
    -------
    float
    """
    settle = transient_time(p)
    if not settle > 0:
        return 0.0
    window = max(1.0, MIN_PERIODS / float(freq_hz))
    return float(min(MAX_AUTO_DURATION, settle + window))


def time_grid(freq_hz: float, duration: float | None = None, dt: float | None = None, *,
              steps_per_period: int | None = None) -> tuple[float, int, int]:
    """Step, steps per period and number of periods for a sine of ``freq_hz``.

    Returns ``(h, n_per_period, n_periods)``; see :mod:`pneustudy.simulate` (Time grid) for the defaults. Raises
    ``ValueError`` for ``duration <= 0``, ``dt <= 0`` or ``dt`` above a twentieth of the period.

    Parameters
    ----------
    freq_hz : float
        Excitation frequency (Hz).
    duration : float, optional
        Seconds (default ``max(1 s, MIN_PERIODS / f)``).
    dt : float, optional
        Step (s), rounded to a whole fraction of the period.
    steps_per_period : int, optional
        Alternative to ``dt``.
    """
    f = check_range("freq_hz", freq_hz, 0, 1e5, lo_open=True, unit="Hz")
    period = 1.0 / f
    if duration is not None:
        duration = check_positive("duration", duration, unit="s")
    if dt is not None:
        dt = check_positive("dt", dt, unit="s")
        if dt > period / 20.0 * (1 + 1e-9):
            raise ValueError(f"dt: {dt:g} s is out of range; allowed (0, {period / 20:g}] s "
                             f"(a twentieth of the {f:g} Hz period)")
        nper = max(20, int(round(period / dt)))
    elif steps_per_period is not None:
        if int(steps_per_period) < 20:
            raise ValueError(f"steps_per_period: {steps_per_period} is out of range; allowed [20, inf)")
        nper = int(steps_per_period)
    else:
        nper = max(STEPS_PER_PERIOD, int(math.ceil(period / DT_MAX - 1e-9)))
    if duration is None:
        duration = max(1.0, MIN_PERIODS * period)
    nP = max(1, int(math.ceil(duration / period - 1e-9)))
    return period / nper, nper, nP


def steady_window(T_blocks: np.ndarray, tol: float = 1e-3, *, discard_blocks: int | None = None,
                  min_window: int = MIN_WINDOW) -> tuple[int, bool]:
    """First block of the steady-state window and whether the run settled.

    ``T_blocks``: per-period (per-block) transmissibility. Automatic: the window starts at the
    first block ``k0 >= 1`` from which every change ``|T_k - T_{k-1}| <= tol T_k``; settled
    if at least ``min_window`` blocks remain. ``discard_blocks`` overrides ``k0``.

    Parameters
    ----------
    T_blocks : array
        Per-block transmissibility.
    tol : float
        Relative change that counts as steady.
    discard_blocks : int, optional
        Manual start of the window.
    min_window : int
        Fewest blocks of a settled window.

    Returns
    -------
    k0 : int
    settled : bool
    """
    T = np.asarray(T_blocks, dtype=float)
    P = T.size
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(np.diff(T)) / np.abs(T[1:])
    bad = ~(rel <= tol)  # NaN counts as bad
    # k0 = 1 + index of the last bad change + 1
    idx = np.nonzero(bad)[0]
    k_auto = 1 if idx.size == 0 else int(idx[-1]) + 2
    settled = (P - k_auto) >= min_window
    if discard_blocks is not None:
        k0 = min(max(0, int(discard_blocks)), P - 1)
        tail_bad = bad[max(k0 - 1, 0):] if k0 > 0 else bad
        settled = (P - k0) >= 1 and not bool(np.any(tail_bad))
        return k0, bool(settled)
    if not settled:
        k_auto = max(0, P - max(min_window, P // 2))
    return k_auto, bool(settled)


def settle_window(T_blocks: np.ndarray, T_payload_blocks: np.ndarray | None = None, tol: float = 1e-3, *,
                  discard_blocks: int | None = None) -> tuple[int, bool]:
    """The steady-state window of a run: :func:`steady_window` of the platform, and of the payload too.

    With a compliant mount the payload's per-block RMS velocity ratio must have settled as
    well (its lightly damped mount mode can ring longer than the platform's transient), so the
    window starts at the later of the two and the run is settled only if both are. Used by the
    simulator (:func:`summarize`) and by the active closed loop
    (:func:`pneustudy.active.closed_loop`).

    Parameters
    ----------
    T_blocks : numpy.ndarray
        Per-block platform transmissibility.
    T_payload_blocks : numpy.ndarray, optional
        Per-block payload velocity ratio (compliant mount); ``None`` or equal to ``T_blocks``
        for a rigid mount.
    tol : float
        Relative change that counts as steady.
    discard_blocks : int, optional
        Manual start of the window.

    Returns
    -------
    k0 : int
    settled : bool
    """
    k0, settled = steady_window(T_blocks, tol, discard_blocks=discard_blocks)
    if T_payload_blocks is not None and not np.array_equal(T_payload_blocks, T_blocks):
        k0p, settled_p = steady_window(T_payload_blocks, tol, discard_blocks=discard_blocks)
        k0, settled = max(k0, k0p), settled and settled_p
    return k0, bool(settled)


def summarize(acc: np.ndarray, scal: np.ndarray, nper: int, h: float, tol: float,
               discard: float | None) -> tuple[dict[str, Any], np.ndarray]:
    """Eq 28 over the steady-state window and the run's peaks, from the kernels' accumulators.

    Parameters
    ----------
    acc : numpy.ndarray
        Per-block sums, shape (6, blocks): platform and bogie squared velocity, their peaks,
        payload peak and squared velocity.
    scal : numpy.ndarray
        Largest ``|z|``, largest and smallest chamber pressure (Pa).
    nper : int
        Steps per block.
    h : float
        Step (s).
    tol : float
        Steady-state tolerance (:func:`steady_window`).
    discard : float or None
        Manual transient to drop (s).

    Returns
    -------
    (dict, numpy.ndarray)
        The summary and the per-block transmissibility.
    """
    ms0, msi, msp = acc[0] / nper, acc[1] / nper, acc[5] / nper
    with np.errstate(divide="ignore", invalid="ignore"):
        Tk = np.sqrt(ms0 / msi)
        Tpk = np.sqrt(msp / msi)
    block = nper * h
    db = None if discard is None else int(math.ceil(discard / block - 1e-9))
    k0, settled = settle_window(Tk, Tpk, tol, discard_blocks=db)
    s0, si = float(ms0[k0:].mean()), float(msi[k0:].mean())
    T = math.sqrt(s0 / si) if si > 0 else math.nan
    out = {
        "T_pct": 100.0 * T,
        "v_source_peak_mps": float(acc[3, k0:].max()),
        "v_platform_peak_mps": float(acc[2, k0:].max()),
        "v_payload_peak_mps": float(acc[4, k0:].max()),
        "v_source_rms_mps": math.sqrt(si),
        "v_platform_rms_mps": math.sqrt(s0),
        "pressure_peak_bar": float(scal[1]) / units.BAR,
        "pressure_min_bar": float(scal[2]) / units.BAR,
        "stroke_mm": 1e3 * float(scal[0]),
        "settled": settled,
        # a manual window (discard, the paper protocol's whole record) is what was asked for
        "status": "ok" if settled or discard is not None else "not settled",
        "window_start_s": k0 * block,
        "window_end_s": Tk.size * block,
        "duration_s": Tk.size * block,
        "dt_s": h,
    }
    return out, Tk


#: Values of the ``status`` column of a scan (:func:`pneustudy.simulate.sweep`,
#: :func:`pneustudy.active.evaluate`): T was measured; the rig reached an end stop; the run did
#: not settle (no steady window, T is not reported); another guard of the rig stopped it.
ROW_STATUS = ("ok", "end stop", "not settled", "failed")


def status_of(error: BaseException | int) -> str:
    """The scan status (:data:`ROW_STATUS`) of a kernel status code or a :class:`~pneustudy.rig.RigError`.

    Parameters
    ----------
    error : RigError or int
        The error a run raised, or a kernel status code (:data:`STATUS`; 0 is ``ok``).

    Returns
    -------
    str
        ``'end stop'`` for the height limits, ``'failed'`` for the other guards.
    """
    code = getattr(error, "status", error)
    if isinstance(code, (int, np.integer)):
        return "ok" if code == 0 else ("end stop" if code in (1, 2) else "failed")
    return "end stop" if "end stop" in str(error) else "failed"


def rig_error(status: int, step: int, h: float, extra: str = "") -> RigError:
    """The :class:`~pneustudy.rig.RigError` for a kernel status code, with the time.

    Parameters
    ----------
    status : int
        Kernel status (:data:`STATUS`).
    step : int
        Failing step.
    h : float
        Step (s).
    extra : str
        Appended to the message (the operating point).

    Returns
    -------
    pneustudy.rig.RigError
    """
    err = RigError(f"simulate: {STATUS.get(status, f'status {status}')} at t = {step * h:.6g} s "
                   f"(step {step}){extra}")
    err.status = int(status)
    return err
