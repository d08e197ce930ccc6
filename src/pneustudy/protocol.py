"""How a transmissibility is measured: the steady-state reading or the paper's 1 s record.

Eq 28 defines ``T = sqrt(E[v^2] / E[v_b^2])`` but not over which record. Two protocols:

``steady`` (default everywhere)
    The transient is discarded: the linear model's exact frequency response
    (:func:`pneustudy.linear.transmissibility`), or the simulator's RMS over a settled
    window (:func:`pneustudy.simulate.simulate`).
``paper``
    As Section 5.1 states it: the rig starts **from rest** at static equilibrium (``z = 0``,
    platform velocity 0, no rubber history) while the bogie starts ``Xi = A sin(2 pi f t)``
    (so its velocity jumps to ``A w`` at ``t = 0``), the run lasts **1 s**
    (``paperdata.quoted('sim2.duration')``), rounded to whole periods (at least one), and
    Eq 28 is taken **over the whole record**, transient included; the source is **as the
    paper states it**: a displacement amplitude of 5 mm (``paperdata.quoted('sim1.amplitude')``)
    at every frequency.

For a linear model the amplitude cancels and the paper protocol is computed exactly
(:func:`transient_ratio`): the record is a causal convolution of the truncated input with
the exact transfer function, evaluated by FFT on the damped contour ``s = sigma + j w``
(the input is zero-padded by :data:`SETTLE_S` = 8 s and weighted by ``exp(-sigma t)``,
``sigma`` times the padding = :data:`WRAP` = 11.5, so that the circular wrap-around is below
1e-5 of the signal; undoing the weight on the 1 s record amplifies the discretisation error by
at most ``exp(sigma)``, about 4: a shorter padding needs a larger ``sigma`` and amplifies it
more). The fractional power ``s^a`` is evaluated exactly (principal branch), no rational
approximation. Measured against the nonlinear simulator run with the same protocol on the
frictionless sets baseline and flanking at 3-100 Hz: within 0.3 %.

Examples
--------
>>> from pneustudy import params, protocol
>>> p = params.load("baseline").operating_point(mass_kg=10, pressure_bar=1.2)
>>> [round(100 * float(t), 1) for t in protocol.transmissibility(p, [3.0, 10.0], protocol="paper")]
[135.7, 39.4]
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Literal

import numpy as np
import scipy.fft as sfft

from . import spring
from ._validate import check_array, check_positive
from .params import ParameterSet

__all__ = ["PROTOCOLS", "SETTLE_S", "check_protocol", "paper_duration", "paper_amplitude",
           "paper_source", "simulate_options", "rig_transfer", "undamped_modes", "mode_decay_rates", "MAX_OMEGA_DT", "transient_ratio", "transient_ratio_ss",
           "transmissibility"]

#: The two readings of Eq 28.
PROTOCOLS = ("steady", "paper")
#: Zero padding after the record (s) of the FFT convolution in :func:`transient_ratio`.
SETTLE_S = 8.0
#: ``sigma`` times the padding: the circular wrap-around is below ``exp(-WRAP)`` of the signal.
WRAP = 11.5
#: Largest time step (s) and fewest samples per period of :func:`transient_ratio`.
DT_MAX = 1e-3
MIN_SAMPLES = 40


def check_protocol(protocol: str) -> str:
    """Return ``protocol`` if it is one of :data:`PROTOCOLS`, else raise ``ValueError``.

    Parameters
    ----------
    protocol : str
        ``'steady'`` or ``'paper'``.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol: {protocol!r} is not allowed; allowed: {', '.join(PROTOCOLS)}")
    return protocol


@functools.lru_cache(maxsize=1)
def paper_duration() -> float:
    """The paper's simulated time (s), Section 5.1 ("the simulation time is 1 s")."""
    from . import paperdata

    return float(paperdata.quoted("sim2.duration"))


@functools.lru_cache(maxsize=1)
def paper_amplitude() -> float:
    """The paper's stated source amplitude (m), Section 5.1 ("5 mm")."""
    from . import paperdata

    return float(paperdata.quoted("sim1.amplitude"))


def paper_source(p: ParameterSet) -> ParameterSet:
    """``p`` driven as the paper states it: 5 mm displacement amplitude at every frequency.

    Parameters
    ----------
    p : ParameterSet
    """
    return p.with_values({"excitation.amplitude": paper_amplitude(), "excitation.peak_velocity": 0.0},
                         source="paper", note="Section 5.1: 5 mm amplitude (paper protocol)")


def simulate_options(protocol: str) -> dict:
    """Keyword options of :func:`pneustudy.simulate.simulate` that realise ``protocol``.

    ``steady``: none (automatic settled window). ``paper``: ``duration`` 1 s, ``discard`` 0
    (Eq 28 over the whole record), no automatic extension, ``start='balanced'`` (from rest at
    static equilibrium).

    Parameters
    ----------
    protocol : {'steady', 'paper'}
    """
    if check_protocol(protocol) == "steady":
        return {}
    return {"duration": paper_duration(), "discard": 0.0, "auto_extend": 0, "start": "balanced"}


def rig_transfer(p: ParameterSet, s: np.ndarray) -> np.ndarray:
    """Transfer function ``T(s)`` of the linearised rig at complex ``s`` (rad/s).

    The same model as :func:`pneustudy.linear.transmissibility_complex` (which is ``T(j w)``,
    a test checks it to 1e-12): ``K(s) = k + n b s^a``, one mass ``T = K / (K + m s^2)``, or
    with a compliant mount ``T = K (Z_c + m s^2) / ((K + M_p s^2)(Z_c + m s^2) + m s^2 Z_c)``,
    ``Z_c = k_c + c_c s``.

    Parameters
    ----------
    p : ParameterSet
        Operating point and model.
    s : array of complex
        Laplace variable (rad/s), ``Re s >= 0``.
    """
    s = np.asarray(s, dtype=complex)
    k = spring.static_stiffness(p)
    K = k + p.rubber.b * p.rig.n_springs * s**p.rubber.alpha
    from . import linear  # lazily: linear imports python-control

    return linear.body_transfer(K, p.rig, s)


#: The largest ``omega * dt`` of the rig's fastest undamped mode that a time step resolves: pi, two
#: steps per period of the mode (its Nyquist frequency). The trapezoidal rule keeps such a mode
#: stable but maps it to ``(2 / dt) atan(omega dt / 2)``, below the Nyquist frequency whatever
#: ``omega``: beyond the bound the mode is the step's artefact. A run whose step exceeds it (a
#: payload of micrograms, say) reports no T (:func:`pneustudy.simulate.simulate`).
MAX_OMEGA_DT = math.pi


def undamped_modes(p: ParameterSet) -> np.ndarray:
    """Undamped angular frequencies (rad/s) of the linearised rig, ascending.

    One mass: ``w^2 = k / m`` with ``k`` the static stiffness; with a compliant mount the two
    roots of ``(k + k_c - M_p w^2)(k_c - m w^2) = k_c^2``. The starting points of
    :func:`mode_decay_rates`, and the modes a simulation's time step must resolve
    (:data:`MAX_OMEGA_DT`).

    Parameters
    ----------
    p : ParameterSet
        The operating point: its moving masses, mount and static stiffness.

    Returns
    -------
    numpy.ndarray
        One frequency per mode with a positive ``w^2``.
    """
    k = spring.static_stiffness(p)
    rig = p.rig
    if not rig.has_mount:
        w2 = [k / rig.moving_mass]
    else:
        Mp, m, kc = rig.platform_mass, rig.payload, rig.mount_stiffness
        A2, B2, C2 = Mp * m, -(Mp * kc + m * (k + kc)), k * kc
        r = math.sqrt(max(B2 * B2 - 4 * A2 * C2, 0.0))
        w2 = [(-B2 - r) / (2 * A2), (-B2 + r) / (2 * A2)]
    return np.sort(np.array([math.sqrt(x) for x in w2 if x > 0], dtype=float))


def mode_decay_rates(p: ParameterSet) -> np.ndarray:
    """Decay rates ``-Re s`` (1/s) of the linearised rig's oscillatory modes.

    The poles of :func:`rig_transfer` (the zeros of ``1 / T(s)``, principal branch of
    ``s^a``), found by Newton's method from each undamped mode ``j w_i (1 - 0.01 j)`` (one
    mass: ``w^2 = k / m``; with a compliant mount the two roots of
    ``(k + k_c - M_p w^2)(k_c - m w^2) = k_c^2``). A free motion of the linear rig decays at
    least as ``exp(-sigma t)`` with the smallest of them, apart from the slow algebraic tail of
    the fractional term, which is small; friction only adds damping. A start that does not
    converge to a pole with ``Re s < 0`` is left out.

    Parameters
    ----------
    p : ParameterSet

    Returns
    -------
    numpy.ndarray
        One rate per mode found, ascending (empty if none).
    """
    def inv_T(s: complex) -> complex:
        with np.errstate(all="ignore"):
            return complex(1.0 / rig_transfer(p, np.array([s]))[0])

    rates = []
    for w0 in undamped_modes(p):
        s = complex(-0.01 * w0, w0)
        ok = False
        last = math.inf
        for _ in range(100):
            e = 1e-7 * abs(s)
            f = inv_T(s)
            df = (inv_T(s + e) - inv_T(s - e)) / (2 * e)  # holomorphic: the real-step derivative
            if f == 0 or not (df != 0 and math.isfinite(abs(f)) and math.isfinite(abs(df))):
                ok = last <= 1e-6 * abs(s)  # on the pole itself (T overflowed) after a small step
                break
            ds = -f / df
            s += ds
            last = abs(ds)
            if last <= 1e-10 * abs(s):
                ok = True
                break
        if ok and s.real < 0:
            rates.append(-s.real)
    return np.sort(np.array(rates, dtype=float))


@functools.lru_cache(maxsize=512)
def _grid(f: float, duration: float):
    nper = max(MIN_SAMPLES, math.ceil(1.0 / (f * DT_MAX) - 1e-9))
    dt = 1.0 / (f * nper)
    n1 = max(1, int(round(duration * f))) * nper
    N = sfft.next_fast_len(int(math.ceil(n1 + SETTLE_S / dt)), real=True)
    sigma = WRAP / ((N - n1) * dt)              # wrap-around below exp(-WRAP) = 1e-5
    t = np.arange(N) * dt
    u = np.zeros(N)
    u[:n1] = np.cos(2.0 * math.pi * f * t[:n1])
    U = sfft.rfft(u * np.exp(-sigma * t))
    s = sigma + 2j * math.pi * sfft.rfftfreq(N, dt)
    back = np.exp(sigma * t[:n1])
    ms_u = float(np.mean(u[:n1] ** 2))
    for a in (U, s, back):
        a.setflags(write=False)
    return N, n1, U, s, back, ms_u


def transient_ratio(H: Callable[[np.ndarray], np.ndarray], freq_hz: float, duration: float | None = None
                    ) -> float:
    """Eq 28 over a record from rest: RMS of the response over RMS of the input.

    The input (bogie velocity) is ``cos(2 pi f t)`` from ``t = 0`` (bogie displacement
    ``A sin``), the system at rest; the record lasts ``duration`` rounded to whole periods.

    Parameters
    ----------
    H : callable
        ``H(s)``: complex transfer function of the linear system (velocity over velocity) at
        an array of complex ``s``; causal and stable.
    freq_hz : float
        Excitation frequency (Hz), > 0.
    duration : float, optional
        Record length (s); default the paper's 1 s.

    Returns
    -------
    float
        ``T`` as a ratio (not %).
    """
    f = check_positive("freq_hz", freq_hz, unit="Hz")
    d = paper_duration() if duration is None else check_positive("duration", duration, unit="s")
    N, n1, U, s, back, ms_u = _grid(float(f), float(d))
    y = sfft.irfft(H(s) * U, N)[:n1] * back
    return math.sqrt(float(np.mean(y**2)) / ms_u)


def _E(mu: np.ndarray, T: float) -> np.ndarray:
    """``integral_0^T exp(mu t) dt`` elementwise (complex ``mu``), stable near ``mu = 0``."""
    mu = np.asarray(mu, complex)
    out = np.empty_like(mu)
    small = np.abs(mu * T) < 1e-8
    out[~small] = np.expm1(mu[~small] * T) / mu[~small]
    out[small] = T * (1 + mu[small] * T / 2)
    return out


def transient_ratio_ss(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: float, freq_hz,
                       duration: float | None = None) -> np.ndarray:
    """Eq 28 over a record from rest for a SISO state-space system, in closed form.

    With ``x' = A x + B u``, ``y = C x + D u``, ``u = cos(w t)``, ``x(0) = 0``:
    ``x = Re(X e^{jwt}) - e^{At} Re X``, ``X = (jw - A)^-1 B``; ``y`` is a sum of exponentials
    and its mean square over the record (``duration`` rounded to whole periods) is a double
    sum of ``integral_0^T exp((mu_k + mu_l) t) dt``. Exact for the given (rational) system,
    stable or not; ``A`` must be diagonalisable.

    Parameters
    ----------
    A, B, C : array
        ``(n, n)``, ``(n,)``, ``(n,)``.
    D : float
        Feed-through.
    freq_hz : array_like
        Frequencies (Hz), > 0.
    duration : float, optional
        Record length (s); default the paper's 1 s.

    Returns
    -------
    numpy.ndarray
        RMS(y) / RMS(u) per frequency.
    """
    f = check_array("freq_hz", freq_hz, positive=True)
    d = paper_duration() if duration is None else check_positive("duration", duration, unit="s")
    A = np.asarray(A, float)
    B = np.asarray(B, float).ravel()
    C = np.asarray(C, float).ravel()
    lam, V = np.linalg.eig(A)
    cV = C @ V
    Vi = np.linalg.inv(V)
    eye = np.eye(len(A))
    out = np.empty(len(f))
    for i, fi in enumerate(f):
        w = 2 * math.pi * fi
        T = max(1, int(round(d * fi))) / fi
        X = np.linalg.solve(1j * w * eye - A, B)
        Y = C @ X + D
        a = np.concatenate([[Y / 2, np.conj(Y) / 2], cV * (Vi @ (-np.real(X)))])
        mu = np.concatenate([[1j * w, -1j * w], lam])
        ms = float(np.real(a @ _E(mu[:, None] + mu[None, :], T) @ a)) / T
        out[i] = math.sqrt(max(ms, 0.0) / 0.5)
    return out


def _transient_rational(p: ParameterSet, f: np.ndarray, duration: float) -> np.ndarray:
    """The paper protocol on the rational model :func:`pneustudy.linear.ss_model` (closed form)."""
    from . import linear

    G = linear.ss_model(p)
    return transient_ratio_ss(G.A, G.B[:, 0], G.C[0], float(G.D[0, 0]), f, duration)


def transmissibility(p: ParameterSet, freq_hz, protocol: Literal["steady", "paper"] = "steady",
                     duration: float | None = None, method: Literal["exact", "rational"] = "exact"
                     ) -> np.ndarray:
    """``|T|`` of the linearised rig (a ratio) under either protocol.

    Parameters
    ----------
    p : ParameterSet
        Operating point and model.
    freq_hz : array_like
        Frequencies (Hz), > 0 for ``paper``.
    protocol : {'steady', 'paper'}
        ``steady``: :func:`pneustudy.linear.transmissibility`. ``paper``: from rest, 1 s,
        Eq 28 over the whole record (:func:`transient_ratio` of :func:`rig_transfer`).
    duration : float, optional
        Record length (s) of the paper protocol; default 1 s.
    method : {'exact', 'rational'}
        Paper protocol only. ``exact``: FFT convolution with the exact fractional transfer
        function (:func:`transient_ratio`, about 2 ms per frequency). ``rational``: closed form
        on the Oustaloup state-space model of :func:`pneustudy.linear.ss_model` (about 15
        times faster; within 0.6 % of ``exact`` on the baseline and two-mass sets at 3-100 Hz,
        a test checks 1 %), used by the fits.

    Returns
    -------
    numpy.ndarray
    """
    check_protocol(protocol)
    if method not in ("exact", "rational"):
        raise ValueError(f"method: {method!r} is not allowed; allowed 'exact', 'rational'")
    f = check_array("freq_hz", freq_hz)
    if protocol == "steady":
        from . import linear

        return linear.transmissibility(p, f)
    if np.any(f <= 0):
        raise ValueError(f"freq_hz: {f[f <= 0][0]:g} is out of range; allowed (0, inf) Hz with protocol 'paper'")
    d = paper_duration() if duration is None else check_positive("duration", duration, unit="s")
    if method == "rational":
        return _transient_rational(p, f, d)
    H = functools.partial(rig_transfer, p)
    return np.array([transient_ratio(H, float(fi), d) for fi in f])
