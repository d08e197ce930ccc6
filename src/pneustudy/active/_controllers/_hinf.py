"""H-infinity mixed-sensitivity design with python-control ``mixsyn`` (private module)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import schur, solve_sylvester

from ..._validate import check_positive, check_range
from . import LinearController, compose_force_law, with_settings
from ._base import check_int, check_keys
from .._linear_loop import closed_loop_poles
from .._design_model import design_model
from .._plants import Plant

#: Default weights (force actuator; see :func:`hinf`), rigid mount (the baseline set).
HINF_WEIGHTS = {
    "force": dict(M1=2.0, fb_hz=15.0, A1=0.2, flo_hz=0.5, u_max=3.0e4, ft_hz=250.0, M3=1.2,
                  fu_hz=0.0, u_hf=1.0, eps=0.0),
}
#: Default weights with a compliant payload mount (set two_mass_phys): the light platform and
#: the delay cap the crossover near 100 Hz, the 5 mm bogie motion caps the force per unit of
#: platform velocity above ~40 Hz (W2 rises there), and the design plant is shifted left by
#: ``eps`` rad/s (its accelerometer double zero near s = 0 and the lightly damped mount
#: otherwise leave mixsyn with gamma ~ 2.4 and a useless, low-gain controller). The shift is
#: not free: on the unshifted plant a slow pair near 0.6 Hz leaves the unit circle when W1
#: asks for attenuation from too low a frequency (``flo_hz`` 1.5 gave ``|p| = 1.0001``; with
#: 2.0 the pair sits at 0.99998), hence ``flo_hz = 2`` and the verified fallback over smaller
#: shifts in :func:`hinf`.
#: Stability margin required of the closed loop on the unshifted linear model.
POLE_MARGIN = 1e-6
HINF_WEIGHTS_MOUNT = {
    "force": dict(M1=2.0, fb_hz=10.0, A1=0.2, flo_hz=2.0, u_max=2.5e3, ft_hz=120.0, M3=1.5,
                  fu_hz=40.0, u_hf=100.0, eps=20.0),
}


def hinf_plant(plant: Plant, *, order: int = 1, leak_hz: float = 0.3):
    """Continuous SISO design plant ``G(s)``: command to the measured platform velocity.

    The platform velocity as the controller sees it: the leaky integral of the platform
    accelerometer (corner ``leak_hz``), with the bogie at rest; the one-sample delay plus the
    zero-order hold (1.5 ``Ts``) as a first-order Pade factor. For the valve the pressure
    integrator gets a leak (1 rad/s, design model only) because ``hinfsyn`` rejects poles on the
    imaginary axis.

    Parameters
    ----------
    plant : Plant
    order : int
        Oustaloup order of the rubber model.
    leak_hz : float
        Corner of the velocity leak (Hz).

    Returns
    -------
    control.StateSpace
    """
    import control

    m = design_model(plant, order=order, band=(1.0, 3.0e3), delay=0)
    Ac, Bc, _ = m.cont
    nc = Ac.shape[0]
    keep = [i for i in range(nc) if m.names[i] != "vi"]
    A = Ac[np.ix_(keep, keep)].copy()
    B = Bc[keep].reshape(-1, 1)
    for name in plant.actuator.states:  # a pure integrator of the actuator (the valve's pressure) leaks at 1/s
        i = keep.index(m.names.index(name))
        if A[i, i] == 0.0:
            A[i, i] -= 1.0
    C = m.out["a0"][keep].reshape(1, -1)
    G_acc = control.ss(A, B, C, 0.0)
    wl = 2 * math.pi * leak_hz
    tau = 1.5 * plant.Ts
    pade = control.tf([-tau / 2, 1.0], [tau / 2, 1.0])
    G = control.ss(G_acc * control.tf([1.0], [1.0, wl]) * pade)
    if plant.has_mount:
        # a balanced realisation: the raw one of the two-mass rig (filter states on z, the
        # mount's light damping) is badly scaled enough to make slycot's solvers spin
        G = control.balred(G, G.nstates)
    return G


def _residualise_fast(K, w_cut: float):
    """Residualise the modes of ``K`` faster than ``w_cut`` rad/s (their DC gain stays).

    The roll-off weight ``W3`` leaves a controller pole near ``-1000 w_t``; Tustin maps it to
    ``z = -0.999999``, a pole on the stability margin that does nothing below Nyquist.

    Parameters
    ----------
    K : control.StateSpace
        Continuous controller.
    w_cut : float
        Modes with ``|s| >= w_cut`` are replaced by their static gain.

    Returns
    -------
    control.StateSpace
    """
    import control  # heavy (about 1 s): only when an H-infinity controller is designed

    A, B, C, D = (np.asarray(x, float) for x in (K.A, K.B, K.C, K.D))
    T, Z, n_slow = schur(A, output="real", sort=lambda re, im: abs(complex(re, im)) < w_cut)
    if n_slow == A.shape[0]:
        return K
    Bt, Ct = Z.T @ B, C @ Z
    A11, A12, A22 = T[:n_slow, :n_slow], T[:n_slow, n_slow:], T[n_slow:, n_slow:]
    X = solve_sylvester(A11, -A22, -A12)  # block-diagonalise: slow | fast
    B1, B2 = Bt[:n_slow] - X @ Bt[n_slow:], Bt[n_slow:]
    C1, C2 = Ct[:, :n_slow], Ct[:, :n_slow] @ X + Ct[:, n_slow:]
    return control.ss(A11, B1, C1, D - C2 @ np.linalg.solve(A22, B2))


def _mixsyn_worker(args, queue):  # pragma: no cover - runs in a child process
    import warnings

    import control

    warnings.simplefilter("ignore")
    G, W1, W2, W3 = args
    try:
        K, _, info = control.mixsyn(G, W1, W2, W3)
        queue.put(("ok", (K.A, K.B, K.C, K.D), float(info[0])))
    except Exception as exc:  # noqa: BLE001 - reported to the parent
        queue.put(("error", f"{type(exc).__name__}: {exc}", None))


def _mixsyn_guarded(G, W1, W2, W3, *, timeout: float):
    """``control.mixsyn`` in a child process that is killed once it has used ``timeout`` s of CPU.

    python-control's ``mixsyn`` can spin for many minutes on an ill-posed problem instead
    of raising; the guard turns that into a ``RuntimeError``. The budget is the child's CPU
    time (user + system), not the wall clock, so a loaded machine (other jobs, parallel test
    workers) does not trip it; the wall clock is capped at ten times the budget.
    """
    import multiprocessing as mp
    import queue as _queue
    import time

    import control
    import psutil

    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_mixsyn_worker, args=((G, W1, W2, W3), queue), daemon=True)
    proc.start()
    child = psutil.Process(proc.pid)
    t0 = time.monotonic()
    while True:
        try:
            status, payload, gamma = queue.get(timeout=0.25)
            break
        except _queue.Empty:
            if not proc.is_alive() and queue.empty():
                raise RuntimeError(f"hinf: mixsyn's process ended without an answer "
                                   f"(exit code {proc.exitcode})") from None
            try:
                ct = child.cpu_times()
                cpu = ct.user + ct.system
            except psutil.Error:  # the child is gone without an answer
                cpu = math.inf
            if cpu > timeout or time.monotonic() - t0 > 10 * timeout:
                proc.kill()
                proc.join(5)
                raise RuntimeError(f"hinf: mixsyn did not finish within {timeout:g} s of CPU time "
                                   "(ill-posed weights?)") from None
    proc.join(5)
    if status != "ok":
        raise RuntimeError(f"hinf: mixsyn failed: {payload}")
    return control.ss(*payload), gamma


#: Keys of the H-infinity ``weights`` (see :func:`hinf`).
HINF_WEIGHT_KEYS = tuple(HINF_WEIGHTS["force"])


@dataclass(frozen=True)
class HinfSettings:
    """Settings of ``hinf`` (``hinf(plant, settings=HinfSettings(order=2))`` or ``order=2``).

    Attributes
    ----------
    weights : dict, optional
        Overrides of the default weights (``HINF_WEIGHTS``, rigid mount, or
        ``HINF_WEIGHTS_MOUNT``, compliant mount), keys ``M1, fb_hz, A1, flo_hz, u_max,
        ft_hz, M3, fu_hz, u_hf, eps`` (see ``hinf``): ``u_max`` (N s/m) finite and
        ``> 0``; ``M1, A1, M3`` and the frequencies ``fb_hz, flo_hz, ft_hz`` (Hz) ``> 0``;
        ``fu_hz`` (Hz) and ``eps`` (rad/s) ``>= 0``; ``u_hf >= 1``.
    order : int
        Oustaloup order of the design plant, 1..50.
    leak_hz : float
        Velocity leak (Hz), ``> 0``, as in ``hinf_plant``.
    timeout : float
        Seconds, ``> 0``, after which the synthesis (run in a child process) is abandoned.
    """

    weights: dict | None = None
    order: int = 1
    leak_hz: float = 0.3
    timeout: float = 60.0

    def __post_init__(self) -> None:
        w = check_keys("weights", self.weights, HINF_WEIGHT_KEYS) or {}
        if "u_max" in w and not (w["u_max"] > 0 and math.isfinite(w["u_max"])):
            raise ValueError(f"weights.u_max: {w['u_max']!r} must be finite and > 0 (W2 = 1/u_max "
                             "keeps D12 full rank)")
        for key in ("M1", "A1", "fb_hz", "flo_hz", "ft_hz", "M3"):
            if key in w and not w[key] > 0:
                raise ValueError(f"weights.{key}: {w[key]!r} must be > 0")
        for key in ("fu_hz", "eps"):
            if key in w and not w[key] >= 0:
                raise ValueError(f"weights.{key}: {w[key]!r} must be >= 0")
        if "u_hf" in w and not w["u_hf"] >= 1:
            raise ValueError(f"weights.u_hf: {w['u_hf']!r} must be >= 1")
        object.__setattr__(self, "order", check_int("order", self.order, 1, 50))
        object.__setattr__(self, "leak_hz", check_positive("leak_hz", self.leak_hz, unit="Hz"))
        object.__setattr__(self, "timeout", check_range("timeout", self.timeout, 0, lo_open=True, unit="s"))


def hinf(plant: Plant, weights: dict | None = None, /, *, settings: HinfSettings | None = None,
         **overrides) -> LinearController:
    """H-infinity mixed-sensitivity velocity feedback (``control.mixsyn``), discretised by Tustin.

    Minimises ``|| [W1 S; W2 K S; W3 T] ||_inf`` for the loop ``u = -K v0`` around
    :func:`hinf_plant`. Because the closed-loop transmissibility is ``S`` times the passive
    one (the bogie motion enters the platform velocity at the plant output), the weights say:

    * ``W1 = (s/M1 + w_b) / (s + w_b A1) * (s + w_lo/100) / (s + w_lo)``: ``|S| < 1/|W1|``, i.e.
      attenuation by ``1/A1`` from ``f_lo`` to ``f_b`` (where the passive spring amplifies)
      and a sensitivity peak below ``M1``; no demand at DC, where the spring must carry the
      load and ``G`` has a double zero;
    * ``W2 = 1/u_max``: ``|K S| < u_max``: force per unit of platform velocity (N s/m),
      the budget of the actuator; a non-zero constant also keeps ``D12``
      full rank (a rank-deficient weighting makes ``mixsyn`` hang, a known trap);
      with ``fu_hz > 0`` it rises by ``u_hf`` from ``fu_hz``: above there the 5 mm bogie
      motion is so fast that 100 N buys ever less velocity feedback;
    * ``W3 = (s/w_t + 1/M3) / (1e-3 s/w_t + 1)``: ``|T| < 1/|W3|`` above ``f_t``:
      roll-off against the delay, the hold and the unmodelled actuator dynamics;
    * ``eps`` (rad/s): the design plant's ``A`` is shifted to ``A - eps I`` (no plant pole or
      zero near the imaginary axis); the controller is then checked on the unshifted loop
      (``max |p| < 1 - POLE_MARGIN``) and, if that fails, redesigned with ``eps/2``,
      ``eps/4`` and no shift before giving up with a ``RuntimeError``. Controller modes
      faster than 10x Nyquist (the ``W3`` pole) are residualised before Tustin.

    Defaults: ``HINF_WEIGHTS`` on a rigid mount, ``HINF_WEIGHTS_MOUNT`` with a compliant one.

    Parameters
    ----------
    plant : Plant
    weights : dict, optional
        ``weights`` by position (None: the settings'; overrides of ``M1, fb_hz, A1, flo_hz,
        u_max, ft_hz, M3, fu_hz, u_hf, eps``); ``weights=`` is an override of the field of
        :class:`HinfSettings`, as the other fields.
    settings : HinfSettings, optional
        Default ``HinfSettings()``.
    **overrides
        Fields of :class:`HinfSettings` (``weights``, ``order``, ``leak_hz``, ``timeout``).

    Force actuator only: a valve plant raises ValueError (the force law through the
    pressure servo transmitted about 280 % at 3 Hz, and ``hinfsyn`` rejects the valve's
    own plant, whose pressure integrator has poles and zeros on the imaginary axis).

    Returns
    -------
    LinearController
        Named ``'hinf'``; attribute ``gamma`` holds the achieved H-infinity norm,
        ``K_cont`` the continuous controller, ``eps`` the shift accepted and
        ``pole_radius`` the largest closed-loop pole modulus on the linear model.
    """
    import control

    if not plant.actuator.sealed:
        # the former valve design (this force law through the pressure servo) transmitted
        # about 280 % at 3 Hz on the linear loop; hinfsyn rejects the valve's own plant (the
        # pressure integrator puts poles and zeros on the imaginary axis): no valve H-infinity
        raise ValueError("plant: hinf is designed for the force actuator only; allowed actuator "
                         "'force' (for the valve: 'ff', 'mpc', 'nmpc' or 'lqr')")
    if weights is not None:
        overrides["weights"] = weights
    st = with_settings(HinfSettings, settings, overrides)
    table = HINF_WEIGHTS_MOUNT if plant.has_mount else HINF_WEIGHTS
    w = dict(table[plant.actuator.family], **(st.weights or {}))
    design_plant = plant
    leak_hz, timeout = st.leak_hz, st.timeout
    G = hinf_plant(design_plant, order=st.order, leak_hz=leak_hz)
    if w["eps"] > 0:
        # the shift is verified: the controller must stabilise the unshifted linear loop with
        # margin; otherwise halve the shift (eps, eps/2, eps/4, then none)
        candidates = [w["eps"], w["eps"] / 2, w["eps"] / 4, 0.0]
    else:
        candidates = [0.0]

    tried = []
    for eps in candidates:
        ctl = _synthesise(plant, design_plant, G, w, eps, leak_hz=leak_hz, timeout=timeout)
        rmax = float(np.max(np.abs(closed_loop_poles(plant, ctl))))
        tried.append(f"eps={eps:g}: max|p|={rmax:.7f}")
        if rmax < 1.0 - POLE_MARGIN or len(candidates) == 1:
            ctl.eps = eps
            ctl.pole_radius = rmax
            ctl.settings = st
            return ctl
    raise RuntimeError("hinf: no shift of the design plant gives a stable loop on the plant ("
                       + "; ".join(tried) + "); change the weights")


hinf.Settings = HinfSettings


def _synthesise(plant: Plant, design_plant: Plant, G, w: dict, eps: float, *, leak_hz: float,
                timeout: float) -> LinearController:
    """One mixsyn synthesis on ``G`` shifted by ``eps``, discretised and composed for ``plant``.

    Parameters
    ----------
    plant : Plant
        The plant the controller runs on.
    design_plant : Plant
        The plant ``G`` was built from (the force-actuated twin for the valve).
    G : control.StateSpace
        :func:`hinf_plant` of ``design_plant``.
    w : dict
        Complete weights (see :func:`hinf`).
    eps : float
        Shift of the design plant (rad/s).
    leak_hz : float
        Velocity leak (Hz).
    timeout : float
        Seconds allowed for ``mixsyn``.

    Returns
    -------
    LinearController
    """
    import control

    # normalise: command by the actuator limit, velocity by 10 mm/s (conditioning of hinfsyn)
    su, sy = design_plant.limit, 0.01
    Ash = G.A - eps * np.eye(G.nstates)  # epsilon shift of the design plant (0: none)
    Gn = control.ss(Ash, G.B * su, G.C / sy, G.D * su / sy)
    wb, wt = 2 * math.pi * w["fb_hz"], 2 * math.pi * w["ft_hz"]
    wlo = 2 * math.pi * w["flo_hz"]
    W1 = control.tf([1.0 / w["M1"], wb], [1.0, wb * w["A1"]]) * control.tf([1.0, wlo / 100.0], [1.0, wlo])
    W2 = control.tf([su / (w["u_max"] * sy)], [1.0])
    if w["fu_hz"] > 0 and w["u_hf"] > 1:  # rises from fu_hz by u_hf: the force budget falls
        wu = 2 * math.pi * w["fu_hz"]
        W2 = W2 * control.tf([1.0 / wu, 1.0], [1.0 / (wu * w["u_hf"]), 1.0])
    W3 = control.tf([1.0 / wt, 1.0 / w["M3"]], [1e-3 / wt, 1.0])
    Kn, gamma = _mixsyn_guarded(Gn, W1, W2, W3, timeout=timeout)
    K = control.ss(Kn.A, Kn.B / sy, Kn.C * su, Kn.D * su / sy)
    K = _residualise_fast(K, 10 * math.pi / plant.Ts)  # 10x Nyquist: invisible to the loop
    Kd = control.c2d(K, plant.Ts, method="tustin")
    Ak, Bk, Ck, Dk = (np.asarray(x, float) for x in (Kd.A, Kd.B, Kd.C, Kd.D))
    nk = Ak.shape[0]
    a = math.exp(-2 * math.pi * leak_hz * plant.Ts)
    Ts = plant.Ts
    # states [v, xK]; v_new = a v + Ts a0; e = -v_new; u = Ck xK + Dk e; xK+ = Ak xK + Bk e
    A = np.zeros((1 + nk, 1 + nk))
    B = np.zeros((1 + nk, 4))
    A[0, 0] = a
    B[0, 0] = Ts
    A[1:, 0] = -Bk[:, 0] * a
    A[1:, 1:] = Ak
    B[1:, 0] = -Bk[:, 0] * Ts
    C = np.zeros((1, 1 + nk))
    C[0, 0] = -Dk[0, 0] * a
    C[0, 1:] = Ck[0]
    D = np.zeros((1, 4))
    D[0, 0] = -Dk[0, 0] * Ts
    ctl = compose_force_law(plant, A, B, C, D, "hinf")
    ctl.gamma = gamma
    ctl.K_cont = K
    return ctl
