"""Fractional calculus: Grunwald-Letnikov derivative and rational approximations of s^alpha.

The rubber connector's fractional Kelvin-Voigt element (Eq 12) contains ``b D^a x``. This
module gives

* :func:`gl_weights` and :func:`gl_derivative`: the Grunwald-Letnikov (GL) derivative of
  uniformly sampled data, Eq 13, in O(N log N) by FFT convolution (``method="fft"``) with the
  O(N^2) sum kept as a reference (``method="direct"``);
* :func:`oustaloup` and :func:`matsuda`: two rational approximations of ``s^alpha`` on a
  frequency band, returned as :class:`control.TransferFunction`, so that linear models built on
  them get ``bode_plot``, poles, margins and ``forced_response`` from python-control;
* :func:`oustaloup_zpk` / :func:`matsuda_zpk`: the same as (zeros, poles, gain) arrays, which a
  well-conditioned state-space realisation should start from rather than from polynomials;
* :func:`fractional_response`: the exact ``(j omega)^alpha``;
* :func:`step_weights`, :func:`exact_weights` and :func:`soe_tail`: the discrete ``D^a`` of
  the time-stepping kernels (first-order GL or second-order weighted shifted GL) and the
  sum-of-exponentials fit of its long history (the method is described in
  :mod:`pneustudy.simulate`).

Orders ``alpha`` with ``|alpha| >= 1`` are split as ``s^alpha = s^k s^(alpha - k)``,
``k = floor(alpha)``: only the fractional part ``alpha - k`` in ``[0, 1)`` is approximated, the
integer power is exact. Negative ``alpha`` (fractional integral) is accepted by every function.

Examples
--------
>>> import numpy as np
>>> gl_weights(0.5, 3)
array([ 1.   , -0.5  , -0.125])
>>> t = np.arange(0, 1.001, 1e-3)
>>> d = gl_derivative(t, 1e-3, 0.5)          # D^0.5 t = t^0.5 / Gamma(1.5)
>>> round(float(d[-1]), 3)
1.128
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Literal

import numpy as np

from ._api import fill_doc as _fill_doc
from ._validate import check_positive, check_range

if TYPE_CHECKING:  # python-control is imported lazily: the simulator uses gl_weights alone
    import control

__all__ = [
    "ALPHA_MIN",
    "ALPHA_MAX",
    "gl_weights",
    "gl_derivative",
    "fractional_response",
    "oustaloup_zpk",
    "oustaloup",
    "matsuda_zpk",
    "matsuda",
    "SOE_DX",
    "step_weights",
    "soe_tail",
    "exact_weights",
]

#: Open range of orders accepted by every function: ``(-2, 2)``. ``(0, 2)`` are derivatives
#: (the rubber model needs ``a`` in ``(0, 2)``), ``(-2, 0)`` fractional integrals.
ALPHA_MIN, ALPHA_MAX = -2.0, 2.0


def _check_alpha(alpha: float) -> float:
    return check_range("alpha", alpha, ALPHA_MIN, ALPHA_MAX, lo_open=True, hi_open=True)


def _check_order(order: int) -> int:
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
        raise ValueError(f"order: expected an integer >= 1, got {order!r}")
    if order < 1 or order > 50:
        raise ValueError(f"order: {order} is out of range; allowed [1, 50]")
    return int(order)


def _check_band(w_low: float, w_high: float) -> tuple[float, float]:
    lo = check_positive("w_low", w_low, unit="rad/s")
    hi = check_positive("w_high", w_high, unit="rad/s")
    if not hi > lo:
        raise ValueError(f"w_high: {hi:g} rad/s must exceed w_low = {lo:g} rad/s; allowed (w_low, inf)")
    return lo, hi


def _zpk(alpha, w_low, w_high, order, fractional_part):
    """The inputs of a zpk fit checked, ``alpha = k + r`` split, and the fit of ``s^r``.

    ``fractional_part(r, w_low, w_high, order)`` gives ``(zeros, poles, gain)`` of the
    approximation of ``s^r``, ``0 < r < 1``; an integer ``alpha`` needs none (empty zeros
    and poles, gain 1). Returns ``(zeros, poles, gain, k)``.
    """
    alpha = _check_alpha(alpha)
    w_low, w_high = _check_band(w_low, w_high)
    order = _check_order(order)
    k, r = _split(alpha)
    if r == 0.0:
        return np.empty(0), np.empty(0), 1.0, k
    return (*fractional_part(r, w_low, w_high, order), k)


def _split(alpha: float) -> tuple[int, float]:
    """``alpha = k + r`` with integer ``k = floor(alpha)`` and ``r`` in ``[0, 1)``."""
    k = math.floor(alpha)
    return k, alpha - k


# --------------------------------------------------------------------------------------------
# Grunwald-Letnikov
# --------------------------------------------------------------------------------------------

def gl_weights(alpha: float, n: int) -> np.ndarray:
    """First ``n`` Grunwald-Letnikov weights ``w_i = (-1)^i binom(alpha, i)``, Eq 13.

    Computed by the stable recurrence ``w_0 = 1``, ``w_i = w_{i-1} (1 - (alpha + 1)/i)``,
    which never forms a binomial coefficient. They are the Taylor coefficients of
    ``(1 - z)^alpha``: ``w_1 = -alpha``, and for ``alpha > 0`` their partial sums
    (the weights of order ``alpha - 1``) tend to 0 like ``n^-alpha / Gamma(1 - alpha)``.

    Parameters
    ----------
    alpha : float
        Order, in ``(-2, 2)``.
    n : int
        Number of weights, ``>= 1``.

    Returns
    -------
    numpy.ndarray
        Shape ``(n,)``.
    """
    alpha = _check_alpha(alpha)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n: expected an integer >= 1, got {n!r}")
    i = np.arange(1, int(n), dtype=float)
    w = np.empty(int(n))
    w[0] = 1.0
    w[1:] = np.cumprod(1.0 - (alpha + 1.0) / i)
    return w


def gl_derivative(y: np.ndarray, dt: float, alpha: float, *,
                  method: Literal["fft", "direct"] = "fft") -> np.ndarray:
    """Grunwald-Letnikov derivative ``D^alpha y`` of uniformly sampled data, Eq 13.

    ``D^alpha y(t_n) ~ dt^-alpha sum_{i=0}^{n} w_i y_{n-i}`` with ``t_n = n dt``, ``y[0]`` at
    ``t = 0`` and ``y = 0`` before it (the lower terminal of Eq 13 is ``t = 0``). The
    approximation is first order in ``dt`` for smooth ``y`` with ``y(0) = 0``.

    Parameters
    ----------
    y : array_like
        Samples, shape ``(..., N)``; the derivative is taken along the last axis. Finite.
    dt : float
        Sample step (s), ``> 0``.
    alpha : float
        Order in ``(-2, 2)``: ``(0, 2)`` derivative, ``0`` identity, ``< 0`` fractional
        integral of order ``-alpha``.
    method : {'fft', 'direct'}
        ``'fft'`` (default): the convolution by real FFT, O(N log N). For ``alpha >= 1`` the
        first difference of ``y`` is taken exactly first and convolved with the weights of
        order ``alpha - 1`` (an identity of the truncated sums), which keeps the FFT rounding
        error proportional to the result rather than to ``max |y|``. ``'direct'``: the O(N^2)
        sum of Eq 13, the reference.

    Returns
    -------
    numpy.ndarray
        Same shape as ``y``.
    """
    alpha = _check_alpha(alpha)
    dt = check_positive("dt", dt, unit="s")
    try:
        arr = np.asarray(y, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"y: expected an array of real numbers, got {type(y).__name__}") from None
    if arr.ndim == 0 or arr.shape[-1] < 1:
        raise ValueError(f"y: needs at least 1 sample along the last axis, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("y: all values must be finite (found NaN or inf)")
    if method not in ("fft", "direct"):
        raise ValueError(f"method: {method!r} is not allowed; allowed 'fft', 'direct'")
    n = arr.shape[-1]
    scale = dt ** (-alpha)
    if method == "direct":
        w = gl_weights(alpha, n)
        out = np.empty_like(arr)
        for k in range(n):
            out[..., k] = arr[..., k::-1] @ w[: k + 1]
        return out * scale
    if alpha >= 1.0:
        # (1 - z)^alpha Y = (1 - z)^(alpha - 1) [(1 - z) Y]: exact first difference first
        arr = np.diff(arr, axis=-1, prepend=0.0)
        alpha = alpha - 1.0
    w = gl_weights(alpha, n)
    if n < 64:  # the FFT does not pay off for very short records
        out = np.stack([arr[..., k::-1] @ w[: k + 1] for k in range(n)], axis=-1)
        return out * scale
    import scipy.fft  # lazy: the simulator imports this module for gl_weights only

    L = scipy.fft.next_fast_len(2 * n - 1, real=True)
    conv = scipy.fft.irfft(scipy.fft.rfft(arr, L, axis=-1) * scipy.fft.rfft(w, L), L, axis=-1)
    return conv[..., :n] * scale


# --------------------------------------------------------------------------------------------
# Frequency domain
# --------------------------------------------------------------------------------------------

def fractional_response(alpha: float, omega: np.ndarray | float) -> np.ndarray:
    """Exact frequency response ``(j omega)^alpha`` (principal branch), the Laplace form of Eq 12.

    Parameters
    ----------
    alpha : float
        Order in ``(-2, 2)``.
    omega : array_like
        Angular frequency (rad/s), ``>= 0`` (``omega = 0`` needs ``alpha >= 0``).

    Returns
    -------
    numpy.ndarray of complex
        ``omega^alpha exp(j alpha pi / 2)``.
    """
    alpha = _check_alpha(alpha)
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("omega: all values must be finite and >= 0 rad/s; allowed [0, inf)")
    if alpha < 0 and np.any(w == 0):
        raise ValueError(f"omega: 0 rad/s is not allowed for alpha = {alpha:g} < 0; allowed (0, inf)")
    return w**alpha * np.exp(1j * alpha * math.pi / 2.0)


def _tf_from_zpk(zeros: np.ndarray, poles: np.ndarray, gain: float, k: int) -> control.TransferFunction:
    """``gain * s^k * prod(s - z) / prod(s - p)`` as a TransferFunction (real coefficients)."""
    import control

    num = gain * np.real(np.poly(zeros)) if len(zeros) else np.array([gain])
    den = np.real(np.poly(poles)) if len(poles) else np.array([1.0])
    if k > 0:
        num = np.concatenate([num, np.zeros(k)])
    elif k < 0:
        den = np.concatenate([den, np.zeros(-k)])
    return control.TransferFunction(num, den)


def oustaloup_zpk(alpha: float, w_low: float, w_high: float, order: int = 5
                  ) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Zeros, poles and gain of the Oustaloup filter for the fractional part of ``alpha``.

    Parameters
    ----------
    alpha : float
        Order in ``(-2, 2)``.
    w_low, w_high : float
        Fitted band (rad/s), ``0 < w_low < w_high``.
    order : int
        ``N >= 1``; ``2N + 1`` zero/pole pairs.

    Returns
    -------
    zeros, poles : numpy.ndarray
        Real, negative (rad/s); empty when ``alpha`` is an integer.
    gain : float
        ``w_high^(alpha - k)``.
    k : int
        ``floor(alpha)``: ``s^alpha ~ s^k * gain * prod(s - zeros) / prod(s - poles)``.

    See Also
    --------
    oustaloup : the same as a TransferFunction, with the formulas.
    """
    return _zpk(alpha, w_low, w_high, order, _oustaloup_part)


def _oustaloup_part(r: float, w_low: float, w_high: float, N: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Zeros, poles and gain of Oustaloup's filter for ``s^r``, ``0 < r < 1`` (:func:`oustaloup`)."""
    idx = np.arange(-N, N + 1)
    ratio = w_high / w_low
    wz = w_low * ratio ** ((idx + N + 0.5 * (1.0 - r)) / (2 * N + 1))
    wp = w_low * ratio ** ((idx + N + 0.5 * (1.0 + r)) / (2 * N + 1))
    return -wz, -wp, w_high**r


def oustaloup(alpha: float, w_low: float, w_high: float, order: int = 5) -> control.TransferFunction:
    """Oustaloup's recursive filter approximating ``s^alpha`` on ``[w_low, w_high]`` rad/s.

    The standard form (Oustaloup et al., IEEE TCAS-I 47(1), 2000) with **2N+1 zero/pole
    pairs**, ``N = order``, for the fractional part ``r = alpha - floor(alpha)`` in ``(0, 1)``:

    ``s^r ~ w_h^r prod_{i=-N}^{N} (s + w'_i) / (s + w_i)``, with
    ``w'_i = w_b (w_h/w_b)^((i + N + (1 - r)/2) / (2N + 1))`` and
    ``w_i = w_b (w_h/w_b)^((i + N + (1 + r)/2) / (2N + 1))``.

    The integer part is exact: ``s^alpha = s^floor(alpha) s^r``. For integer ``alpha`` the
    result is exactly ``s^alpha`` (improper for ``alpha = 1``). Measured accuracy for
    ``r`` in (0, 1), two decades inside each band edge, ``w_high / w_low = 1e6``:
    below 0.1 dB and 1 degree for ``order >= 5`` (tests/test_fractional.py).

    Parameters
    ----------
    alpha : float
        Order in ``(-2, 2)``; the rubber model uses ``a`` in ``(0, 2)`` (Eq 12).
    w_low, w_high : float
        Fitted band (rad/s), ``0 < w_low < w_high``.
    order : int
        ``N >= 1``: the filter has ``2N + 1`` zero/pole pairs (all real, negative,
        interlaced: stable and minimum phase).

    Returns
    -------
    control.TransferFunction
    """
    return _tf_from_zpk(*oustaloup_zpk(alpha, w_low, w_high, order))


def _thiele(x: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Coefficients ``a_i`` of the Thiele continued fraction interpolating ``f`` at ``x``.

    ``R(s) = a_0 + (s - x_0) / (a_1 + (s - x_1) / (a_2 + ...))`` (reciprocal differences).
    """
    v = f.astype(float).copy()
    a = np.empty(len(x))
    for i in range(len(x)):
        a[i] = v[i]
        if i + 1 < len(x):
            v[i + 1:] = (x[i + 1:] - x[i]) / (v[i + 1:] - a[i])
    return a


#: The Parameters entries of :func:`matsuda_zpk` and :func:`matsuda`.
_MATSUDA_PARAMETERS = """alpha : float
    Order in ``(-2, 2)``.
w_low, w_high : float
    Interpolation band (rad/s), ``0 < w_low < w_high``.
order : int
    ``N >= 1`` zero/pole pairs (``2N + 1`` nodes)."""


@_fill_doc(matsuda_parameters=_MATSUDA_PARAMETERS)
def matsuda_zpk(alpha: float, w_low: float, w_high: float, order: int = 5
                ) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Zeros, poles and gain of the Matsuda approximation.

    Parameters
    ----------
    %(matsuda_parameters)s

    Returns
    -------
    zeros, poles, gain, k
        As :func:`oustaloup_zpk` (``gain`` here the leading-coefficient ratio).

    See Also
    --------
    matsuda : the same as a TransferFunction, with the method.
    """
    return _zpk(alpha, w_low, w_high, order, _matsuda_part)


def _matsuda_part(r: float, w_low: float, w_high: float, order: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Zeros, poles and gain of Matsuda's approximation of ``s^r``, ``0 < r < 1`` (:func:`matsuda`)."""
    x = np.geomspace(w_low, w_high, 2 * order + 1)
    a = _thiele(x, x**r)
    # evaluate the continued fraction from the bottom as a ratio of polynomials P/Q
    P, Q = np.array([a[-1]]), np.array([1.0])
    for i in range(len(x) - 2, -1, -1):
        # a_i + (s - x_i) / (P/Q) = (a_i P + (s - x_i) Q) / P
        P, Q = np.polyadd(a[i] * P, np.polymul([1.0, -x[i]], Q)), P
    zeros, poles = np.roots(P), np.roots(Q)
    # for 0 < r < 1 the nodes of a Stieltjes function give real, negative, interlaced roots
    if np.all(np.abs(zeros.imag) <= 1e-9 * np.abs(zeros)) and np.all(np.abs(poles.imag) <= 1e-9 * np.abs(poles)):
        zeros, poles = np.sort(zeros.real), np.sort(poles.real)
    gain = P[0] / Q[0]
    return zeros, poles, float(gain)


@_fill_doc(matsuda_parameters=_MATSUDA_PARAMETERS)
def matsuda(alpha: float, w_low: float, w_high: float, order: int = 5) -> control.TransferFunction:
    """Matsuda's approximation of ``s^alpha``: continued-fraction interpolation of ``omega^r``.

    Matsuda and Fujii (1993): interpolate the gain ``|(j w)^r| = w^r`` of the fractional part
    ``r = alpha - floor(alpha)`` at ``2N + 1`` logarithmically spaced points
    ``w_0 = w_low, ..., w_2N = w_high`` by a Thiele continued fraction in the real variable
    and substitute ``s`` for it. The result is a biproper rational function with ``N``
    zero/pole pairs (real, negative, interlaced for ``0 < r < 1``), exact at the nodes
    (as a function of real ``s``). The integer part ``floor(alpha)`` is exact, as in
    :func:`oustaloup`.

    Accuracy, two decades inside a six-decade band (measured, alpha in (0, 1)): about
    0.57 dB / 3.6 degrees at ``order = 5`` (5 pairs), 0.08 dB / 0.48 degrees at 8 pairs,
    0.02 dB / 0.13 degrees at 10 pairs. Per pole pair it is less accurate than Oustaloup's
    2N+1 pairs at low order, but its phase error does not pile up near the band edges.
    tests/test_fractional.py checks 0.1 dB and 0.6 degrees for ``order >= 8``.

    Parameters
    ----------
    %(matsuda_parameters)s

    Returns
    -------
    control.TransferFunction
    """
    return _tf_from_zpk(*matsuda_zpk(alpha, w_low, w_high, order))


# --------------------------------------------------------------------------------------------
# discrete history of the time-stepping kernels (pneustudy.simulate, RigStepper)
# --------------------------------------------------------------------------------------------

#: Spacing of the exponential sum of :func:`soe_tail` in ``log s``.
SOE_DX = 0.8


def step_weights(alpha: float, n: int, scheme: Literal["wsgd", "gl"] = "wsgd") -> np.ndarray:
    """First ``n`` convolution weights of the discrete ``D^a`` (Eq 13), without ``h^-a``.

    ``scheme="gl"``: Grunwald-Letnikov ``g_j`` (first order,
    :func:`pneustudy.fractional.gl_weights`). ``scheme="wsgd"`` (default): weighted shifted GL,
    ``(1 + a/2) g_j - (a/2) g_{j-1}``, second order.

    Parameters
    ----------
    alpha : float
        Order in (0, 2).
    n : int
        Number of weights.
    scheme : {'wsgd', 'gl'}

    Returns
    -------
    numpy.ndarray
    """
    check_range("alpha", alpha, 0, 2, lo_open=True, hi_open=True)
    if scheme not in ("wsgd", "gl"):
        raise ValueError(f"scheme: {scheme!r} is not allowed; allowed 'wsgd', 'gl'")
    g = gl_weights(alpha, int(n))
    if scheme == "gl":
        return g
    w = (1.0 + alpha / 2.0) * g
    w[1:] -= (alpha / 2.0) * g[:-1]
    return w


def _weights_at(alpha: float, j: np.ndarray, scheme: str) -> np.ndarray:
    """The weights of :func:`step_weights` at the indices ``j`` (all ``> alpha``) only, from
    ``g_j = Gamma(j - a) / (Gamma(-a) Gamma(j + 1))`` in logarithms: the same values as the
    recurrence to about 1e-9 relative (the rounding of the logarithms), without forming the ``j[-1]`` weights before them."""
    from scipy.special import gammaln, gammasgn

    a = float(alpha)
    if a == 1.0:   # Gamma(-1) is infinite: g_j = 0 for j >= 2
        return np.zeros(j.shape)

    def g(jj: np.ndarray) -> np.ndarray:
        jj = jj.astype(float)
        return gammasgn(-a) * np.exp(gammaln(jj - a) - gammaln(jj + 1.0) - gammaln(-a))

    if scheme == "gl":
        return g(j)
    return (1.0 + a / 2.0) * g(j) - (a / 2.0) * g(j - 1)


@functools.lru_cache(maxsize=256)
def soe_tail(alpha: float, memory: int, n_max: int, scheme: str = "wsgd",
             dx: float = SOE_DX) -> tuple[np.ndarray, np.ndarray, float]:
    """Sum-of-exponentials approximation of the tail weights ``w_j``, ``memory < j <= n_max``.

    Returns ``(r, d, weight_tol)``: rates ``r_l`` in (0, 1), coefficients ``d_l = c_l r_l^(K+1)``
    (``K = memory``) such that ``w_j ~ sum_l d_l r_l^(j-K-1)``, and the largest relative
    weight error measured on 400 log-spaced ``j`` in ``(K, n_max]``. See :mod:`pneustudy.simulate` (Fractional term).
    At an integer order (``alpha = 1``) the tail weights are exactly zero: no exponentials
    (``r``, ``d`` empty) and ``weight_tol = 0``.

    Parameters
    ----------
    alpha : float
        Order in (0, 2).
    memory : int
        ``K``, the number of exact terms.
    n_max : int
        Longest history (steps) to be accurate for.
    scheme : {'wsgd', 'gl'}
    dx : float
        Trapezoidal spacing in ``log s``.
    """
    a = float(alpha)
    K = int(memory)
    if K < 2:
        raise ValueError(f"memory: {K} is out of range; allowed [2, inf)")
    n_max = max(int(n_max), K + 2)
    C = -math.sin(math.pi * a) / math.pi
    s_max = 40.0 / (K - a)
    s_min = 1e-9 ** (1.0 / (1.0 + a)) / n_max
    x = np.arange(math.log(s_min), math.log(s_max) + dx, dx)
    s = np.exp(x)
    r = np.exp(-s)
    c = C * dx * s * np.exp(a * s) * (-np.expm1(-s)) ** a
    if scheme == "wsgd":
        c = c * (1.0 + a / 2.0 - (a / 2.0) * np.exp(s))
    d = c * r ** (K + 1)
    j = np.unique(np.round(np.geomspace(K + 1, n_max, 400)).astype(np.int64))
    w = _weights_at(a, j, scheme)
    if not np.any(w != 0.0):
        # an integer order (a = 1): the weights past the first few are exactly zero, the
        # history is finite and needs no tail
        r, d = np.zeros(0), np.zeros(0)
        r.setflags(write=False)
        d.setflags(write=False)
        return r, d, 0.0
    approx = np.exp(np.log(r)[None, :] * (j[:, None] - K - 1)) @ d
    nz = w != 0.0
    tol = float(np.max(np.abs(approx[nz] - w[nz]) / np.abs(w[nz])))
    r.setflags(write=False)
    d.setflags(write=False)
    return r, d, tol


@functools.lru_cache(maxsize=256)
def exact_weights(alpha: float, memory: int, scheme: str = "wsgd") -> np.ndarray:
    """The first ``memory + 1`` weights of :func:`step_weights`, cached and read-only.

    Parameters
    ----------
    alpha : float
        Order in (0, 2).
    memory : int
        ``K``, the number of exact history terms.
    scheme : {'wsgd', 'gl'}

    Returns
    -------
    numpy.ndarray
        Read-only array of ``memory + 1`` weights.
    """
    w = step_weights(alpha, memory + 1, scheme)
    w.setflags(write=False)
    return w
