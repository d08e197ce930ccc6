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

from .._api import adopt

TS_COLUMNS = ["t", "Xi", "X0", "vi", "v0", "z", "F_gas", "F_rubber", "F_friction", "pressure_abs"]
#: Extra time-series columns with a compliant mount: mount deflection (m) and payload velocity (m/s).
TS_MOUNT_COLUMNS = ["q", "vp"]
SUMMARY_COLUMNS = ["v_source_peak_mps", "v_platform_peak_mps", "v_payload_peak_mps", "v_source_rms_mps",
                   "v_platform_rms_mps", "pressure_peak_bar", "pressure_min_bar", "stroke_mm",
                   "settled", "window_start_s", "window_end_s", "duration_s", "dt_s", "status"]
SWEEP_COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "eps2", "model", "T_pct"] + SUMMARY_COLUMNS

#: Most steps one task of :func:`sweep` runs by default, counting the auto-extension: a
#: fraction of a second of compiled work, what a Ctrl-C waits for.
CHUNK_STEPS = 1_000_000

# the constants come first: the submodules import them from the package
from ._settings import SimulationResult, SimulationSettings  # noqa: E402

#: The defaults of :class:`SimulationSettings`.
DEFAULT_SETTINGS = SimulationSettings()

from .._grid import (  # noqa: E402,F401  (MIN_WINDOW, STATUS, AUTO_EXTEND, MEMORY: re-exported names)
                     AUTO_EXTEND, DT_MAX, MEMORY, MIN_PERIODS, MIN_WINDOW, STATUS, STEPS_PER_PERIOD, steady_window,
                     time_grid)
from .._stepper import RigStepper  # noqa: E402
from ..fractional import SOE_DX, soe_tail, step_weights  # noqa: E402,F401
from ._run import simulate  # noqa: E402
from ._sweep import sweep, warm_up  # noqa: E402

__all__ = ["simulate", "sweep", "RigStepper", "SimulationResult", "SimulationSettings", "DEFAULT_SETTINGS",
           "step_weights", "soe_tail",
           "steady_window", "time_grid", "warm_up", "STEPS_PER_PERIOD", "DT_MAX", "MIN_PERIODS",
           "SUMMARY_COLUMNS", "SWEEP_COLUMNS", "TS_COLUMNS", "TS_MOUNT_COLUMNS"]

adopt(globals())
