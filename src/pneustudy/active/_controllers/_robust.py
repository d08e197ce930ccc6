"""The robust controller: the bogie feed-forward with the spring's impedance identified online (private module).

:class:`~pneustudy.active.BogieFeedforward` cancels the force the bogie transmits with the
design model's dynamic stiffness ``K(jw)``; its residual is about ``T_passive |dK / K|``, so
a 10 % error in the rubber undoes it. :class:`RobustFeedforward` measures ``K`` at the
tracked tone instead. Newton's law on the moving bodies,

``m_p a_0 + m a_p = F_act + n A_ef dP - K_r z``

(platform and payload accelerations ``a_0``, ``a_p``, actuator force ``F_act``, the gas force
from the measured chamber pressure, the relative displacement ``z``), demodulated at the
tracked frequency gives the complex impedance of everything between bogie and platform that
is not gas (rubber, support, the friction's fundamental) as a ratio of two phasors, free of
the model: ``K_r = (F_act + n A_ef dP - m_p a_0 - m a_p) / z``. The masses enter only through
``a_0`` and ``a_p``, which the cancellation drives towards zero, so a wrong platform mass costs
little. The feed-forward then uses ``K = k_gas(p_0) + K_r``, blended with the design model's
``K_r`` while the estimate is young.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np

from ..._validate import check_positive, check_range
from . import BogieFeedforward, Measurement
from ._ff import FFSettings
from .._plants import Plant


@dataclass(frozen=True)
class RobustSettings(FFSettings):
    """Settings of :class:`RobustFeedforward`: those of :class:`~pneustudy.active.FFSettings` and these.

    Attributes
    ----------
    budget : float
        Share of the actuator limit the feed-forward may use, in ``(0, 1]`` (default 0.95,
        not the feed-forward's 0.8).
    memory : float
        Forgetting time of the phasor fit, in periods of the tone, ``> 0``.
    prior : float
        Weight of the design model, in periods of data, in ``[0, 1e6]`` (0: the estimate alone).
    update_every : int
        Samples between re-solving the gains, an integer ``>= 1``.
    retune : float
        Relative frequency change that restarts the estimate, in ``(0, 1)``.
    v_slip : float
        Platform velocity amplitude (m/s) above which the friction is taken as sliding, in ``[0, 1]``.
    z_hold_hz : float
        Valve: bandwidth (Hz) of the position loop on the low-passed height ``z``, in ``[0, 5]``;
        unused on the force actuator.
    tonal_min : float
        Least share of the bogie acceleration's variance that the tracked tone must explain
        for the feed-forward and the notch to act, in ``[0, 1]``.
    tonal_memory : float
        Periods over which that share is fitted, in ``[0.5, 100]``.
    tonal_hold : float
        Time (s) the tone must keep that share before the feed-forward acts, in ``[0, 10]``.
    """

    budget: float = 0.95  # the feed-forward's, with its own default
    # the identification of the impedance at the tone
    memory: float = 0.5
    prior: float = 0.5
    update_every: int = 5
    retune: float = 0.05
    v_slip: float = 1e-3
    # the valve's height loop
    z_hold_hz: float = 0.2
    # when the feed-forward acts: a tonal bogie motion
    tonal_min: float = 0.85
    tonal_memory: float = 4.0
    tonal_hold: float = 0.2

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "tonal_hold", check_range("tonal_hold", self.tonal_hold, 0, 10, unit="s"))
        put(self, "tonal_min", check_range("tonal_min", self.tonal_min, 0, 1))
        put(self, "tonal_memory", check_range("tonal_memory", self.tonal_memory, 0.5, 100, unit="periods"))
        put(self, "z_hold_hz", check_range("z_hold_hz", self.z_hold_hz, 0, 5, unit="Hz"))
        put(self, "v_slip", check_range("v_slip", self.v_slip, 0, 1, unit="m/s"))
        put(self, "memory", check_positive("memory", self.memory, unit="periods"))
        put(self, "prior", check_range("prior", self.prior, 0, 1e6))
        n = self.update_every
        if isinstance(n, bool) or int(n) != n or n < 1:
            raise ValueError(f"update_every: {n!r} is out of range; allowed an integer >= 1")
        put(self, "update_every", int(n))
        put(self, "retune", check_range("retune", self.retune, 0, 1, lo_open=True, hi_open=True))
        super().__post_init__()


class RobustFeedforward(BogieFeedforward):
    """Feed-forward of the bogie motion with the spring's complex impedance identified at the tone.

    Every sample the platform force balance ``r = n A_ef dP - m_p a_0 - m a_p``, the
    command ``u``, the relative displacement ``z`` and the accelerations are fitted, by least
    squares with exponential forgetting (``memory`` periods), as ``Re(X e^{j phi}) + offset``
    with ``phi`` the integral of the tracked frequency ``w``: their phasors at the tone (the
    offset takes the drift of the mean position). With the actuator's own response
    ``H(jw) = e^{-jw tau} / (1 + jw tau_force)`` (delay, hold, current loop) and the bearing's
    Coulomb friction by its describing function ``F_f = -(4/pi) F_fric V_0 / |V_0|`` (the
    design model's ``F_fric``, while the platform slides faster than ``v_slip``) the impedance estimate is
    ``K_r = (R + H U + F_f) / Z`` (force actuator; on the valve ``H = 0``: the pressure carries
    the actuator). It is blended with the design model's ``K_r`` with weight
    ``n_id / (n_id + prior)`` (``n_id`` the periods of data since the tone was found), and the
    feed-forward's gains are re-solved with it every ``update_every`` samples. A change of the
    tracked frequency by more than ``retune`` (relative) restarts the estimate. The feedback (skyhook on the force actuator, pressure hold on the
    valve) and the notch are those of :class:`BogieFeedforward`.

    Parameters
    ----------
    plant : Plant
        The design plant (the nominal member).
    settings : RobustSettings, optional
        Default ``RobustSettings()``.
    **overrides
        Fields of :class:`RobustSettings` (``memory``, ``prior``, ``update_every``,
        ``retune``, ``v_slip``, ``tonal_min``, ``tonal_memory``, ``tonal_hold``,
        ``z_hold_hz``, ``budget``) and of :class:`~pneustudy.active.FFSettings`
        (``feedback``, ``leak_hz``, ``lp_hz``, ``lp_ratio``, ``f_range``, ``linearise``,
        ``notch_q``).

    Attributes
    ----------
    K_id : complex
        The identified ``K_r`` (N/m) at the end of the last run (nan before the tone is found).
    tonal : bool
        Whether the bogie motion is dominated by the tracked tone (the feed-forward acts).
    """

    name = "robust"

    Settings = RobustSettings

    def __init__(self, plant: Plant, settings: RobustSettings | None = None, **overrides) -> None:
        super().__init__(plant, settings=settings, **overrides)
        st = self.settings
        self.tonal_hold = st.tonal_hold
        self.tonal_min = st.tonal_min
        self.tonal_memory = st.tonal_memory
        self.z_hold_hz = st.z_hold_hz
        self.v_slip = st.v_slip
        self.memory = st.memory
        self.prior = st.prior
        self.update_every = st.update_every
        self.retune = st.retune
        pl = self.plant
        self._m_pay = pl.mass_kg
        self._m_plat = pl.m_total - pl.mass_kg
        self._nA = pl.n * pl.A_ef
        self._f_df = 4.0 / math.pi * pl.F_fric
        # an actuator that drives the pressure (the valve): flow per metre of mean height error that
        # closes a position loop at z_hold_hz (at constant pressure dz/dt = R T mdot / (p A_ef n));
        # the pressure hold alone lets it drift. A force in parallel needs none.
        self._kz = 0.0 if pl.actuator.sealed else (2 * math.pi * self.z_hold_hz * pl.P_eq * pl.n * pl.A_ef
                                                   / pl.actuator.RT)
        self._alz = math.exp(-2 * math.pi * 2 * max(self.z_hold_hz, 1e-3) * pl.Ts)

    # -- model ------------------------------------------------------------------------------
    def model_rubber(self, omega: float) -> complex:
        """The design model's non-gas impedance ``k_rubber + k_support + n b (jw)^a`` (N/m).

        Parameters
        ----------
        omega : float
            Angular frequency (rad/s).
        """
        rig = self.plant.rig
        return rig.dynamic_stiffness(1j * omega) - rig.k_gas

    def actuator_response(self, omega: float) -> complex:
        """Force on the platform per newton commanded at ``omega``: delay, hold and current loop.

        Parameters
        ----------
        omega : float
            Angular frequency (rad/s).
        """
        return cmath.exp(-1j * omega * self._tau) * self.plant.actuator.response(self.plant.rig, 1j * omega)

    def stiffness(self, omega: float, p0: float | None = None) -> complex:
        """``k_gas(p0)`` plus the blended non-gas impedance at ``omega`` (N/m).

        Parameters
        ----------
        omega, p0
            As :meth:`BogieFeedforward.stiffness`.
        """
        kg = self._rig_at(self.plant.P_eq if p0 is None else p0).k_gas
        Km = self.model_rubber(omega)
        w_id = getattr(self, "_w_id", math.nan)
        if self._n_id > 0 and math.isfinite(w_id) and abs(omega - w_id) <= self.retune * w_id:
            a = self._n_id / (self._n_id + self.prior) if self.prior > 0 else 1.0
            return kg + (1 - a) * Km + a * self._K_est
        return kg + Km

    # -- run ----------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the estimate, the frequency, the integrators and the tare."""
        self._n_id = 0.0
        self._w_id = math.nan
        self._K_est = complex(math.nan, math.nan)
        self.K_id = complex(math.nan, math.nan)
        self._zf = 0.0
        super().reset()
        self._restart(math.nan)

    def _restart(self, w: float) -> None:
        self._w_id = w
        self._phi = 0.0
        self._S = np.eye(3) * 1e-9
        self._B = np.zeros((3, 5))
        self._theta = np.zeros((3, 5))  # rows: cos, sin, offset; columns: z, r, u, a_p, a_i

        self._n_id = 0.0
        self._t_id = 0.0
        self._k = 0
        self._St = np.eye(3) * 1e-9
        self._bt = np.zeros(3)
        self._q = 0.0
        self._W = 0.0
        self._t_tonal = 0.0
        self.tonal = False

    def _frequency_changed(self) -> None:
        super()._frequency_changed()
        if not getattr(self, "tonal", False):  # no feed-forward (and no notch) until the tone is confirmed
            self._g = None
            self._nb = None

    def phasors(self) -> tuple[complex, ...]:
        """The current complex amplitudes at the tone of ``z`` (m), ``r`` (N), ``u`` (command), ``a_p`` and ``a_i`` (m/s^2).

        ``x(t) ~ Re(X e^{j phi(t)}) + offset``, fitted by least squares with exponential forgetting.
        """
        th = self._theta
        return tuple(complex(th[0, i], -th[1, i]) for i in range(th.shape[1]))

    def __call__(self, t: float, meas: Measurement) -> float:
        u = super().__call__(t, meas)
        if self._kz > 0:
            self._zf = self._alz * self._zf + (1 - self._alz) * meas.z
            lo, hi = self.command_bounds(meas)
            u = min(hi, max(lo, u - self._kz * self._zf))
        w = self._omega
        if not math.isfinite(w):
            return u
        if not math.isfinite(self._w_id) or abs(w - self._w_id) > self.retune * self._w_id:
            self._restart(w)
        Ts = self.plant.Ts
        self._phi += w * Ts
        r = self._nA * (meas.p - self._p0) - self._m_plat * meas.a0 - self._m_pay * meas.ap
        phi = np.array([math.cos(self._phi), math.sin(self._phi), 1.0])
        period = 2 * math.pi / w
        lam = math.exp(-Ts / (self.memory * period))
        # exponentially weighted least squares, as sums (the covariance form drifts numerically)
        self._S = lam * self._S + np.outer(phi, phi)
        self._B = lam * self._B + np.outer(phi, (meas.z, r, u, meas.ap, meas.ai))
        lt = math.exp(-Ts / (self.tonal_memory * period))
        self._St = lt * self._St + np.outer(phi, phi)
        self._bt = lt * self._bt + phi * meas.ai
        self._q = lt * self._q + meas.ai * meas.ai
        self._W = lt * self._W + 1.0
        self._t_id += Ts
        self._k += 1
        if self._t_id >= self.memory * period and self._k % self.update_every == 0:
            self._theta = np.linalg.solve(self._S, self._B)
            Z, R, U, Ap, Ai = self.phasors()
            # share of the bogie acceleration's variance that the tone explains (over
            # tonal_memory periods, judged after half of them)
            th = np.linalg.solve(self._St, self._bt)
            var = self._q / self._W - th[2] ** 2
            was = self.tonal
            looks = (self._t_id >= min(0.5 * self.tonal_memory, 0.5) * period and var > 0
                     and 0.5 * (th[0] ** 2 + th[1] ** 2) >= self.tonal_min * var)
            # the tone must hold for tonal_hold seconds (a broadband motion looks tonal briefly)
            self._t_tonal = self._t_tonal + self.update_every * Ts if looks else 0.0
            self.tonal = looks and self._t_tonal >= self.tonal_hold
            if not self.tonal:
                self._g, self._nb = None, None
                return u
            if not was:
                self._set_notch(w)
            # the command's own force on the platform: a force in parallel with the spring (a flow
            # acts through the pressure, which the measured force already holds)
            H = self.actuator_response(w) if self.plant.actuator.sealed else 0.0
            if abs(Z) > 0:
                # the bearing's Coulomb friction on the platform, by its describing function
                V0 = 1j * w * (Z - Ai / (w * w))
                Ff = -self._f_df * V0 / abs(V0) if abs(V0) > self.v_slip else 0.0
                self._K_est = (R + H * U + Ff) / Z
                self.K_id = self._K_est
                self._n_id += self.update_every * Ts / period
            if self._p0 is not None:
                self._g = self.gains(w, self._p0)
                self._G = self.stiffness(w, self._p0) / w**2 * self.actuator_inverse(w)
        return u
