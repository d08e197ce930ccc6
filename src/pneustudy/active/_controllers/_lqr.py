"""State feedback on a Kalman estimate, and the LQR built on it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..._validate import check_nonneg, check_positive
from .._design_model import DesignModel, design_model
from .._plants import Plant
from ._base import Controller, Measurement, check_int, check_keys, with_settings
from ._design import kalman_filter, lqr_gain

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


#: Keys of the LQR (and MPC) ``weights``: the keyword arguments of :func:`lqr_gain`.
LQR_WEIGHT_KEYS = ("q_v", "q_a", "q_z", "r", "q_extra", "r_du")
#: Keys of the valve LQR's ``guard``.
LQR_GUARD_KEYS = tuple(LQR_VALVE_GUARD)


@dataclass(frozen=True)
class LQRSettings:
    """Settings of :class:`LQR` (``LQR(plant, LQRSettings(order=3))`` or ``order=3``).

    Attributes
    ----------
    weights : dict, optional
        Overrides of ``LQR_WEIGHTS`` of the actuator's family, keys ``q_v, q_a, q_z, r, q_extra,
        r_du`` of :func:`lqr_gain` (``q_v`` in (m/s)^-2, ``r`` in N^-2 or (kg/s)^-2, each
        number ``>= 0``; ``q_extra`` a dict ``{output name: weight}``).
    order : int
        Oustaloup order of the design model, 1..50.
    kf : dict, optional
        Keyword arguments of :func:`kalman_filter` (``q_v``, ``q_frac``, ``q_p``).
    feedforward : bool
        Keep the LQR gain on the bogie-velocity state (default False, see the code).
    guard : dict or None
        Valve only: limit guard of :meth:`LQR.command_bounds`, keys ``p_margin``, ``p_width``
        (Pa), ``z_margin``, ``z_width`` (m), each ``>= 0`` (widths ``> 0``); missing keys take
        ``LQR_VALVE_GUARD``; ``None`` switches it off. Default ``LQR_VALVE_GUARD``.
    """

    weights: dict | None = None
    order: int = 2
    kf: dict | None = None
    feedforward: bool = False
    guard: dict | None = field(default_factory=lambda: dict(LQR_VALVE_GUARD))

    def __post_init__(self) -> None:
        for k, v in (check_keys("weights", self.weights, LQR_WEIGHT_KEYS) or {}).items():
            if k != "q_extra":
                check_nonneg(f"weights.{k}", v)
        object.__setattr__(self, "order", check_int("order", self.order, 1, 50))
        check_keys("kf", self.kf, ("q_v", "q_frac", "q_p"))
        for k, v in (check_keys("guard", self.guard, LQR_GUARD_KEYS) or {}).items():
            unit = "Pa" if k.startswith("p_") else "m"
            (check_positive if k.endswith("width") else check_nonneg)(f"guard.{k}", v, unit=unit)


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
        ``weights`` by position (None: the settings'); ``weights=`` is an override of the
        field of :class:`LQRSettings`, as the other fields.
    settings : LQRSettings, optional
        Default ``LQRSettings()``.
    **overrides
        Fields of :class:`LQRSettings` (``weights``, ``order``, ``kf``, ``feedforward``,
        ``guard``).
    """

    name = "lqr"

    Settings = LQRSettings

    def __init__(self, plant: Plant, weights: dict | None = None, /, *, settings: LQRSettings | None = None,
                 **overrides) -> None:
        if weights is not None:
            overrides["weights"] = weights
        self.settings = st = with_settings(LQRSettings, settings, overrides)
        model = design_model(plant, order=st.order)
        super().__init__(plant, model, st.kf)
        # the guard closes the flow towards the chamber's limits: only an actuator that drives the pressure has them
        guard = st.guard
        self.guard = None if guard is None or plant.actuator.sealed else dict(LQR_VALVE_GUARD, **guard)
        self.weights = dict(LQR_WEIGHTS[plant.actuator.family], **(st.weights or {}))
        self.K, self.S, self.Q = lqr_gain(model, **self.weights)
        self.K = self.K[0]
        if not st.feedforward:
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
        if g is None:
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
