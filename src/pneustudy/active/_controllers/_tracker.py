"""Frequency and phase of the dominant bogie vibration (used by the feed-forward and the MPC)."""

from __future__ import annotations

import math

import numpy as np

from ..._validate import check_positive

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
