"""The adaptive feed-forward of the measured bogie motion (``ff``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._validate import check_positive, check_range
from .._plants import Plant
from ._base import Controller, LinearController, Measurement, with_settings
from ._passive import pressure_hold
from ._skyhook import skyhook
from ._tracker import HarmonicTracker

#: Default feedback of :class:`BogieFeedforward`: skyhook gain (N s/m) and integrator leak (Hz).
FF_SKYHOOK = dict(c=1000.0, leak_hz=0.05)
#: Default feedback of :class:`BogieFeedforward` on the valve: :func:`pressure_hold` bandwidth (Hz).
FF_PRESSURE_HOLD_HZ = 0.2


@dataclass(frozen=True)
class FFSettings:
    """Settings of :class:`BogieFeedforward` (``BogieFeedforward(plant, FFSettings(budget=0.5))`` or ``budget=0.5``).

    Attributes
    ----------
    feedback : LinearController, None or 'default'
        The feedback law that runs alongside; ``'default'``: :func:`skyhook` with
        ``FF_SKYHOOK`` (force actuator) or :func:`pressure_hold` at ``FF_PRESSURE_HOLD_HZ``
        (valve); ``None``: feed-forward only.
    budget : float
        Share of the actuator limit the feed-forward may use, in ``(0, 1]``.
    leak_hz : float
        Leak of the bogie-velocity integrator (Hz), ``> 0``.
    lp_hz : float
        Upper bound of the bogie-acceleration low-pass corner (Hz), ``> 0``.
    lp_ratio : float
        That corner as a multiple of the estimated frequency, ``> 0``.
    f_range : tuple of float, optional
        ``(low, high)`` frequencies (Hz) at which the feed-forward acts, ``0 < low < high``;
        default (None) 0.3-150 Hz (force) or 0.3 Hz to 1.5 times the spool corner (valve).
    linearise : bool
        Cancel the static nonlinearity of the spring.
    notch_q : float or None
        Quality factor of the notch on the feedback at the estimated frequency, ``> 0``
        (``None``: no notch).
    """

    feedback: LinearController | None | str = "default"
    budget: float = 0.8
    leak_hz: float = 0.05
    lp_hz: float = 150.0
    lp_ratio: float = 3.0
    f_range: tuple[float, float] | None = None
    linearise: bool = True
    notch_q: float | None = 1.0

    def __post_init__(self) -> None:
        fb = self.feedback
        if isinstance(fb, str) and fb != "default":
            raise ValueError(f"feedback: {fb!r} is not allowed; allowed a LinearController or None")
        if fb is not None and not isinstance(fb, (str, LinearController)):
            raise ValueError(f"feedback: expected a LinearController or None, got {type(fb).__name__}")
        if self.notch_q is not None:
            object.__setattr__(self, "notch_q", check_positive("notch_q", self.notch_q))
        object.__setattr__(self, "budget", check_range("budget", self.budget, 0, 1, lo_open=True))
        object.__setattr__(self, "leak_hz", check_positive("leak_hz", self.leak_hz, unit="Hz"))
        object.__setattr__(self, "lp_hz", check_positive("lp_hz", self.lp_hz, unit="Hz"))
        object.__setattr__(self, "lp_ratio", check_positive("lp_ratio", self.lp_ratio))
        if self.f_range is not None:
            try:
                lo, hi = (float(v) for v in self.f_range)
            except (TypeError, ValueError):
                raise ValueError(f"f_range: {self.f_range!r} is not allowed; allowed (low, high) in Hz") from None
            if not 0 < lo < hi:
                raise ValueError(f"f_range: {self.f_range!r} is out of range; allowed 0 < low < high (Hz)")
            object.__setattr__(self, "f_range", (lo, hi))
        object.__setattr__(self, "linearise", bool(self.linearise))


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
    gain between 0 and 1 never makes the transmitted force larger). For a valve the share is
    also held to the chamber's headroom: the cancelling pressure swing may use at most
    ``budget`` of ``P0 - p_atm`` (:meth:`cancelled_share`). The chamber's gas
    stiffness is scheduled on the tared static pressure (``k_gas`` is proportional to it),
    so one design serves the whole pressure range. With ``linearise`` the spring's static
    nonlinearity (the polytropic chamber and the Eq 17 rubber at the measured ``z``, minus
    their linearisation) is cancelled as well.

    Parameters
    ----------
    plant : Plant
    feedback : LinearController or None or 'default'
        ``feedback`` by position (``'default'``: the settings'); ``feedback=`` is an override
        of the field of :class:`FFSettings`, as the other fields.
        The default feedback, :func:`skyhook` with ``FF_SKYHOOK`` (1000 N s/m, leak 0.05
        Hz), damps what the feed-forward leaves (above all the free vibration that a change
        of the bogie's mean position starts); it passes through a notch at the estimated
        frequency, which belongs to the feed-forward.
    settings : FFSettings, optional
        Default ``FFSettings()``.
    **overrides
        Fields of :class:`FFSettings` (``feedback``, ``budget``, ``leak_hz``, ``lp_hz``, ``lp_ratio``,
        ``f_range``, ``linearise``, ``notch_q``). Beyond 1.5 times the valve's spool corner
        ``1 / (2 pi tau_valve)`` (48 Hz by default) the flow per newton grows with the square
        of the frequency and the rectified pressure pumping outweighs what is left to gain:
        the default ``f_range`` stops there.

    Attributes
    ----------
    freq_hz : float
        The frequency estimate (Hz) at the end of the last run (nan before two crossings).
    """

    name = "ff"

    Settings = FFSettings

    def __init__(self, plant: Plant, feedback: LinearController | None | str = "default", /, *,
                 settings: FFSettings | None = None, **overrides) -> None:
        super().__init__(plant)
        if not (isinstance(feedback, str) and feedback == "default"):
            overrides["feedback"] = feedback
        self.settings = st = with_settings(self.Settings, settings, overrides)
        self.notch_q = st.notch_q
        feedback = st.feedback
        if isinstance(feedback, str):  # 'default'
            if plant.actuator.sealed:  # a force in parallel: skyhook; a flow: hold the pressure
                feedback = skyhook(plant, FF_SKYHOOK["c"], leak_hz=FF_SKYHOOK["leak_hz"])
            else:
                feedback = pressure_hold(plant, FF_PRESSURE_HOLD_HZ)
        self.feedback = feedback
        self.budget = st.budget
        self.leak_hz = st.leak_hz
        self.lp_hz = st.lp_hz
        self.lp_ratio = st.lp_ratio
        f_range = st.f_range
        if f_range is None:
            f_range = (0.3, 150.0 if plant.actuator.sealed else 1.5 / (2 * math.pi * plant.actuator.tau))
        self.f_range = f_range
        self.linearise = st.linearise
        Ts = plant.Ts
        self._al = math.exp(-2 * math.pi * self.leak_hz * Ts)
        self._alp = math.exp(-2 * math.pi * self.lp_hz * Ts)
        self._tau = (plant.sensors.delay_steps + 0.5) * Ts
        self.tracker = HarmonicTracker(Ts, self.leak_hz, self.f_range)
        self._rig_p0 = None
        self.reset()

    # -- model ------------------------------------------------------------------------------
    def _rig_at(self, p0: float):
        """The plant's rig sealed at the static pressure ``p0`` (cached for the last ``p0``)."""
        if self._rig_p0 is None or self._rig_p0[0] != p0:
            rig = self.plant.rig.sealed_at(p0)
            self._rig_p0 = (p0, rig, rig.k_gas + rig.k_rubber)
        return self._rig_p0[1]

    def _k_static(self, p0: float) -> float:
        return self._rig_at(p0).dynamic_stiffness(0.0).real

    def stiffness(self, omega: float, p0: float | None = None) -> complex:
        """Dynamic stiffness ``K(jw) = k + n b (jw)^a`` (N/m) at static pressure ``p0`` (Pa).

        Parameters
        ----------
        omega : float
            Angular frequency (rad/s).
        p0 : float, optional
            Static chamber pressure (Pa, absolute); default the design plant's.
        """
        return self._rig_at(self.plant.P_eq if p0 is None else p0).dynamic_stiffness(1j * omega)

    def cancelled_share(self, freq_hz: float, amplitude: float = 5e-3) -> float:
        """The share ``W`` of the transmitted force the feed-forward cancels at a tone.

        ``W = min(1, budget * limit / |K(jw) H_act(jw)^-1| X)``, the rule of the controller
        (class doc) at the design plant's static pressure, with ``limit`` the narrow side of the
        deliverable command there (:meth:`pneustudy.active.Plant.command_bounds`). For a valve
        ``W`` is also at most ``budget (P0 - p_atm) / dP``: cancelling the force of the rest of the
        spring (``K - k_gas``; the chamber's own stiffness comes with the swing) takes a pressure
        swing ``dP = |K - k_gas| X / (n A_ef)`` of the chamber, which cannot go below ambient.
        ``W = 1``: the actuator can supply the whole cancelling force; below 1 the feed-forward
        leaves about ``(1 - W)`` of the passive transmissibility (the uncancelled force through
        the spring).

        Parameters
        ----------
        freq_hz : float
            Frequency of the bogie motion (Hz), > 0.
        amplitude : float
            Bogie displacement amplitude ``X`` (m), > 0; default 5 mm (the paper's Section 5.1).

        Returns
        -------
        float
            ``W`` in ``(0, 1]``.
        """
        check_positive("freq_hz", freq_hz, unit="Hz")
        check_positive("amplitude", amplitude, unit="m")
        w = 2 * math.pi * float(freq_hz)
        p0 = self.plant.P_eq
        lo, hi = self.plant.command_bounds(p0)
        need = abs(self.stiffness(w) * self.actuator_inverse(w)) * float(amplitude)
        swing = self._swing_per_m(w, p0) * float(amplitude)
        return self._share(need, min(-lo, hi), swing, p0)

    def _share(self, amp: float, limit: float, swing: float, p0: float) -> float:
        """``W`` for a command amplitude ``amp`` against the narrow ``limit``, and for a valve a
        pressure swing ``swing`` (Pa) against the headroom ``p0 - p_atm``; ``budget`` of each."""
        lim = self.budget * limit
        W = 1.0 if amp <= lim else lim / amp
        if not self.plant.actuator.sealed:  # the chamber's swing must stay above ambient
            lim_p = max(0.0, self.budget * (p0 - self.plant.rig.p_atm))
            if swing > lim_p:
                W = min(W, lim_p / swing)
        return W

    def _swing_per_m(self, omega: float, p0: float) -> float:
        """Chamber pressure swing (Pa) per metre of bogie motion that cancels the non-gas spring
        force ``(K(jw) - k_gas) X`` at static pressure ``p0``: ``|K - k_gas| / (n A_ef)``."""
        rig = self._rig_at(p0)
        return abs(self.stiffness(omega, p0) - rig.k_gas) / (rig.n * rig.A_ef)

    def _nonlinear_rest(self, z: float, p0: float) -> float:
        """Spring force minus its linearisation at ``z`` (N): what ``linearise`` cancels."""
        rig = self._rig_at(p0)
        return rig.spring_deviation(z) + self._rig_p0[2] * z  # minus its linearisation k_gas + k_rubber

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
        return self.plant.actuator.inverse(self.plant.rig, omega)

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
        # chamber pressure swing (Pa) per m/s^2 of bogie acceleration that the cancellation needs
        self._swing = self._swing_per_m(w, self._p0) / w**2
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
            lo, hi = self.command_bounds(meas)  # the narrow side at the static pressure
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
            env = math.hypot(self._aif, w * v)
            u += self._share(abs(self._G) * env, self._ff_limit, self._swing * env, self._p0) * uff
        if self.linearise and pl.actuator.sealed:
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
