"""Open-loop optimal control with the disturbance known: the lower bound (private module)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._validate import check_nonneg
from . import Controller, with_settings
from ._base import check_int
from .._plants import Plant


def _response(plant: Plant, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact linear responses at ``omega``: ``X0 = (k_eff Xi + H_act U) / (m s^2 + M_c + k_eff)``.

    Returns ``(k_eff, H_act, D)`` with the true fractional power ``(j w)^a`` (no rational
    approximation). ``H_act`` is the actuator force per command: ``1/(tau s + 1)`` (force) or
    ``n A_ef lambda R T / (V s (tau_v s + 1))`` (valve: pressure integrates the flow).
    ``M_c = m0 s^2 Z_c / (Z_c + m0 s^2)`` is the payload seen through a compliant mount
    ``Z_c = k_c + c_c s`` (0 for a rigid mount, whose payload is in ``m``).
    """
    s = 1j * omega
    keff = plant.rig.dynamic_stiffness(s)
    H = plant.actuator.response(plant.rig, s)
    D = plant.m * s * s + keff
    if plant.has_mount:
        Zc = plant.k_mount + plant.c_mount * s
        D = D + plant.m_payload * s * s * Zc / (Zc + plant.m_payload * s * s)
    return keff, H, D


def ocp_periodic(plant: Plant, freq_hz: float, amplitude: float = 5e-3, *, harmonics: int = 15,
                 points: int = 160, r: float | None = None) -> dict:
    """Best periodic command for a known sinusoidal bogie motion on the linear plant.

    The steady state of the linearised rig under ``Xi = X (1 - cos w t)`` and a periodic
    command ``u(t) = sum_{k=1}^{K} a_k cos(k w t) + b_k sin(k w t)`` is exact in the frequency
    domain, with the true fractional stiffness ``k + n b (j k w)^a`` (no Oustaloup). Minimise
    the mean square platform velocity ``1/2 sum |V0_k|^2`` (+ ``r`` times the command's) over
    the ``2K`` coefficients subject to ``|u| <= limit``, ``|u'| <= rate_max`` (force
    actuator) and ``|z| <= stroke`` at ``points`` instants per period: a dense QP solved by
    casadi ``conic`` (daqp). The command knows the future and the model has no noise or
    delay: no causal controller on this plant does better (up to the harmonic truncation
    and the sampled constraints).

    Parameters
    ----------
    plant : Plant
    freq_hz : float
        Excitation frequency (Hz).
    amplitude : float
        Bogie displacement amplitude (m).
    harmonics : int
        ``K >= 1``.
    points : int
        Constraint instants per period, ``>= 8``.
    r : float, optional
        Command weight; default a regulariser ``1e-8 (X w / limit)^2``.

    Returns
    -------
    dict
        ``a``, ``b`` (coefficients), ``T_pct``, ``peak_u`` (command), ``peak_z`` (m),
        ``status``, and ``u(t)``: a callable evaluating the command.
    """
    import casadi as ca

    if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)) or harmonics < 1:
        raise ValueError(f"harmonics: {harmonics!r} is out of range; allowed an integer >= 1")
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 8:
        raise ValueError(f"points: {points!r} is out of range; allowed an integer >= 8")
    if not freq_hz > 0:
        raise ValueError(f"freq_hz: {freq_hz!r} is out of range; allowed (0, inf) Hz")
    K = int(harmonics)
    w = 2 * math.pi * freq_hz
    kk = np.arange(1, K + 1)
    keff, H, D = _response(plant, kk * w)
    Xi1 = -amplitude  # Xi = X - X cos(w t): the k = 1 phasor is -X
    X0_free = np.zeros(K, complex)
    X0_free[0] = keff[0] * Xi1 / D[0]
    X0_u = H / D  # per unit phasor U_k = a_k - j b_k
    V0_free = 1j * kk * w * X0_free
    V0_u = 1j * kk * w * X0_u
    Z_free = X0_free.copy()
    Z_free[0] -= Xi1
    Z_u = X0_u
    lim = plant.limit
    # decision vector c = [a_1..a_K, b_1..b_K] / lim ; U_k = lim (a_k - j b_k)
    # V0_k = V0_free_k + V0_u_k lim (a_k - j b_k)
    n = 2 * K
    Hq = np.zeros((n, n))
    g = np.zeros(n)
    vref = amplitude * w
    r = 1e-8 * (vref / lim) ** 2 if r is None else r
    for k in range(K):
        cu = V0_u[k] * lim
        # |V0|^2 = |f + cu (a - j b)|^2 ; d/da, d/db
        ca_, cb_ = cu, -1j * cu
        f = V0_free[k]
        Hq[k, k] += abs(ca_) ** 2 + r * lim**2
        Hq[K + k, K + k] += abs(cb_) ** 2 + r * lim**2
        cross = (ca_ * np.conj(cb_)).real
        Hq[k, K + k] += cross
        Hq[K + k, k] += cross
        g[k] += (f * np.conj(ca_)).real
        g[K + k] += (f * np.conj(cb_)).real
    Hq /= vref**2
    g /= vref**2
    tj = np.arange(points) / (points * freq_hz)
    C = np.cos(np.outer(tj, kk * w))
    S = np.sin(np.outer(tj, kk * w))
    rows = [np.hstack([C, S])]
    lo, hi = [-np.ones(points)], [np.ones(points)]
    if math.isfinite(plant.actuator.slew_limit):
        rows.append(np.hstack([-S * kk * w, C * kk * w]) * lim / plant.actuator.slew_limit)
        lo.append(-np.ones(points))
        hi.append(np.ones(points))
    # z(t) = Re(sum Z_k e^{j k w t}) = sum Re(Z_free) cos - Im(Z_free) sin + lim(...)
    zf = C @ Z_free.real - S @ Z_free.imag
    # Z_u (a - j b) e^{jkwt}: Re = a (Re Zu cos - Im Zu sin) + b (Im Zu cos + Re Zu sin)
    Za = (C * Z_u.real - S * Z_u.imag) * lim
    Zb = (C * Z_u.imag + S * Z_u.real) * lim
    rows.append(np.hstack([Za, Zb]) / plant.stroke)
    lo.append((-plant.stroke - zf) / plant.stroke)
    hi.append((plant.stroke - zf) / plant.stroke)
    A = np.vstack(rows)
    Hs, As = ca.DM(2.0 * 0.5 * (Hq + Hq.T)), ca.DM(A)
    solver = ca.conic("ocp", "daqp", {"h": Hs.sparsity(), "a": As.sparsity()}, {"error_on_fail": False})
    sol = solver(h=Hs, g=2.0 * g, a=As, lba=np.concatenate(lo), uba=np.concatenate(hi))
    c = np.asarray(sol["x"]).ravel()
    a, b = c[:K] * lim, c[K:] * lim
    V0 = V0_free + V0_u * (a - 1j * b)
    T = math.sqrt(0.5 * np.sum(np.abs(V0) ** 2)) / (vref / math.sqrt(2.0))
    z = zf + Za @ c[:K] + Zb @ c[K:]

    def u_of_t(t):
        t = np.asarray(t, float)
        return np.cos(np.multiply.outer(t, kk * w)) @ a + np.sin(np.multiply.outer(t, kk * w)) @ b

    return {"a": a, "b": b, "T_pct": 100.0 * T, "peak_u": float(np.max(np.abs(C @ a + S @ b))),
            "peak_z": float(np.max(np.abs(z))), "status": solver.stats().get("return_status", ""),
            "u": u_of_t}


@dataclass(frozen=True)
class OCPSettings:
    """Settings of :class:`OpenLoopOCP` (``OpenLoopOCP(plant, OCPSettings(harmonics=9))`` or ``harmonics=9``).

    Attributes
    ----------
    harmonics : int
        Harmonics ``K`` of the periodic command, an integer ``>= 1`` (see :func:`ocp_periodic`).
    r : float, optional
        Command weight of :func:`ocp_periodic`, ``>= 0`` (in (m/s)^2 per command unit squared,
        relative to the bogie velocity); default (None) the regulariser ``1e-8 (X w / limit)^2``.
    """

    harmonics: int = 15
    r: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "harmonics", check_int("harmonics", self.harmonics, 1))
        if self.r is not None:
            object.__setattr__(self, "r", check_nonneg("r", self.r))


class OpenLoopOCP(Controller):
    """Replay of :func:`ocp_periodic` on the plant: the lower bound, not a causal controller.

    :func:`pneustudy.active.closed_loop` calls :meth:`prepare` with the excitation before the
    run; the controller then ignores the measurements and plays the optimal periodic command
    (shifted by the loop delay). On the nonlinear plant it lands close to, not exactly on,
    the linear bound; ``bound_pct`` keeps the bound itself.

    Parameters
    ----------
    plant : Plant
    settings : OCPSettings, optional
        Default ``OCPSettings()``.
    **overrides
        Fields of :class:`OCPSettings` (``harmonics``, ``r``).
    """

    name = "ocp"

    Settings = OCPSettings

    def __init__(self, plant: Plant, settings: OCPSettings | None = None, **overrides) -> None:
        super().__init__(plant)
        self.settings = st = with_settings(OCPSettings, settings, overrides)
        self.harmonics = st.harmonics
        self.r = st.r
        self.solution: dict | None = None
        self.bound_pct = math.nan
        self._f = None

    def prepare(self, excitation) -> None:
        """Solve the OCP for ``excitation`` (a :class:`~pneustudy.active.Sine`).

        Parameters
        ----------
        excitation : Sine
        """
        self._f = excitation.freq_hz
        self.solution = ocp_periodic(self.plant, excitation.freq_hz, excitation.amplitude,
                                     harmonics=self.harmonics, r=self.r)
        self.bound_pct = self.solution["T_pct"]

    def __call__(self, t: float, meas) -> float:
        if self.solution is None:
            raise ValueError("ocp: call prepare(excitation) first (closed_loop does)")
        ta = t + self.plant.sensors.delay_steps * self.plant.Ts
        return float(self.solution["u"](ta))
