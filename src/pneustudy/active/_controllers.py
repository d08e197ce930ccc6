"""The controller interface and the classical (linear) controllers (private module).

A controller maps what a real rig measures to the actuator command once per control period:

``u = controller(t, meas)``

with ``meas`` a :class:`Measurement` (platform and bogie acceleration, relative displacement,
chamber pressure, all noisy and sampled) and ``u`` the force command (N, force actuator) or
the mass-flow command (kg/s, valve). It may hold state; ``reset()`` is called before each run.
A plain function ``f(t, meas) -> u`` is accepted too (see :func:`as_controller`).

Every built-in linear controller is a :class:`LinearController`: a discrete state-space system
from the measurement vector ``y = [a0, ai, z, p - P_eq]`` to ``u``, so that the closed loop on
the linear model can be formed and its poles checked (:func:`pneustudy.active.closed_loop_poles`).
"""

from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple, Protocol, runtime_checkable

import numpy as np
import scipy.linalg

from .. import laws
from .._validate import check_nonneg, check_positive, check_range
from ._riccati import solve_dare
from ._plants import R_AIR, T_SUPPLY, DesignModel, Plant, design_model, valve_capacity


class Measurement(NamedTuple):
    """One sample of the rig's sensors (SI, noisy).

    Attributes
    ----------
    a0 : float
        Platform acceleration (m/s^2).
    ai : float
        Bogie acceleration (m/s^2).
    z : float
        Relative displacement ``X0 - Xi`` (m), 0 at the static equilibrium.
    p : float
        Chamber pressure (Pa, absolute).
    ap : float
        Payload acceleration (m/s^2), an optional second accelerometer on the payload (with a
        rigid mount the platform's); no built-in controller uses it. Default nan.
    """

    a0: float
    ai: float
    z: float
    p: float
    ap: float = math.nan


@runtime_checkable
class ControllerProtocol(Protocol):
    """What :func:`pneustudy.active.closed_loop` needs: ``reset()`` and ``__call__(t, meas)``."""

    def reset(self) -> None:
        """Forget all internal state before a run."""

    def __call__(self, t: float, meas: Measurement) -> float:  # pragma: no cover - protocol
        ...


class Controller:
    """Base class of the built-in controllers.

    Subclasses implement ``__call__(t, meas)`` and, when they hold state, :meth:`reset`.
    The evaluation reads ``name``, ``failures`` and ``solve_times`` if present.

    Parameters
    ----------
    plant : Plant
        The plant the controller was designed for (its actuator fixes the command's unit).

    Attributes
    ----------
    name : str
        Short name shown in results.
    plant : Plant
    failures : int
        Solver failures in the last run (optimisation-based controllers).
    solve_times : list of float
        Wall time of each optimisation solve in the last run (s).
    """

    name = "controller"

    def __init__(self, plant: Plant) -> None:
        if not isinstance(plant, Plant):
            raise ValueError(f"plant: expected a Plant, got {type(plant).__name__}")
        self.plant = plant
        self.failures = 0
        self.solve_times: list[float] = []

    def reset(self) -> None:
        """Forget the internal state and the statistics of the previous run."""
        self.failures = 0
        self.solve_times = []

    def __call__(self, t: float, meas: Measurement) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def linear_system(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Discrete ``(A, B, C, D)`` from ``y = [a0, ai, z, p - P_eq]`` to ``u``, or None if nonlinear."""
        return None

    def command_bounds(self, meas: Measurement) -> tuple[float, float]:
        """Deliverable command range: the actuator limit; for the valve also its capacity.

        The valve cannot exhaust more than the ISO 6358 flow to ambient at the measured
        pressure (nor fill faster than from the supply); commanding more would make the
        delivered flow asymmetric and let the mean pressure drift. Clipping to what can be
        delivered keeps the model's record of the applied command true.

        Parameters
        ----------
        meas : Measurement
        """
        lim = self.plant.limit
        if self.plant.actuator != "valve":
            return -lim, lim
        q_in, q_out = valve_capacity(self.plant, meas.p)
        return -min(lim, 0.9 * float(q_out)), min(lim, 0.9 * float(q_in))


class FunctionController(Controller):
    """Wrap a plain function ``f(t, meas) -> u`` as a controller (no state, no reset).

    Parameters
    ----------
    func : callable
        ``func(t, meas)``; ``meas`` is a :class:`Measurement`.
    name : str, optional
        Default: the function's ``__name__``.
    """

    def __init__(self, func: Callable[[float, Measurement], float], name: str | None = None) -> None:
        self.func = func
        self.name = name or getattr(func, "__name__", "function")
        self.failures = 0
        self.solve_times = []
        self.plant = None  # type: ignore[assignment]

    def __call__(self, t: float, meas: Measurement) -> float:
        return self.func(t, meas)


def as_controller(obj: Any, name: str | None = None) -> Any:
    """Return ``obj`` if it has ``reset`` and is callable, wrap a plain function, else raise.

    Parameters
    ----------
    obj : object
        A controller (``reset()`` and ``__call__(t, meas)``) or a function ``f(t, meas)``.
    name : str, optional
        Name for a wrapped function.
    """
    if callable(obj) and callable(getattr(obj, "reset", None)):
        return obj
    if callable(obj):
        return FunctionController(obj, name)
    raise ValueError(f"controller: expected a callable f(t, meas) or an object with reset() and "
                     f"__call__(t, meas), got {type(obj).__name__}")


# -------------------------------------------------------------------------------------------
# linear controllers
# -------------------------------------------------------------------------------------------

class LinearController(Controller):
    """A discrete linear controller ``x+ = A x + B y``, ``u = C x + D y`` on ``y = [a0, ai, z, p - P_eq]``.

    The command is clipped to the actuator limit (what any implementation does before the
    amplifier); the clipping is the only nonlinearity. The pressure channel is tared: the
    first pressure sample after ``reset()`` (the rig at rest) is the reference, so that a
    design keeps working when the operator sets another static pressure.

    Parameters
    ----------
    plant : Plant
    A, B, C, D : array_like
        Controller matrices; ``B`` has 4 columns, ``C`` and ``D`` one row.
    name : str
        Name shown in results.
    clip : bool
        Clip ``u`` to ``+-plant.limit`` (default True).
    """

    def __init__(self, plant: Plant, A, B, C, D, name: str = "linear", clip: bool = True) -> None:
        super().__init__(plant)
        self.A = np.atleast_2d(np.asarray(A, float))
        self.B = np.atleast_2d(np.asarray(B, float))
        self.C = np.atleast_2d(np.asarray(C, float))
        self.D = np.atleast_2d(np.asarray(D, float))
        n = self.A.shape[0] if self.A.size else 0
        if self.B.shape != (n, 4) and n:
            raise ValueError(f"B: expected shape ({n}, 4), got {self.B.shape}")
        if self.D.shape != (1, 4):
            raise ValueError(f"D: expected shape (1, 4), got {self.D.shape}")
        self.n = n
        self.name = name
        self.clip = clip
        self._x = np.zeros(n)
        self._y = np.zeros(4)
        self._c = self.C.reshape(-1)
        self._d = self.D.reshape(-1)

    def reset(self) -> None:
        """Zero the controller state and forget the pressure tare."""
        super().reset()
        self._x = np.zeros(self.n)
        self._p0 = None

    def __call__(self, t: float, meas: Measurement) -> float:
        if self._p0 is None:  # tare: the static pressure found at start-up is the reference
            self._p0 = meas.p
        y = self._y
        y[0] = meas.a0
        y[1] = meas.ai
        y[2] = meas.z
        y[3] = meas.p - self._p0
        if self.n:
            u = float(self._c @ self._x + self._d @ y)
            self._x = self.A @ self._x + self.B @ y
        else:
            u = float(self._d @ y)
        if self.clip:
            lim = self.plant.limit
            u = -lim if u < -lim else (lim if u > lim else u)
        return u

    def linear_system(self):
        """``(A, B, C, D)`` of the controller (without the clipping)."""
        n = self.n
        return (self.A.reshape(n, n), self.B.reshape(n, 4), self.C.reshape(1, n), self.D.reshape(1, 4))


def _leaky_integrator(Ts: float, leak_hz: float) -> tuple[float, float]:
    """``v+ = a v + Ts x`` (Euler) with ``a = exp(-2 pi leak_hz Ts)``."""
    return math.exp(-2 * math.pi * leak_hz * Ts), Ts


class Passive(LinearController):
    """No actuation: ``u = 0`` (the valve stays shut, the voice coil idle): the passive spring.

    Parameters
    ----------
    plant : Plant
    """

    def __init__(self, plant: Plant) -> None:
        super().__init__(plant, np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)), np.zeros((1, 4)),
                         name="passive")


def _pressure_servo(plant: Plant, bandwidth_hz: float, zdot_hz: float):
    """Discrete servo from ``[y, F*]`` to the valve flow command for a force demand ``F*``.

    ``mdot = (V_eq / (lambda R T)) omega_p (P* - P) + (P_eq V_slope / (R T)) z'_f``: a
    proportional pressure loop of bandwidth ``omega_p`` on the pressure that makes the gas
    force equal ``F*`` (``P* = P_eq + F* / (n A_ef)``), plus the flow that keeps the
    pressure constant while the volume changes (it cancels the gas stiffness); ``z'_f`` is
    the rate of the measured ``z`` through a first-order filter at ``zdot_hz``.

    Returns ``(A, B, C, D)`` with 5 inputs ``[a0, ai, z, dp, F*]``.
    """
    Ts = plant.Ts
    wp = 2 * math.pi * bandwidth_hz
    kp = plant.V_eq / (plant.lam * R_AIR * T_SUPPLY) * wp
    kv = plant.P_eq * plant.V_slope / (R_AIR * T_SUPPLY)
    # filtered derivative: zf+ = a zf + (1-a) z ; z'_f = (z - zf) * (1 - a) / Ts ... use a
    # first-order "dirty derivative": d = wd (z - zf), zf+ = zf + Ts wd (z - zf) (stable for wd Ts < 2)
    wd = 2 * math.pi * zdot_hz
    A = np.array([[1.0 - Ts * wd]])
    B = np.array([[0.0, 0.0, Ts * wd, 0.0, 0.0]])
    C = np.array([[-kv * wd]])
    D = np.array([[0.0, 0.0, kv * wd, -kp, kp / (plant.n * plant.A_ef)]])
    return A, B, C, D


def compose_force_law(plant: Plant, A1, B1, C1, D1, name: str, servo_hz: float = 25.0,
                       zdot_hz: float = 80.0) -> LinearController:
    """A force law ``y -> F*`` directly (force plant) or through the pressure servo (valve)."""
    if plant.actuator == "force":
        return LinearController(plant, A1, B1, C1, D1, name=name)
    As, Bs, Cs, Ds = _pressure_servo(plant, servo_hz, zdot_hz)
    n1, n2 = A1.shape[0], As.shape[0]
    # servo input [y, F*], F* = C1 x1 + D1 y
    Bs_y, Bs_f = Bs[:, :4], Bs[:, 4:5]
    Ds_y, Ds_f = Ds[:, :4], Ds[:, 4:5]
    A = np.zeros((n1 + n2, n1 + n2))
    A[:n1, :n1] = A1
    A[n1:, :n1] = Bs_f @ C1
    A[n1:, n1:] = As
    B = np.vstack([B1, Bs_y + Bs_f @ D1])
    C = np.hstack([Ds_f @ C1, Cs])
    D = Ds_y + Ds_f @ D1
    return LinearController(plant, A, B, C, D, name=name)


def skyhook(plant: Plant, c: float | None = None, *, leak_hz: float = 0.3, servo_hz: float = 25.0
            ) -> LinearController:
    """Skyhook damping ``F = -c v0`` with ``v0`` the leaky integral of the measured acceleration.

    Karnopp's skyhook: a damper to an inertial reference. The absolute velocity is not
    measurable, so ``v0`` is integrated from the platform accelerometer with a leak at
    ``leak_hz`` (a high-pass; 0.3 Hz costs 17 degrees of phase at 1 Hz). For the valve the
    force demand goes through a pressure servo of bandwidth ``servo_hz``.

    Parameters
    ----------
    plant : Plant
    c : float, optional
        Skyhook gain (N s/m); default 7000 (force) or 1200 (valve), chosen for a phase
        margin of about 35 degrees with the one-sample delay (force) or the 5 ms valve lag.
        With a compliant payload mount the force loop crosses over on the light platform
        alone (``plant.m``): the default force gain is then 1500 (gain margin about 1.6; the
        loop goes unstable near 2300).
    leak_hz : float
        Corner of the integrator leak (Hz).
    servo_hz : float
        Valve only: bandwidth of the pressure servo (Hz).
    """
    if c is None:
        c = (1500.0 if plant.has_mount else 7000.0) if plant.actuator == "force" else 1200.0
    else:
        c = check_nonneg("c", c, unit="N*s/m")
    a, b = _leaky_integrator(plant.Ts, check_positive("leak_hz", leak_hz, unit="Hz"))
    # v+ = a v + Ts a0 ; F = -c (a v + Ts a0) (uses the newest sample)
    A1 = np.array([[a]])
    B1 = np.array([[b, 0.0, 0.0, 0.0]])
    C1 = np.array([[-c * a]])
    D1 = np.array([[-c * b, 0.0, 0.0, 0.0]])
    ctl = compose_force_law(plant, A1, B1, C1, D1, "skyhook", servo_hz)
    return ctl


def pid(plant: Plant, kp: float | None = None, ki: float | None = None, kd: float | None = None,
        *, k_comp: float | None = None, leak_hz: float = 0.3, d_hz: float = 60.0,
        servo_hz: float = 25.0) -> LinearController:
    """PID on the platform's absolute velocity, plus a partial cancellation of the spring stiffness.

    ``F = -(kp v0 + ki x0 + kd a0_f) + k_comp z_hp``: proportional on velocity (skyhook
    damping), integral (a "sky spring" to the inertial frame, with ``x0`` the leaky integral
    of ``v0``), derivative (added inertia, ``a0_f`` the acceleration through a first-order
    filter at ``d_hz``), and a positive feedback of the high-passed relative displacement
    that removes part of the spring's stiffness (``k_comp`` below the smallest static
    stiffness on the operating grid keeps the spring stable).

    Parameters
    ----------
    plant : Plant
    kp, ki, kd : float, optional
        Gains (N s/m, N/m, kg). Defaults (force): 6000, 2e4, 2.0 on a rigid mount, 1800,
        1.2e4, 0 with a compliant payload mount (the velocity loop then crosses over on the
        light platform alone and the delay caps ``kp`` near 2300; gain margin about 1.3);
        (valve): 1000, 4000, 0.
    k_comp : float, optional
        Stiffness compensation (N/m); default 0.6 (rigid mount) or 0.75 (compliant mount) of
        the plant's static stiffness (force) or 0.8 of its rubber stiffness (valve; the gas
        stiffness is removed by the servo).
    leak_hz, d_hz : float
        Integrator leak and derivative filter corners (Hz).
    servo_hz : float
        Valve only: pressure servo bandwidth (Hz).
    """
    force = plant.actuator == "force"
    light = force and plant.has_mount
    kp = ((1800.0 if light else 6000.0) if force else 1000.0) if kp is None else check_nonneg("kp", kp)
    ki = ((1.2e4 if light else 2e4) if force else 4000.0) if ki is None else check_nonneg("ki", ki)
    kd = ((0.0 if light else 2.0) if force else 0.0) if kd is None else check_nonneg("kd", kd)
    if k_comp is None:
        k_comp = (0.75 if light else 0.6) * plant.k_static if force else 0.8 * plant.k_rubber
    Ts = plant.Ts
    a, _ = _leaky_integrator(Ts, leak_hz)
    ad = math.exp(-2 * math.pi * d_hz * Ts)
    ah = math.exp(-2 * math.pi * 0.5 * Ts)  # high-pass of z at 0.5 Hz: z_hp = z - zl
    # states: v (leaky int of a0), x (leaky int of v), af (filtered a0), zl (low-passed z)
    A1 = np.array([[a, 0, 0, 0], [Ts * a, a, 0, 0], [0, 0, ad, 0], [0, 0, 0, ah]])
    B1 = np.array([[Ts, 0, 0, 0], [Ts * Ts, 0, 0, 0], [1 - ad, 0, 0, 0], [0, 0, 1 - ah, 0]])
    # outputs from the updated states (x+ = A x + B y) to use the newest sample
    Cx = np.array([[-kp, -ki, -kd, -k_comp]])
    Dx = np.array([[0, 0, k_comp, 0]])
    C1 = Cx @ A1
    D1 = Cx @ B1 + Dx
    return compose_force_law(plant, A1, B1, C1, D1, "pid", servo_hz)


# -------------------------------------------------------------------------------------------
# LQR + Kalman filter
# -------------------------------------------------------------------------------------------

def _meas_rows(model: DesignModel, actuator: str) -> tuple[np.ndarray, list[int]]:
    """Observer output matrix for ``[a0, z, (p)]`` and the indices into ``y = [a0, ai, z, dp]``."""
    rows = [model.out["a0"], model.out["z"]]
    idx = [0, 2]
    if actuator == "valve":
        rows.append(model.out["p"])
        idx.append(3)
    return np.vstack(rows), idx


def kalman_filter(plant: Plant, model: DesignModel, *, q_v: float = 1.0, q_frac: float = 1e-10,
                  q_p: float = 1e4) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Stationary Kalman gain (current-estimate form) for the design model.

    The filter's Riccati equation is solved by :func:`pneustudy.active._riccati.solve_dare`
    (the first accurate of scipy's balanced solver, slycot and scipy's plain one, judged by
    the residual and the estimator's spectral radius), so the gain does not depend on the
    BLAS kernel.

    The measured bogie acceleration is an input of the model; its sensor noise becomes
    process noise on ``vi``. Other process noise: ``q_v`` on the platform acceleration (model
    error, friction; (m/s^2)^2 per sample), ``q_frac`` on the filter states, ``q_p`` on the
    chamber pressure (Pa^2 per sample, valve). Measurement noise from ``plant.sensors``.

    Parameters
    ----------
    plant : Plant
    model : DesignModel
    q_v, q_frac, q_p : float
        Process noise intensities.

    Returns
    -------
    M : numpy.ndarray
        Correction gain: ``x_hat = x_pred + M (y - C x_pred)``.
    C : numpy.ndarray
        Observer output matrix (rows ``a0, z`` and, for the valve, ``p``).
    idx : list of int
        Which entries of ``y = [a0, ai, z, dp]`` these rows are.
    """
    C, idx = _meas_rows(model, plant.actuator)
    s = plant.sensors
    rn = [s.acc_noise**2, s.z_noise**2] + ([s.p_noise**2] if plant.actuator == "valve" else [])
    nx = model.nx
    Ts = model.Ts
    qn = np.full(nx, 1e-16)
    qn[model.index("v0")] = q_v * Ts**2
    if "vp" in model.names:  # the payload on its mount: the same model error
        qn[model.index("vp")] = q_v * Ts**2
    qn[model.index("vi")] = (s.acc_noise * Ts) ** 2 + 1e-12
    for i, nm in enumerate(model.names):
        if nm.startswith("xf"):
            qn[i] = q_frac
        if nm == "dP":
            qn[i] = q_p
    S = state_scaling(model)
    Si = 1.0 / S
    As = model.A * Si[:, None] * S[None, :]
    Cs = C * S[None, :]
    sol = solve_dare(As.T, Cs.T, np.diag(qn * Si**2), np.diag(rn),
                     design=f"Kalman filter of the {plant.actuator} plant")
    P = sol.X * S[:, None] * S[None, :]
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + np.diag(rn))
    return M, C, idx


def lqr_gain(model: DesignModel, *, q_v: float, r: float, q_a: float = 0.0, q_z: float = 0.0,
             q_extra: dict | None = None, r_du: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LQR gain ``u = -K x`` on the design model (Riccati equation by ``solve_dare``, as the filter).

    Cost per sample: ``q_v v0^2 + q_a a0^2 + q_z z^2 + r u^2 + r_du (u - u_prev)^2``
    (+ ``q_extra`` on named rows of ``model.out``); ``v0`` is the absolute platform velocity.
    The rate term (a cross weight ``N`` in ``dlqr``) needs the delay state ``uprev``; it
    detunes the law at high frequency, where a saturated command only does harm.

    Parameters
    ----------
    model : DesignModel
    q_v, r : float
        Weights on the platform velocity ((m/s)^-2) and the command (N^-2 or (kg/s)^-2).
    q_a, q_z : float
        Weights on the platform acceleration and the relative displacement.
    q_extra : dict, optional
        ``{output name: weight}``.
    r_du : float
        Weight on the command change per sample (same units as ``r``).

    Returns
    -------
    K : numpy.ndarray
        Gain, shape ``(1, nx)``.
    S : numpy.ndarray
        Riccati solution (the terminal cost of the MPC).
    Q : numpy.ndarray
        State weight used.
    """
    o = model.out
    Q = q_v * np.outer(o["v0"], o["v0"]) + q_a * np.outer(o["a0"], o["a0"]) + q_z * np.outer(o["z"], o["z"])
    for k, wgt in (q_extra or {}).items():
        Q += wgt * np.outer(o[k], o[k])
    Sc = state_scaling(model)
    su = _INPUT_SCALE.get(model.names[model.npx - 1], 1.0)
    As = model.A / Sc[:, None] * Sc[None, :]
    Bs = model.B / Sc[:, None] * su
    Qs = Q * Sc[:, None] * Sc[None, :]
    Qs += 1e-9 * np.eye(model.nx) * np.trace(Qs) / model.nx
    Rs = np.array([[r * su * su]])
    Ns = np.zeros((model.nx, 1))
    if r_du > 0:
        if "uprev" not in model.names:
            raise ValueError("r_du: the design model has no 'uprev' state (delay 0)")
        iu = model.index("uprev")
        wd = r_du * su * su
        Qs[iu, iu] += wd
        Rs[0, 0] += wd
        Ns[iu, 0] = -wd
    sol = solve_dare(As, Bs, Qs, Rs, Ns, design=f"LQR on the design model ({model.names[model.npx - 1]} input)")
    Ks, Ss = sol.K, sol.X
    K = np.asarray(Ks) * su / Sc[None, :]
    S = np.asarray(Ss) / Sc[:, None] / Sc[None, :]
    return K, S, Q


#: Typical magnitudes of the design states (scaling of the Riccati equations only).
_SCALE = {"z": 1e-3, "v0": 0.05, "vi": 0.05, "ua": 100.0, "dP": 1e4, "md": 1e-3, "xf": 1e-3,
          "q": 1e-4, "vp": 0.05}
#: Command scale by the name of the last physical state (``ua``: N, ``md``: kg/s).
_INPUT_SCALE = {"ua": 100.0, "md": 1e-3}


def state_scaling(model: DesignModel) -> np.ndarray:
    """Diagonal scaling ``x = S x_s`` that brings the design states to order one."""
    su = _INPUT_SCALE.get(model.names[model.npx - 1], 1.0)
    out = []
    for nm in model.names:
        if nm == "uprev":
            out.append(su)
        else:
            out.append(_SCALE["xf"] if nm.startswith("xf") else _SCALE[nm])
    return np.array(out)


class ObserverController(Controller):
    """State feedback on a Kalman estimate of the design model's state (base of LQR and MPC).

    The estimator runs in current-estimate form: predict with the previous command, correct
    with the new measurement; the control law then sees ``x_hat``. Subclasses implement
    :meth:`law`.

    Parameters
    ----------
    plant : Plant
    model : DesignModel
    kf : dict, optional
        Keyword arguments of :func:`kalman_filter`.
    """

    def __init__(self, plant: Plant, model: DesignModel, kf: dict | None = None) -> None:
        super().__init__(plant)
        self.model = model
        self.M, self.Cy, self.yidx = kalman_filter(plant, model, **(kf or {}))
        self._y = np.zeros(4)
        self.reset()

    def reset(self) -> None:
        """Zero the estimate and the previous command."""
        super().reset()
        self.x = np.zeros(self.model.nx)
        self.u_prev = 0.0
        self.ai_prev = 0.0
        self._p0 = None

    def estimate(self, meas: Measurement) -> np.ndarray:
        """Predict with the last command, correct with ``meas``; returns the estimate.

        Parameters
        ----------
        meas : Measurement
        """
        m = self.model
        xp = m.A @ self.x + m.B[:, 0] * self.u_prev + m.G[:, 0] * self.ai_prev
        self.ai_prev = meas.ai
        if self._p0 is None:  # tare: the static pressure found at start-up is the reference
            self._p0 = meas.p
        y = self._y
        y[0], y[1], y[2], y[3] = meas.a0, meas.ai, meas.z, meas.p - self._p0
        innov = y[self.yidx] - self.Cy @ xp
        self.x = xp + self.M @ innov
        return self.x

    def law(self, x: np.ndarray) -> float:  # pragma: no cover - abstract
        """Command from the state estimate.

        Parameters
        ----------
        x : numpy.ndarray
        """
        raise NotImplementedError

    def __call__(self, t: float, meas: Measurement) -> float:
        x = self.estimate(meas)
        self._bounds = lo, hi = self.command_bounds(meas)
        u = self.law(x)
        u = lo if u < lo else (hi if u > hi else u)
        self.u_prev = u
        return u

    def observer_system(self, K: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` of estimator + linear law ``u = -K x_hat`` from ``y = [a0, ai, z, dp]``.

        Realisation state: ``[x_hat_{k-1}, ai_{k-1}]``.

        Parameters
        ----------
        K : numpy.ndarray
            Row gain on the estimate.
        """
        m = self.model
        n = m.nx
        K = K.reshape(1, n)
        ImMC = np.eye(n) - self.M @ self.Cy
        F = np.hstack([ImMC @ (m.A - m.B @ K), ImMC @ m.G])
        Sel = np.zeros((len(self.yidx), 4))
        for i, j in enumerate(self.yidx):
            Sel[i, j] = 1.0
        Bx = self.M @ Sel
        A = np.zeros((n + 1, n + 1))
        A[:n] = F
        B = np.zeros((n + 1, 4))
        B[:n] = Bx
        B[n, 1] = 1.0
        return A, B, -K @ F, -K @ Bx


#: LQR weights by actuator, chosen on the linear closed loop (see the chapter).
LQR_WEIGHTS = {
    "force": dict(q_v=1.0, q_a=0.0, q_z=0.0, r=1e-8),
    "valve": dict(q_v=1.0, q_a=0.0, q_z=0.0, r=1e1, q_extra={"p": 1e-10}),
}


#: Valve LQR limit guard (see :meth:`LQR.command_bounds`): exhaust closed 0.1 bar above
#: ambient (ramp 0.15 bar), exhaust/fill closed 5 mm before either end stop (ramp 4 mm).
LQR_VALVE_GUARD = dict(p_margin=1.0e4, p_width=1.5e4, z_margin=5.0e-3, z_width=4.0e-3)


class LQR(ObserverController):
    """LQR with a Kalman filter, fractional rubber by Oustaloup states.

    The design model (:func:`pneustudy.active.design_model`) includes the one-sample delay,
    the actuator lag and the measured bogie acceleration as a held disturbance state, so the
    gain has a feed-forward part. The cost weights the leaky absolute platform velocity, the
    platform acceleration and the command.

    Parameters
    ----------
    plant : Plant
    weights : dict, optional
        ``q_v, q_a, q_z, r`` of :func:`lqr_gain`; default ``LQR_WEIGHTS``.
    order : int
        Oustaloup order of the design model.
    kf : dict, optional
        Keyword arguments of :func:`kalman_filter`.
    feedforward : bool
        Keep the LQR gain on the bogie-velocity state (default False, see the code).
    guard : dict or None
        Valve only: limit guard of :meth:`command_bounds`, keys ``p_margin``, ``p_width``
        (Pa), ``z_margin``, ``z_width`` (m); ``None`` switches it off. Default
        ``LQR_VALVE_GUARD``.
    """

    name = "lqr"

    def __init__(self, plant: Plant, weights: dict | None = None, *, order: int = 2,
                 kf: dict | None = None, feedforward: bool = False,
                 guard: dict | None = LQR_VALVE_GUARD) -> None:
        model = design_model(plant, order=order)
        super().__init__(plant, model, kf)
        self.guard = None if guard is None else dict(LQR_VALVE_GUARD, **guard)
        self.weights = dict(LQR_WEIGHTS[plant.actuator], **(weights or {}))
        self.K, self.S, self.Q = lqr_gain(model, **self.weights)
        self.K = self.K[0]
        if not feedforward:
            # the disturbance state vi is uncontrollable; its "optimal" gain is computed for a
            # bogie velocity that only decays at the leak, i.e. for a different disturbance
            # than a vibration, and pushes the platform along with the bogie: drop it.
            self.K[model.index("vi")] = 0.0

    def command_bounds(self, meas: Measurement) -> tuple[float, float]:
        """The valve's deliverable range, closed towards a limit as the rig approaches it.

        At high frequency (100 Hz, 5 mm bogie) the high-gain law saturates the valve almost
        all the time, its effective gain collapses and the chamber loses air through the
        asymmetric, pressure-dependent flow: the platform sank by 20 mm and the pressure fell
        below ambient. The guard scales the exhaust side to zero as the measured pressure
        falls to ``p_atm + p_margin`` (linear over ``p_width``) or the stroke reaches
        ``-(stroke - z_margin)`` (over ``z_width``), and the filling side likewise towards
        ``+(stroke - z_margin)``. Inside the guard band nothing changes (the linear design
        and its poles are unaffected).

        Parameters
        ----------
        meas : Measurement
        """
        lo, hi = super().command_bounds(meas)
        g = self.guard
        if self.plant.actuator != "valve" or g is None:
            return lo, hi
        zc = self.plant.stroke - g["z_margin"]
        g_out = min(1.0, max(0.0, (meas.p - self.plant.p_atm - g["p_margin"]) / g["p_width"]))
        g_out = min(g_out, max(0.0, (meas.z + zc) / g["z_width"]))
        g_in = min(1.0, max(0.0, (zc - meas.z) / g["z_width"]))
        return lo * g_out, hi * g_in

    def law(self, x: np.ndarray) -> float:
        """``u = -K x``.

        Parameters
        ----------
        x : numpy.ndarray
        """
        return -float(self.K @ x)

    def linear_system(self):
        """Estimator and gain as one discrete system (clipping ignored)."""
        return self.observer_system(self.K)


# the former private names (kept for code written against them)
_compose_force_law = compose_force_law
_state_scaling = state_scaling


def pressure_hold(plant: Plant, bandwidth_hz: float = 0.5) -> LinearController:
    """Valve: a slow proportional loop that holds the chamber at its static (tared) pressure.

    ``mdot = -(V_eq / (lambda R T)) 2 pi f_p (P - P_0)``: the chamber pressure returns to
    ``P_0`` with the time constant ``1 / (2 pi f_p)``, which keeps the mean pressure (and
    the platform's height) from drifting when the valve's capacity clips the flow
    asymmetrically; well above ``f_p`` the sealed spring is unchanged.

    Parameters
    ----------
    plant : Plant
        Valve plant.
    bandwidth_hz : float
        ``f_p`` (Hz).
    """
    if plant.actuator != "valve":
        raise ValueError("plant: pressure_hold needs the valve actuator; allowed actuator 'valve'")
    kp = plant.V_eq / (plant.lam * R_AIR * T_SUPPLY) * 2 * math.pi * check_positive(
        "bandwidth_hz", bandwidth_hz, unit="Hz")
    return LinearController(plant, np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)),
                            np.array([[0.0, 0.0, 0.0, -kp]]), name="pressure_hold")


# -------------------------------------------------------------------------------------------
# adaptive feed-forward of the measured bogie motion
# -------------------------------------------------------------------------------------------

class HarmonicTracker:
    """Frequency and phase of a vibration dominated by one frequency, from the bogie accelerometer.

    Per sample: ``v_i`` the leaky integral of the measured bogie acceleration (no offset:
    the acceleration has none), the frequency ``w`` from the zero crossings of ``v_i`` (the
    average of the last two half periods, hysteresis a tenth of the running amplitude,
    crossing instants interpolated), and from ``a_i`` and ``w v_i`` (the filters' response
    corrected at ``w``) the analytic signal ``c`` with ``a_i(t + s) ~ Re(c e^{jws})``: the
    harmonic prediction of the bogie acceleration. Used by :class:`BogieFeedforward` and
    by the MPC's disturbance model.

    Parameters
    ----------
    Ts : float
        Sample period (s).
    leak_hz : float
        Leak of the velocity integrator (Hz).
    f_range : tuple of float
        Frequencies (Hz) accepted; outside, the estimate is dropped (``omega`` nan).

    Attributes
    ----------
    omega : float
        Current estimate (rad/s), nan until two half periods have been seen.
    vi : float
        Leaky integral of the bogie acceleration (m/s).
    """

    def __init__(self, Ts: float, leak_hz: float = 0.05, f_range: tuple[float, float] = (0.3, 150.0)) -> None:
        self.Ts = Ts
        self.al = math.exp(-2 * math.pi * check_positive("leak_hz", leak_hz, unit="Hz") * Ts)
        self.f_range = f_range
        self.reset()

    def reset(self) -> None:
        """Forget the estimate and the integrator."""
        self.vi = 0.0
        self._sign = 0
        self._last = None
        self._halves: list[float] = []
        self._amp = 0.0
        self.omega = math.nan
        self.updated = False

    def update(self, t: float, ai: float) -> None:
        """Take the sample ``ai`` (m/s^2) at time ``t`` (s); ``updated`` says if ``omega`` changed.

        Parameters
        ----------
        t : float
        ai : float
        """
        self.updated = False
        v_prev = self.vi
        v = self.vi = self.al * v_prev + self.Ts * ai
        self._amp = max(abs(v), self._amp * math.exp(-self.Ts / 2.0))
        h = 0.1 * self._amp
        if self._sign >= 0 and v < -h:
            if self._sign > 0:
                self._cross(t - self.Ts, v_prev, v)
            self._sign = -1
        elif self._sign <= 0 and v > h:
            if self._sign < 0:
                self._cross(t - self.Ts, v_prev, v)
            self._sign = 1

    def _cross(self, t_prev: float, v_prev: float, v: float) -> None:
        tc = t_prev + self.Ts * (v_prev / (v_prev - v)) if v != v_prev else t_prev
        if self._last is not None:
            self._halves = (self._halves + [tc - self._last])[-2:]
            if len(self._halves) == 2:
                w = math.pi / (0.5 * (self._halves[0] + self._halves[1]))
                f = w / (2 * math.pi)
                self.omega = w if self.f_range[0] <= f <= self.f_range[1] else math.nan
                self.updated = True
        self._last = tc

    def analytic(self, ai: float) -> complex:
        """``c`` with ``a_i = Re(c)`` and ``w v_i = Re(h c)``, ``h`` the integrator's response at ``w``.

        Parameters
        ----------
        ai : float
            The current bogie acceleration sample (m/s^2).
        """
        w = self.omega
        h = w * self.Ts / (1 - self.al * np.exp(-1j * w * self.Ts))
        ci = (h.real * ai - w * self.vi) / h.imag
        return complex(ai, ci)


#: Default feedback of :class:`BogieFeedforward`: skyhook gain (N s/m) and integrator leak (Hz).
FF_SKYHOOK = dict(c=1000.0, leak_hz=0.05)
#: Default feedback of :class:`BogieFeedforward` on the valve: :func:`pressure_hold` bandwidth (Hz).
FF_PRESSURE_HOLD_HZ = 0.2


class BogieFeedforward(Controller):
    """Feedback law plus an adaptive feed-forward that cancels the force the bogie transmits.

    The spring passes the bogie motion to the platform as the force ``K(s) X_i`` with the
    dynamic stiffness ``K(jw) = k + n b (jw)^a`` (Eq 12, 27; ``k`` the static stiffness of
    the sealed chamber, the rubber and the support). The bogie is measured (accelerometer),
    so the actuator can supply ``-K(s) X_i`` and the platform no longer feels the bogie,
    whatever the payload (the payload's mount and mass do not enter the transmitted force).
    ``X_i`` itself is not usable: its double integral carries every offset of the bogie's
    mean position, and a high-pass that removes those fast enough distorts the phase at
    1-3 Hz. For a vibration dominated by one frequency ``w`` the displacement is
    ``-a_i / w^2``, so the feed-forward is computed in quadrature at the estimated frequency:

    ``u_ff = W(w) (g_1 a_i + g_2 w v_i)``

    (frequency and ``v_i`` from a :class:`HarmonicTracker`)

    with ``v_i`` the leaky integral of the measured bogie acceleration (no offset: ``a_i``
    has none) and ``g_1, g_2`` solved at ``w`` so that the pair delivers the complex gain
    ``K(jw) / w^2 * exp(jw tau) (1 + jw tau_force)``: the exact fractional stiffness (no
    rational approximation), the one-sample delay and the zero-order hold (``tau =
    (delay + 1/2) Ts``) and the current loop compensated, the leak of ``v_i`` and the
    low-pass on ``a_i`` (against its noise) corrected at ``w``. ``w`` is measured from the
    zero crossings of ``v_i`` (the average of the last two half periods, with a hysteresis of
    a tenth of the running amplitude); until two crossings have been seen the feed-forward is
    off.

    ``W(w) = min(1, budget f_max / |u_ff amplitude|)`` hands the high frequencies back to
    the passive spring: where cancelling the whole transmitted force would need more than
    the share ``budget`` of the actuator, the feed-forward cancels that share only (a real
    gain between 0 and 1 never makes the transmitted force larger). The chamber's gas
    stiffness is scheduled on the tared static pressure (``k_gas`` is proportional to it),
    so one design serves the whole pressure range. With ``linearise`` the spring's static
    nonlinearity (the polytropic chamber and the Eq 17 rubber at the measured ``z``, minus
    their linearisation) is cancelled as well.

    Parameters
    ----------
    plant : Plant
        Force plant.
    feedback : LinearController or None
        The feedback law that runs alongside (damping of what the feed-forward leaves);
        default :func:`skyhook` with ``FF_SKYHOOK`` (1000 N s/m, leak 0.05 Hz), which damps
        what the feed-forward leaves (above all the free vibration that a change of the
        bogie's mean position starts); it passes through a notch at the estimated
        frequency, which belongs to the feed-forward. ``None``: feed-forward only.
    budget : float
        Share of the force limit the feed-forward may use, in ``(0, 1]``.
    leak_hz : float
        Leak of the bogie-velocity integrator (Hz).
    lp_hz, lp_ratio : float
        Low-pass on the bogie acceleration against its noise: corner ``lp_ratio`` times the
        estimated frequency, at most ``lp_hz`` (Hz); its gain and phase are corrected at ``w``.
    f_range : tuple of float, optional
        Frequencies (Hz) at which the feed-forward acts; outside it is off. Default 0.3-150 Hz
        (force) or 0.3 Hz to 1.5 times the spool corner ``1 / (2 pi tau_valve)`` (valve,
        48 Hz by default): beyond it the flow per newton grows with the square of the
        frequency and the rectified pressure pumping outweighs what is left to gain.
    linearise : bool
        Cancel the static nonlinearity of the spring (default True).
    notch_q : float or None
        Quality factor of the notch on the feedback at the estimated frequency (``None``: no
        notch).

    Attributes
    ----------
    freq_hz : float
        The frequency estimate (Hz) at the end of the last run (nan before two crossings).
    """

    name = "ff"

    def __init__(self, plant: Plant, feedback: LinearController | None | str = "default", *,
                 budget: float = 0.8, leak_hz: float = 0.05, lp_hz: float = 150.0, lp_ratio: float = 3.0,
                 f_range: tuple[float, float] | None = None, linearise: bool = True,
                 notch_q: float | None = 1.0) -> None:
        super().__init__(plant)
        self.notch_q = None if notch_q is None else check_positive("notch_q", notch_q)
        if isinstance(feedback, str):
            if feedback != "default":
                raise ValueError(f"feedback: {feedback!r} is not allowed; allowed a LinearController or None")
            if plant.actuator == "force":
                feedback = skyhook(plant, FF_SKYHOOK["c"], leak_hz=FF_SKYHOOK["leak_hz"])
            else:
                feedback = pressure_hold(plant, FF_PRESSURE_HOLD_HZ)
        if feedback is not None and not isinstance(feedback, LinearController):
            raise ValueError(f"feedback: expected a LinearController or None, got {type(feedback).__name__}")
        self.feedback = feedback
        self.budget = check_range("budget", budget, 0, 1, lo_open=True)
        self.leak_hz = check_positive("leak_hz", leak_hz, unit="Hz")
        self.lp_hz = check_positive("lp_hz", lp_hz, unit="Hz")
        self.lp_ratio = check_positive("lp_ratio", lp_ratio)
        if f_range is None:
            f_range = (0.3, 150.0 if plant.actuator == "force" else 1.5 / (2 * math.pi * plant.tau_valve))
        lo, hi = (float(v) for v in f_range)
        if not 0 < lo < hi:
            raise ValueError(f"f_range: {f_range!r} is out of range; allowed 0 < low < high (Hz)")
        self.f_range = (lo, hi)
        self.linearise = bool(linearise)
        Ts = plant.Ts
        self._al = math.exp(-2 * math.pi * self.leak_hz * Ts)
        self._alp = math.exp(-2 * math.pi * self.lp_hz * Ts)
        self._tau = (plant.sensors.delay_steps + 0.5) * Ts
        self.tracker = HarmonicTracker(Ts, self.leak_hz, self.f_range)
        self.reset()

    # -- model ------------------------------------------------------------------------------
    def _k_static(self, p0: float) -> float:
        pl = self.plant
        return pl.k_gas * p0 / pl.P_eq + pl.k_rubber + pl.k_support

    def stiffness(self, omega: float, p0: float | None = None) -> complex:
        """Dynamic stiffness ``K(jw) = k + n b (jw)^a`` (N/m) at static pressure ``p0`` (Pa).

        Parameters
        ----------
        omega : float
            Angular frequency (rad/s).
        p0 : float, optional
            Static chamber pressure (Pa, absolute); default the design plant's.
        """
        pl = self.plant
        k = self._k_static(pl.P_eq if p0 is None else p0)
        return k + pl.n * pl.b * (1j * omega) ** pl.alpha

    def _nonlinear_rest(self, z: float, p0: float) -> float:
        """Spring force minus its linearisation at ``z`` (N): what ``linearise`` cancels."""
        pl = self.plant
        H = pl.L2 + z
        V = pl.V_con + pl.V_slope * H
        Fg = pl.n * laws.gas_force(laws.polytropic_pressure(p0, pl.V_eq, V, pl.lam), p0, pl.A_ef)
        c2, h0 = pl.c2_rub, pl.h0
        Fr = 0.0
        if H > h0 and pl.L2 > h0:
            Fr = pl.n * float(laws.rubber_elastic_force(H, pl.C_rub, c2, h0) - laws.rubber_elastic_force(pl.L2, pl.C_rub, c2, h0))
        return Fg + Fr + (self._k_static(p0) - pl.k_support) * z

    def actuator_inverse(self, omega: float) -> complex:
        """Command per newtons of force on the platform at ``omega``: the inverse actuator.

        Force actuator: ``1 + jw tau_force`` (the current loop). Valve: the flow that makes
        the chamber pressure, and so the gas force ``n A_ef dP``, follow:
        ``jw (1 + jw tau_valve) / (n A_ef lambda R T / V_eq)``.

        Parameters
        ----------
        omega : float
            Angular frequency (rad/s).
        """
        pl = self.plant
        if pl.actuator == "force":
            return 1 + 1j * omega * pl.tau_force
        return 1j * omega * (1 + 1j * omega * pl.tau_valve) / (pl.n * pl.A_ef * pl.gas_gain)

    def gains(self, omega: float, p0: float) -> tuple[float, float]:
        """``(g1, g2)`` of ``u_ff = g1 a_i_f + g2 w v_i`` at ``omega`` (rad/s), static pressure ``p0``.

        Parameters
        ----------
        omega : float
        p0 : float
        """
        pl = self.plant
        Ts = pl.Ts
        G = self.stiffness(omega, p0) / omega**2 * np.exp(1j * omega * self._tau) * self.actuator_inverse(omega)
        zz = np.exp(1j * omega * Ts)
        # discrete filters on the samples: ai_f = (1 - alp) / (1 - alp z^-1) ai ;
        # vi = Ts / (1 - al z^-1) ai, true vi = ai / (jw)
        h1 = (1 - self._alp) / (1 - self._alp / zz)
        h2 = omega * Ts / (1 - self._al / zz)
        M = np.array([[h1.real, h2.real], [h1.imag, h2.imag]])
        g = np.linalg.solve(M, np.array([G.real, G.imag]))
        return float(g[0]), float(g[1])

    # -- run ----------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the frequency estimate, the integrators and the tare."""
        super().reset()
        if self.feedback is not None:
            self.feedback.reset()
        self.tracker.reset()
        self._aif = 0.0
        self._p0 = None
        self._g = None
        self._omega = math.nan
        self.freq_hz = math.nan
        self._alp = math.exp(-2 * math.pi * self.lp_hz * self.plant.Ts)
        self._nb = None
        self._ns = [0.0, 0.0]

    def _frequency_changed(self) -> None:
        w = self.tracker.omega
        if not math.isfinite(w):
            self._omega, self._g = math.nan, None
            return
        f = w / (2 * math.pi)
        lp = min(self.lp_hz, self.lp_ratio * f)
        self._alp = math.exp(-2 * math.pi * lp * self.plant.Ts)
        self._omega = w
        self.freq_hz = f
        self._g = self.gains(w, self._p0)
        self._G = self.stiffness(w, self._p0) / w**2 * self.actuator_inverse(w)
        self._set_notch(w)

    def _set_notch(self, w: float) -> None:
        """Notch ``(s^2 + w^2) / (s^2 + (w/Q) s + w^2)`` at ``w``, Tustin with prewarping."""
        if self.notch_q is None:
            return
        Ts = self.plant.Ts
        if w * Ts >= 0.9 * math.pi:
            self._nb = None
            return
        K = w / math.tan(w * Ts / 2)
        w2, bw = w * w, w / self.notch_q
        a0 = K * K + bw * K + w2
        self._nb = ((K * K + w2) / a0, 2 * (w2 - K * K) / a0, (K * K + w2) / a0)
        self._na = (2 * (w2 - K * K) / a0, (K * K - bw * K + w2) / a0)

    def _notch(self, u: float) -> float:
        if self._nb is None:
            return u
        b0, b1, b2 = self._nb
        a1, a2 = self._na
        y = b0 * u + self._ns[0]
        self._ns = [b1 * u - a1 * y + self._ns[1], b2 * u - a2 * y]
        return y

    def __call__(self, t: float, meas: Measurement) -> float:
        pl = self.plant
        if self._p0 is None:
            self._p0 = meas.p
            self._ff_limit = pl.limit
            if pl.actuator == "valve":  # the narrow side of the valve at the static pressure
                lo, hi = self.command_bounds(meas)
                self._ff_limit = min(-lo, hi)
        u = float(self.feedback(t, meas)) if self.feedback is not None else 0.0
        u = self._notch(u)
        self._aif = self._alp * self._aif + (1 - self._alp) * meas.ai
        self.tracker.update(t, meas.ai)
        if self.tracker.updated:
            self._frequency_changed()
        v = self.tracker.vi
        if self._g is not None:
            w = self._omega
            g1, g2 = self._g
            uff = g1 * self._aif + g2 * w * v
            # amplitude of the full feed-forward at w (the quadrature pair's envelope)
            amp = abs(self._G) * math.hypot(self._aif, w * v)
            lim = self.budget * self._ff_limit
            W = 1.0 if amp <= lim else lim / amp
            u += W * uff
        if self.linearise and pl.actuator == "force":
            u -= self._nonlinear_rest(meas.z, self._p0)
        lo, hi = self.command_bounds(meas)
        return lo if u < lo else (hi if u > hi else u)

    def linear_system(self):
        """The feedback part (the feed-forward acts on the exogenous bogie motion: no loop poles).

        ``None`` without feedback. The static-nonlinearity cancellation has zero slope at
        equilibrium and does not enter.
        """
        if self.feedback is None:
            return (np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)), np.zeros((1, 4)))
        return self.feedback.linear_system()
