"""Time grid, steady-state window, run summary and status messages of the rig simulator; private.

Shared by :func:`pneustudy.simulate.simulate`, the batch runner (:mod:`pneustudy._batch`) and
:class:`pneustudy.simulate.RigStepper`; the method is described in :mod:`pneustudy.simulate`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import protocol as _protocol, units
from ._api import fill_doc as _fill_doc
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


#: The Returns section of :func:`steady_window` and :func:`settle_window`.
_WINDOW_RETURNS = """Returns
-------
k0 : int
settled : bool
L : int
    Only with ``with_group``."""


@_fill_doc(window_returns=_WINDOW_RETURNS)
def steady_window(T_blocks: np.ndarray, tol: float = 1e-3, *, discard_blocks: int | None = None,
                  min_window: int = MIN_WINDOW, with_group: bool = False, atol: float = 0.0):
    """First block of the steady-state window and whether the run settled.

    ``T_blocks``: per-period (per-block) transmissibility. Automatic: the window starts at the
    first block ``k0 >= 1`` from which every change ``|T_k - T_{k-1}| <= tol T_k``; settled
    if at least ``min_window`` blocks remain. A run whose per-period T does not pass this test
    may still be in a steady state that is not periodic (the forcing beating with a second
    tone, a stick-slip cycle of the bearing, sensor noise in a closed loop): it is judged on the
    RMS over groups of ``L = 2, 4, 8 ...`` whole periods (:func:`beat_groups`, counted back from
    the last period; at least ``GROUPS`` groups), the window being the last half of the groups.
    It is settled if its T is known to ``tol`` and does not drift: the standard error of the
    window's T from the scatter of its groups (batch means) is at most ``max(tol T, atol)``, and
    the T of the window's two halves differ by at most that plus twice the standard error of
    their difference. The first ``L`` that passes settles the run. A periodic run settles on the
    per-period test exactly as without the grouping; a growth or a decay that has not finished
    shows in every grouping as a drift larger than the scatter. ``discard_blocks`` overrides
    ``k0`` (per-period test only).

    Parameters
    ----------
    T_blocks : array
        Per-block transmissibility.
    tol : float
        Relative change that counts as steady.
    discard_blocks : int, optional
        Manual start of the window.
    min_window : int
        Fewest blocks of a settled window (per-period test).
    with_group : bool
        Also return ``L``, the number of periods per group the run settled on (1: the
        per-period test; 0: not settled).
    atol : float
        Absolute resolution of T (a ratio) of the grouped test (default 0: relative only).

    %(window_returns)s
    """
    T = np.asarray(T_blocks, dtype=float)
    P = T.size
    if discard_blocks is not None:
        bad = _bad_changes(T, tol)
        k0 = min(max(0, int(discard_blocks)), P - 1)
        tail_bad = bad[max(k0 - 1, 0):] if k0 > 0 else bad
        settled = (P - k0) >= 1 and not bool(np.any(tail_bad))
        return (k0, bool(settled), 1 if settled else 0) if with_group else (k0, bool(settled))
    k0, settled = _first_steady(T, tol, min_window)
    L_ok = 1 if settled else 0
    if not settled:
        k0 = max(0, P - max(min_window, P // 2))
        for L, start, groups in beat_groups(T, GROUPS):
            if _groups_steady(groups, tol, atol):
                k0, settled, L_ok = start + (groups.size // 2) * L, True, L
                break
    return (k0, settled, L_ok) if with_group else (k0, settled)


#: Fewest whole groups of :func:`beat_groups` a grouped steady-state test (:func:`steady_window`)
#: looks at: its window is the last half of them, each half of the window at least 8 groups (with
#: fewer the scatter of the groups, which sets the allowance for the drift, is itself too uncertain).
GROUPS = 32


def beat_groups(T_blocks: np.ndarray, fewest: int):
    """The RMS of ``T_blocks`` over groups of ``L = 2, 4, 8 ...`` blocks, counted back from the last.

    Yields ``(L, start, groups)`` while at least ``fewest`` whole groups fit: ``start`` is the
    block where the first group begins (the blocks before it, fewer than ``L``, are left out)
    and ``groups[j]`` the RMS of blocks ``start + j L ... start + (j + 1) L - 1`` (the T over
    those periods when the bogie's mean-square velocity is the same in every period, as in a
    sine run).

    Parameters
    ----------
    T_blocks : numpy.ndarray
        Per-block transmissibility.
    fewest : int
        Fewest whole groups.
    """
    T = np.asarray(T_blocks, dtype=float)
    L = 2
    while T.size // L >= fewest:
        n = T.size // L
        start = T.size - n * L
        yield L, start, np.sqrt(np.mean(T[start:].reshape(n, L) ** 2, axis=1))
        L *= 2


def _groups_steady(groups: np.ndarray, tol: float, atol: float = 0.0) -> bool:
    """The grouped test of :func:`steady_window` on the last half of ``groups``."""
    w = np.asarray(groups, float)[groups.size // 2:] ** 2  # mean squares of the window's groups
    if w.size < GROUPS // 2 or not np.all(np.isfinite(w)):
        return False
    T = math.sqrt(float(np.mean(w)))
    if not T > 0:
        return False
    h = w.size // 2
    a, b = w[-2 * h:-h], w[-h:]
    # dT = d(T^2) / (2 T): standard errors of the window's T and of the halves' difference
    se = 0.5 * float(np.std(w, ddof=1)) / math.sqrt(w.size) / T
    se_d = 0.5 * math.sqrt(float(np.var(a, ddof=1) + np.var(b, ddof=1)) / h) / T
    drift = abs(math.sqrt(float(np.mean(b))) - math.sqrt(float(np.mean(a))))
    allowed = max(tol * T, atol)
    return bool(se <= allowed and drift <= allowed + 2.0 * se_d)


def _bad_changes(T: np.ndarray, tol: float) -> np.ndarray:
    """Whether each change ``T_k - T_{k-1}`` exceeds ``tol T_k`` (NaN counts as bad)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(np.diff(T)) / np.abs(T[1:])
    return ~(rel <= tol)


def _first_steady(T: np.ndarray, tol: float, min_window: int) -> tuple[int, bool]:
    """The per-block test of :func:`steady_window`: first block after the last bad change, settled."""
    idx = np.nonzero(_bad_changes(T, tol))[0]
    k = 1 if idx.size == 0 else int(idx[-1]) + 2
    return k, bool(T.size - k >= min_window)


@_fill_doc(window_returns=_WINDOW_RETURNS)
def settle_window(T_blocks: np.ndarray, T_payload_blocks: np.ndarray | None = None, tol: float = 1e-3, *,
                  discard_blocks: int | None = None, with_group: bool = False, atol: float = 0.0):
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
    with_group : bool
        Also return the periods per group the run settled on (:func:`steady_window`; the
        larger of the platform's and the payload's).
    atol : float
        Absolute resolution of T of the grouped test (:func:`steady_window`).

    %(window_returns)s
    """
    k0, settled, L = steady_window(T_blocks, tol, discard_blocks=discard_blocks, with_group=True, atol=atol)
    if T_payload_blocks is not None and not np.array_equal(T_payload_blocks, T_blocks):
        k0p, settled_p, Lp = steady_window(T_payload_blocks, tol, discard_blocks=discard_blocks, with_group=True,
                                           atol=atol)
        k0, settled, L = max(k0, k0p), settled and settled_p, max(L, Lp) if settled and settled_p else 0
    return (k0, bool(settled), L) if with_group else (k0, bool(settled))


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


def unresolved_mode_hz(p: Any, h: float) -> float | None:
    """The rig's fastest undamped mode (Hz) if the time step ``h`` (s) does not resolve it
    (``omega h`` above :data:`pneustudy.protocol.MAX_OMEGA_DT`), else None: a run on such a step
    reports no T (status ``'not settled'``), however steady its per-period T.

    Parameters
    ----------
    p : ParameterSet
        The operating point.
    h : float
        Time step (s).
    """
    modes = _protocol.undamped_modes(p)
    if modes.size == 0 or not math.isfinite(h) or modes[-1] * h <= _protocol.MAX_OMEGA_DT:
        return None
    return float(modes[-1] / (2 * math.pi))


def unresolved_message(f_mode: float, h: float, where: str = "") -> str:
    """The one-line reason a run reports no T when its step misses the fastest mode.

    Parameters
    ----------
    f_mode : float
        The mode's frequency (Hz), from :func:`unresolved_mode_hz`.
    h : float
        Time step (s).
    where : str, optional
        The point, e.g. ``" at 3 Hz, 1e-09 kg, 1.2 bar"``.
    """
    return (f"simulate: not settled{where}: the time step {h:.3g} s does not resolve the rig's fastest mode "
            f"({f_mode:.4g} Hz, omega dt = {2 * math.pi * f_mode * h:.3g} > pi): a payload or mass this light "
            "needs a smaller dt")
