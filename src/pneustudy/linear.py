"""Linearised rig around static equilibrium: exact and rational (python-control) models.

The platform of moving mass ``m = p.rig.moving_mass`` rides on the linearised spring

``k_eff(s) = k + b_n s^a``,  ``k = spring.static_stiffness(p) = n (k_g + k_x) + k_support``
(Eq 11, 17, 27), ``b_n = n b`` and ``a = p.rubber.alpha`` (the fractional Kelvin-Voigt
element of Eq 12 in the Laplace domain, ``n = p.rig.n_springs``). With base (bogie) motion
``x_b`` and platform motion ``x``, ``m x'' = k_eff (x_b - x)``, so the transmissibility is

``T(s) = k_eff(s) / (m s^2 + k_eff(s))``,

the same for displacement, velocity and acceleration ratios (Eq 28 uses velocities).

**Compliant mount.** With ``p.rig.mount_stiffness = k_c > 0`` the payload ``m =
p.rig.payload`` is a second mass on a mount ``Z_c = k_c + j w c_c``
(``c_c = 2 zeta_c sqrt(k_c m)``, ``zeta_c = p.rig.mount_damping_ratio``) on the platform of
mass ``M_p = p.rig.platform_mass``, which rides on the spring and carries the sensor. The
payload follows the platform through ``H_c = Z_c / (Z_c - m w^2)`` and loads it like a mass
``m H_c``, so the platform (sensor) transmissibility is

``T = K / (K - M_p w^2 - m w^2 H_c)``,  ``K = k_eff(j w)``,

evaluated as ``K (Z_c - m w^2) / ((K - M_p w^2)(Z_c - m w^2) - m w^2 Z_c)`` (finite at an
undamped mount's resonance). ``k_c -> inf`` gives back the one-mass model with ``m + M_p``;
``mount_stiffness = 0`` (the default) *is* the one-mass model, computed exactly as before.

Two representations:

* **exact**: :func:`k_eff`, :func:`transmissibility`, :func:`transmissibility_complex`,
  :func:`frd` evaluate ``(j omega)^a`` with the true fractional power;
* **rational**: :func:`tf_model`, :func:`ss_model`, :func:`plant_model` replace ``s^a`` by
  :func:`pneustudy.fractional.oustaloup` (or ``matsuda``) and give python-control systems
  (poles, margins, ``bode_plot``, ``forced_response``, LQR design). With the default band
  (:data:`DEFAULT_BAND`) and ``order = 5`` they agree with the exact response within 1 %
  over 0.5-200 Hz (tests/test_linear.py; measured below 0.6 %).

Examples
--------
>>> from pneustudy import params, linear
>>> p = params.load("baseline").operating_point(mass_kg=10, pressure_bar=1.2)
>>> T = linear.transmissibility(p, [40.0, 100.0])
>>> [round(float(x), 3) for x in T]
[0.196, 0.13]
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Literal

import numpy as np

from . import fractional, spring
from ._api import fill_doc
from ._validate import check_array, check_positive
from .params import ParameterSet

if TYPE_CHECKING:
    import control

__all__ = [
    "DEFAULT_BAND",
    "k_eff",
    "RealPair",
    "mass_transfer",
    "body_transfer",
    "transmissibility_complex",
    "transmissibility",
    "frd",
    "natural_frequency_hz",
    "crossing_frequency_hz",
    "plant_model",
    "ss_model",
    "tf_model",
]

#: Parameters entries that several docstrings share (:func:`pneustudy._api.fill_doc`).
_POINT_AND_FREQ = """p : ParameterSet
    Operating point (payload, pressure) and spring/rubber parameters.
freq_hz : array_like
    Frequencies (Hz), ``>= 0``."""
_RATIONAL_PARAMETERS = """p : ParameterSet
    Operating point (payload, pressure) and spring/rubber parameters.
order : int
    Order of the approximation of ``s^(a - floor(a))``.
w_low, w_high : float, optional
    Fitted band (rad/s); default :data:`DEFAULT_BAND`.
approx : {'oustaloup', 'matsuda'}
    Rational approximation of the fractional power."""

#: Default fitted band (rad/s) of the rational approximation of ``s^a``: 2.5 decades below
#: 0.5 Hz and above 200 Hz. With ``order = 5`` (11 Oustaloup pairs) the complex relative
#: error of ``s^r`` over 0.5-200 Hz is below 0.5 % for every ``r`` in (0, 1); a narrower band
#: (2 decades) puts the edge phase error near 1 %, a wider one (3 decades) the ripple.
DEFAULT_BAND: tuple[float, float] = (2 * math.pi * 0.5 / 10**2.5, 2 * math.pi * 200.0 * 10**2.5)


def _coefficients(p: ParameterSet) -> tuple[float, float, float, float]:
    """``(m, k, b_n, a)`` of the linearised rig (SI); ``m`` is the one-mass moving mass."""
    if not isinstance(p, ParameterSet):
        raise ValueError(f"p: expected a ParameterSet, got {type(p).__name__}")
    return (p.rig.moving_mass, spring.static_stiffness(p), p.rubber.b * p.rig.n_springs, p.rubber.alpha)


def _rig_coefficients(p, gas: bool = True) -> tuple[float, float, float, float, tuple | None]:
    """``(m, k, b_n, a, mount)`` of :func:`plant_model` from a parameter set or a resolved rig."""
    if isinstance(p, ParameterSet):
        m, k, b, a = _coefficients(p)
        if not gas:
            k -= p.rig.n_springs * float(spring.gas_stiffness(p.geometry, p.gas))
        return m, k, b, a, _mount(p)
    if not all(hasattr(p, f) for f in ("m_plat", "k_gas", "k_rubber", "nb", "has_mount")):
        raise ValueError(f"p: expected a ParameterSet or a RigModel, got {type(p).__name__}")
    k = p.k_rubber + p.k_support + (p.k_gas if gas else 0.0)
    mt = (p.m_platform, p.m0, p.k_mount, p.c_mount) if p.has_mount else None
    return p.m_total, k, p.nb, p.alpha, mt


def _mount(p: ParameterSet) -> tuple[float, float, float, float] | None:
    """``(M_p, m, k_c, c_c)`` of a compliant mount, or None for the one-mass model."""
    rig = p.rig
    if not rig.has_mount:
        return None
    return rig.platform_mass, rig.payload, rig.mount_stiffness, rig.mount_damping


class RealPair:
    """A complex number as two reals ``re + j im``, for arithmetic on casadi symbols.

    casadi has no complex type; :func:`body_transfer` written on ``RealPair`` operands is the same
    transfer function on floats, numpy arrays or casadi expressions (the spring optimiser,
    :mod:`pneustudy.design`, builds ``|T|^2`` this way). Supports ``+ - * /`` with reals and
    pairs, integer powers, :meth:`abs2` and :meth:`to_complex`.

    Parameters
    ----------
    re, im : float, numpy.ndarray or casadi expression
        Real and imaginary parts.
    """

    __slots__ = ("re", "im")

    def __init__(self, re, im=0.0):
        self.re, self.im = re, im

    @staticmethod
    def _of(x) -> "RealPair":
        return x if isinstance(x, RealPair) else RealPair(x, 0.0)

    def __add__(self, o):
        o = self._of(o)
        return RealPair(self.re + o.re, self.im + o.im)

    __radd__ = __add__

    def __sub__(self, o):
        o = self._of(o)
        return RealPair(self.re - o.re, self.im - o.im)

    def __rsub__(self, o):
        return self._of(o) - self

    def __mul__(self, o):
        o = self._of(o)
        return RealPair(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)

    __rmul__ = __mul__

    def __truediv__(self, o):
        o = self._of(o)
        d = o.abs2()
        return RealPair((self.re * o.re + self.im * o.im) / d, (self.im * o.re - self.re * o.im) / d)

    def __rtruediv__(self, o):
        return self._of(o) / self

    def __pow__(self, k: int):
        if not isinstance(k, int) or k < 0:
            raise ValueError(f"k: {k!r} is not allowed; allowed a non-negative integer power")
        out = RealPair(1.0, 0.0)
        for _ in range(k):
            out = out * self
        return out

    def abs2(self):
        """``|z|^2 = re^2 + im^2``."""
        return self.re * self.re + self.im * self.im

    def to_complex(self):
        """``re + 1j im`` (numpy values only)."""
        return np.asarray(self.re) + 1j * np.asarray(self.im)


def mass_transfer(K, m: float, s):
    """``T(s) = K / (K + m s^2)``: a mass ``m`` on the spring impedance ``K(s)``, base-driven.

    The one-mass body transfer that every transmissibility of the toolbox is built on
    (:func:`body_transfer`, the Table 2 mechanisms, the protocol readings). Plain arithmetic, so
    ``K`` and ``s`` may be numpy arrays (complex) or anything with ``+``, ``*``, ``/`` and ``**``.

    Parameters
    ----------
    K : array of complex
        Spring impedance at ``s`` (N/m).
    m : float
        Moving mass (kg).
    s : array of complex
        Laplace variable (rad/s); ``1j * w`` for the frequency response.

    Returns
    -------
    array of complex
    """
    return K / (K + m * s**2)


def body_transfer(K, rig, s, output: Literal["platform", "payload"] = "platform"):
    """``T(s)`` of the rig's bodies for a given spring impedance ``K(s)`` (N/m), written once.

    One mass: :func:`mass_transfer` with ``rig.moving_mass``. With a compliant mount the platform
    (sensor) response ``T = K (Z_c + m s^2) / ((K + M_p s^2)(Z_c + m s^2) + m s^2 Z_c)``,
    ``Z_c = k_c + c_c s``, and the payload's ``T Z_c / (Z_c + m s^2)``. Candidate spring laws (a
    Zener rubber, a parallel path) reuse it with their own ``K``.

    Parameters
    ----------
    K : array of complex
        Spring impedance at ``s`` (N/m), broadcastable with ``s``.
    rig : Rig
        The rig's bodies (``moving_mass``; with a mount ``platform_mass``, ``payload``,
        ``mount_stiffness``, ``mount_damping``).
    s : array of complex
        Laplace variable (rad/s).
    output : {'platform', 'payload'}
        Whose motion over the base motion; identical without a mount.

    Returns
    -------
    array of complex
    """
    if output not in ("platform", "payload"):
        raise ValueError(f"output: {output!r} is not allowed; allowed 'platform', 'payload'")
    if not rig.has_mount:
        return mass_transfer(K, rig.moving_mass, s)
    Mp, m, kc, cc = rig.platform_mass, rig.payload, rig.mount_stiffness, rig.mount_damping
    Zc = kc + cc * s
    D = Zc + m * s**2
    T = K * D / ((K + Mp * s**2) * D + m * s**2 * Zc)
    return T if output == "platform" else T * Zc / D


def _freq(name: str, values) -> np.ndarray:
    arr = check_array(name, values)
    if np.any(arr < 0):
        raise ValueError(f"{name}: {arr[arr < 0][0]:g} is out of range; allowed [0, inf)")
    return arr


def k_eff(p: ParameterSet, omega) -> np.ndarray:
    """Complex dynamic stiffness ``k + b_n (j omega)^a`` of the rig's spring path (N/m).

    Eq 12 in the frequency domain added to the gas stiffness (Eq 11) and the support path
    (Eq 27).

    Parameters
    ----------
    p : ParameterSet
        Operating point (payload, pressure) and spring/rubber parameters.
    omega : array_like
        Angular frequency (rad/s), ``>= 0``.

    Returns
    -------
    numpy.ndarray of complex
        1-D, one value per frequency.
    """
    _, k, b, a = _coefficients(p)
    w = _freq("omega", omega)
    return k + b * fractional.fractional_response(a, w)


@fill_doc(point_and_freq=_POINT_AND_FREQ)
def transmissibility_complex(p: ParameterSet, freq_hz, output: Literal["platform", "payload"] = "platform"
                             ) -> np.ndarray:
    """Exact complex transmissibility ``T(j w) = k_eff / (k_eff - m w^2)``, ``w = 2 pi f``.

    With a compliant mount (``p.rig.mount_stiffness > 0``) the platform (sensor) response
    ``K / (K - M_p w^2 - m w^2 H_c)`` of the module doc, or the payload's ``T H_c``.

    Parameters
    ----------
    %(point_and_freq)s
    output : {'platform', 'payload'}
        Whose motion over the base motion: the platform's (the sensor, Eq 28; default) or the
        payload's. Identical without a mount.

    Returns
    -------
    numpy.ndarray of complex
        Platform (or payload) motion over base motion (displacement, velocity or acceleration).
    """
    if output not in ("platform", "payload"):
        raise ValueError(f"output: {output!r} is not allowed; allowed 'platform', 'payload'")
    _coefficients(p)  # validates p
    w = 2 * math.pi * _freq("freq_hz", freq_hz)
    return body_transfer(k_eff(p, w), p.rig, 1j * w, output)


@fill_doc(point_and_freq=_POINT_AND_FREQ)
def transmissibility(p: ParameterSet, freq_hz, output: Literal["platform", "payload"] = "platform"
                     ) -> np.ndarray:
    """Exact transmissibility modulus ``|T(j 2 pi f)|`` (a ratio, not %), Eq 28 for the linear rig.

    Parameters
    ----------
    %(point_and_freq)s
    output : {'platform', 'payload'}
        The platform's (sensor, default) or the payload's motion; see
        :func:`transmissibility_complex`.

    Returns
    -------
    numpy.ndarray
        1-D, ``|T|`` per frequency; see :func:`transmissibility_complex`.
    """
    return np.abs(transmissibility_complex(p, freq_hz, output))


def frd(p: ParameterSet, freq_hz) -> control.FrequencyResponseData:
    """Exact transmissibility as a :class:`control.FrequencyResponseData` (omega in rad/s).

    Parameters
    ----------
    p : ParameterSet
        Operating point (payload, pressure) and spring/rubber parameters.
    freq_hz : array_like
        Frequencies (Hz), ``>= 0``; stored as ``omega = 2 pi f``.

    Returns
    -------
    control.FrequencyResponseData
        Input ``'x_b'``, output ``'x'``.
    """
    import control  # heavy (about 1 s of start-up): only the python-control models need it

    f = _freq("freq_hz", freq_hz)
    return control.FrequencyResponseData(transmissibility_complex(p, f), 2 * math.pi * f,
                                         inputs="x_b", outputs="x", name="T_exact")


def natural_frequency_hz(p: ParameterSet) -> float:
    """Undamped natural frequency ``sqrt(k/m) / (2 pi)`` (Hz), Eq 26-27 (= ``spring.natural_frequency``).

    With a compliant mount the rig has two undamped modes, the roots of
    ``(k - M_p w^2 + k_c)(k_c - m w^2) = k_c^2``; this returns the lower one, the
    **suspension mode** (platform and payload in phase on the spring, the mode the paper's
    Eq 26 describes; it tends to ``sqrt(k/(M_p + m))`` as ``k_c -> inf``). The upper one is
    the mount mode (payload against platform). ``spring.natural_frequency`` keeps the
    one-mass value.

    Parameters
    ----------
    p : ParameterSet
        Operating point (payload, pressure) and spring/rubber parameters.

    Returns
    -------
    float
    """
    mt = _mount(p) if isinstance(p, ParameterSet) else None
    if mt is None:
        return spring.natural_frequency(p)
    Mp, m, kc, _ = mt
    k = spring.static_stiffness(p)
    if Mp <= 0:  # massless platform: the spring and the mount in series carry the payload
        return math.sqrt(k * kc / (k + kc) / m) / (2 * math.pi)
    # Mp m w^4 - (Mp kc + m (k + kc)) w^2 + k kc = 0, lower root (stable form)
    B = Mp * kc + m * (k + kc)
    disc = math.sqrt(max(B * B - 4.0 * Mp * m * k * kc, 0.0))
    w2 = 2.0 * k * kc / (B + disc)
    return math.sqrt(w2) / (2 * math.pi)


def crossing_frequency_hz(p: ParameterSet, f_lo: float = 0.1, f_hi: float = 1000.0) -> float:
    """Frequency (Hz) above which ``|T| < 1``: the start of the isolation band.

    Exactly, ``|T| < 1`` iff ``m w^2 > 2 Re k_eff(j w) = 2 (k + b_n w^a cos(a pi/2))``; the
    root of ``g(w) = m w^2 - 2 Re k_eff`` is found with Brent's method on the exact response.
    For ``0 < a < 2``, ``g(w) / w^a`` is increasing, so there is at most one crossing.
    (Without damping it is ``sqrt(2) f_n``.)

    With a compliant mount ``|T|`` of the platform may cross 1 more than once (near the mount
    mode); ``ln |T|`` is then tabulated on 400 log-spaced points of the bracket and the last
    downward crossing (above which ``|T| < 1`` up to ``f_hi``) is refined with Brent's method
    on the exact response. It lies above the suspension mode of :func:`natural_frequency_hz`.

    Parameters
    ----------
    p : ParameterSet
        Operating point (payload, pressure) and spring/rubber parameters.
    f_lo, f_hi : float
        Search bracket (Hz), ``0 < f_lo < f_hi``.

    Raises
    ------
    ValueError
        If ``|T|`` does not cross 1 inside ``[f_lo, f_hi]``.
    """
    f_lo = check_positive("f_lo", f_lo, unit="Hz")
    f_hi = check_positive("f_hi", f_hi, unit="Hz")
    if not f_hi > f_lo:
        raise ValueError(f"f_hi: {f_hi:g} Hz must exceed f_lo = {f_lo:g} Hz; allowed (f_lo, inf)")
    from scipy.optimize import brentq  # scipy.optimize: about 0.3 s of start-up, only here

    m, _, _, _ = _coefficients(p)
    if _mount(p) is not None:
        return _crossing_mount(p, f_lo, f_hi)

    def g(log_f: float) -> float:
        w = 2 * math.pi * math.exp(log_f)
        return float(m * w**2 - 2 * k_eff(p, w)[0].real)

    lo, hi = math.log(f_lo), math.log(f_hi)
    if g(lo) > 0:
        raise ValueError(f"f_lo: |T| < 1 already at {f_lo:g} Hz; allowed a lower f_lo")
    if g(hi) <= 0:
        raise ValueError(f"f_hi: |T| >= 1 up to {f_hi:g} Hz; allowed a higher f_hi")
    return math.exp(brentq(g, lo, hi, xtol=1e-14, rtol=1e-13))


def _crossing_mount(p: ParameterSet, f_lo: float, f_hi: float) -> float:
    from scipy.optimize import brentq

    def g(log_f: float) -> float:
        return float(np.log(transmissibility(p, [math.exp(log_f)])[0]))

    lo, hi = math.log(f_lo), math.log(f_hi)
    x = np.linspace(lo, hi, 400)
    y = np.log(transmissibility(p, np.exp(x)))
    if y[0] < 0 and np.all(y < 0):
        raise ValueError(f"f_lo: |T| < 1 already at {f_lo:g} Hz; allowed a lower f_lo")
    if y[-1] >= 0:
        raise ValueError(f"f_hi: |T| >= 1 up to {f_hi:g} Hz; allowed a higher f_hi")
    k = int(np.flatnonzero(y >= 0)[-1])
    return math.exp(brentq(g, x[k], x[k + 1], xtol=1e-14, rtol=1e-13))


# --------------------------------------------------------------------------------------------
# rational models
# --------------------------------------------------------------------------------------------

def _approx_zpk(a: float, order: int, w_low: float | None, w_high: float | None,
                approx: str) -> tuple[np.ndarray, np.ndarray, float, int]:
    lo = DEFAULT_BAND[0] if w_low is None else w_low
    hi = DEFAULT_BAND[1] if w_high is None else w_high
    if approx == "oustaloup":
        return fractional.oustaloup_zpk(a, lo, hi, order)
    if approx == "matsuda":
        return fractional.matsuda_zpk(a, lo, hi, order)
    raise ValueError(f"approx: {approx!r} is not allowed; allowed 'oustaloup', 'matsuda'")


def _filter_ss(zeros: np.ndarray, poles: np.ndarray, gain: float, scaled: bool = True
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Well-scaled cascade realisation of ``gain prod (s - z_i)/(s - p_i)`` (real roots).

    Section ``i``: ``xi_i' = p_i xi_i + beta_i u_i``, ``y_i = gamma_i xi_i + u_i`` with
    ``beta_i gamma_i = p_i - z_i`` split symmetrically, ``u_1 = gain * e``, ``u_{i+1} = y_i``.
    The state matrix is lower triangular with the (real) poles on its diagonal. With
    ``scaled=False``, ``beta_i = 1`` and ``gamma_i = p_i - z_i`` (the unit-input cascade).
    """
    n = len(poles)
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[gain]])
    if np.iscomplexobj(zeros) or np.iscomplexobj(poles):
        import control  # heavy: only for complex roots (not produced by the built-in approximations)

        sys = control.ss(control.tf(gain * np.real(np.poly(zeros)), np.real(np.poly(poles))))
        return sys.A, sys.B, sys.C, sys.D
    order_idx = np.argsort(poles)[::-1]  # slow sections first
    z, pl = zeros[order_idx], poles[order_idx]
    d = pl - z
    beta = np.sqrt(np.abs(d)) if scaled else np.ones_like(d)
    gamma = np.sign(d) * beta if scaled else d
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    # input to section i is gain*e + sum_{j<i} gamma_j xi_j
    for i in range(n):
        A[i, i] = pl[i]
        A[i, :i] = beta[i] * gamma[:i]
        B[i, 0] = beta[i] * gain
    C[0, :] = gamma
    return A, B, C, np.array([[gain]])


def plant_model(p: ParameterSet, *, order: int = 5, w_low: float | None = None,
                w_high: float | None = None,
                approx: Literal["oustaloup", "matsuda"] = "oustaloup",
                balance: bool = False, gas: bool = True, scaled_filter: bool = True) -> control.StateSpace:
    """Rational state-space plant with base velocity and actuator force inputs.

    ``m v' = -k z - b_n D^a z + F``, ``z' = v - v_b``, with ``D^a z`` replaced by the rational
    filter (``G(s) z`` for ``a < 1``; ``G(s) z'`` with ``z' = v - v_b`` for ``1 < a < 2``,
    ``G ~ s^(a-1)``; exactly ``z'`` for ``a = 1``; none for ``b = 0``).

    Inputs ``['v_b', 'F']``: base (bogie) velocity (m/s) and an actuator force on the
    platform (N, upwards). States ``['z', 'v', 'xi0', ...]``: spring deflection
    ``z = x - x_b`` (m, the rig's convention, :mod:`pneustudy.rig`), platform velocity ``v`` (m/s) and the filter's cascade states
    (section by section, slowest pole first, scaled so that each section's input and output
    gains are equal). Outputs ``['v', 'acc', 'z']``: platform velocity (m/s), platform
    acceleration (m/s^2) and spring deflection (m). ``v / v_b`` is the transmissibility
    ``T(s)``, as is ``x / x_b``.

    With a compliant mount (``p.rig.mount_stiffness > 0``) the platform mass is
    ``M_p = platform_mass`` (must be > 0) and two states follow the filter's: ``'q'``, the
    payload displacement relative to the platform (m, 0 at static equilibrium), and
    ``'v_p'``, the payload velocity (m/s): ``M_p v' = k z + b_n D^a z + k_c q + c_c (v_p - v)
    + F``, ``q' = v_p - v``, ``m v_p' = -k_c q - c_c (v_p - v)``; a fourth output ``'v_p'``
    is added. Without a mount the system is exactly the one-mass model above.

    Parameters
    ----------
    p : ParameterSet
        Operating point (payload, pressure) and spring/rubber parameters.
    order : int
        Order of the approximation of ``s^(a - floor(a))``
        (see :func:`pneustudy.fractional.oustaloup`).
    w_low, w_high : float, optional
        Fitted band (rad/s); default :data:`DEFAULT_BAND`.
    approx : {'oustaloup', 'matsuda'}
    balance : bool
        Rescale the states by a diagonal similarity of powers of two
        (:func:`scipy.linalg.matrix_balance`, exact in floating point): ``x = S x_s``.
        The baseline's ``cond(A)`` drops from about 4e8 to 1e7 (the spread of its poles);
        the scaled states are named ``'z_s'``, ``'v_s'``, ... and ``S`` is exposed as the
        attribute ``state_scaling`` of the result.
    gas : bool
        With the sealed chambers' gas stiffness in ``k`` (default). ``False`` leaves it out: an
        actuator that makes the chamber pressure a state (the valve of
        :mod:`pneustudy.actuators`) carries it in its own block.
    scaled_filter : bool
        The filter's cascade sections scaled to equal input and output gains (default);
        ``False``: each section driven with gain 1, its output gain ``p_i - z_i`` (the
        states of the active design models, whose Kalman and Riccati scalings are set for them).

    ``p`` may also be a resolved rig (:class:`pneustudy.rig.RigModel`: the active plants' rig,
    whose fields may differ from a parameter set's); its ``m_plat``, ``k_gas``, ``k_rubber``,
    ``k_support``, ``nb``, ``alpha`` and mount are used.

    Returns
    -------
    control.StateSpace
    """
    import control  # heavy (about 1 s of start-up): only the python-control models need it

    m, k, b, a, mt = _rig_coefficients(p, gas)
    if mt is not None:
        if mt[0] <= 0:
            raise ValueError("p: rig.platform_mass must be > 0 for a rational model with a compliant mount "
                             "(rig.mount_stiffness > 0); allowed (0, 1000] kg")
        m = mt[0]
    if b == 0.0:
        Af, Bf, Cf, Df = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1))
        kint = 0
    else:
        zf, pf, gf, kint = _approx_zpk(a, order, w_low, w_high, approx)
        Af, Bf, Cf, Df = _filter_ss(zf, pf, gf, scaled_filter)
    nf = Af.shape[0]
    n = 2 + nf + (2 if mt is not None else 0)
    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    # rows: z, v, xi; e = filter input: z (a < 1) or z' = v - v_b (a >= 1)
    A[0, 1] = 1.0
    B[0, 0] = -1.0
    # D^a z = Cf xi + Df e
    if kint == 0:
        e_state = np.zeros(n)
        e_state[0] = 1.0
        e_in = np.zeros(2)
    else:
        e_state = np.zeros(n)
        e_state[1] = 1.0
        e_in = np.array([-1.0, 0.0])
    fs = slice(2, 2 + nf)
    A[fs, :] = Bf @ e_state[None, :]
    A[fs, fs] += Af
    B[fs, :] = Bf @ e_in[None, :]
    frac_state = np.zeros(n)
    frac_state[fs] = Cf[0]
    frac_state += Df[0, 0] * e_state
    frac_in = Df[0, 0] * e_in
    acc_state = -(b * frac_state) / m
    acc_state[0] -= k / m
    acc_in = -(b * frac_in) / m + np.array([0.0, 1.0 / m])
    outputs = ["v", "acc", "z"]
    states = ["z", "v"] + [f"xi{i}" for i in range(nf)]
    if mt is not None:
        _, mpay, kc, cc = mt
        iq, ivp = n - 2, n - 1
        acc_state[iq] += kc / m
        acc_state[ivp] += cc / m
        acc_state[1] -= cc / m
        A[iq, ivp], A[iq, 1] = 1.0, -1.0
        A[ivp, iq], A[ivp, ivp], A[ivp, 1] = -kc / mpay, -cc / mpay, cc / mpay
        outputs.append("v_p")
        states += ["q", "v_p"]
    A[1, :] = acc_state
    B[1, :] = acc_in
    C = np.zeros((len(outputs), n))
    D = np.zeros((len(outputs), 2))
    C[0, 1] = 1.0
    C[1, :] = acc_state
    D[1, :] = acc_in
    C[2, 0] = 1.0
    if mt is not None:
        C[3, n - 1] = 1.0
    scaling = np.ones(n)
    if balance:
        from scipy.linalg import matrix_balance  # scipy.linalg: 0.1-0.3 s of start-up, only with balance=True

        _, S = matrix_balance(A, permute=False, separate=True)
        scaling = S[0]
        A = A * (1.0 / scaling)[:, None] * scaling[None, :]
        B = B / scaling[:, None]
        C = C * scaling[None, :]
        states = [f"{name}_s" for name in states]
    sys = control.ss(A, B, C, D, inputs=["v_b", "F"], outputs=outputs, states=states,
                     name="rig_plant")
    sys.state_scaling = scaling
    return sys


@fill_doc(rational_parameters=_RATIONAL_PARAMETERS)
def ss_model(p: ParameterSet, *, order: int = 5, w_low: float | None = None,
             w_high: float | None = None,
             approx: Literal["oustaloup", "matsuda"] = "oustaloup",
             balance: bool = False) -> control.StateSpace:
    """Rational transmissibility ``T(s)`` as a SISO :class:`control.StateSpace`.

    The ``v_b -> v`` channel of :func:`plant_model` (same states: ``z``, ``v``, filter
    cascade, and ``q``, ``v_p`` with a compliant mount). The realisation is minimal for ``b > 0`` (distinct real filter poles and zeros,
    none shared with the mass) and built section by section instead of from polynomial
    coefficients, which keeps it well-conditioned for LQR/H-infinity design; ``balance=True``
    additionally applies the exact diagonal scaling of :func:`plant_model`.

    Parameters
    ----------
    %(rational_parameters)s
    balance : bool
        Apply the exact diagonal state scaling (see :func:`plant_model`).

    Returns
    -------
    control.StateSpace
        Input ``'v_b'``, output ``'v'``.
    """
    import control  # heavy (about 1 s of start-up): only the python-control models need it

    full = plant_model(p, order=order, w_low=w_low, w_high=w_high, approx=approx, balance=balance)
    sys = control.ss(full.A, full.B[:, :1], full.C[:1, :], full.D[:1, :1], inputs=["v_b"],
                     outputs=["v"], states=list(full.state_labels), name="T_ss")
    sys.state_scaling = full.state_scaling
    return sys


@fill_doc(rational_parameters=_RATIONAL_PARAMETERS)
def tf_model(p: ParameterSet, *, order: int = 5, w_low: float | None = None,
             w_high: float | None = None,
             approx: Literal["oustaloup", "matsuda"] = "oustaloup") -> control.TransferFunction:
    """Rational transmissibility ``T(s) = k_eff(s) / (m s^2 + k_eff(s))`` as a TransferFunction.

    ``s^a`` is replaced by ``s^floor(a) N(s)/D(s)`` (:func:`pneustudy.fractional.oustaloup` with ``2
    order + 1`` zero/pole pairs, or :func:`pneustudy.fractional.matsuda` with ``order`` pairs), so
    ``T = (k D + b_n s^floor(a) N) / (m s^2 D + k D + b_n s^floor(a) N)``.
    With a compliant mount, ``T = K (Z_c + m s^2) / ((K + M_p s^2)(Z_c + m s^2) + m s^2 Z_c)``
    with ``Z_c = k_c + c_c s`` (module doc), multiplied out over ``D``.
    With the defaults the modulus agrees with :func:`transmissibility` within 1 % over
    0.5-200 Hz (measured 0.55 %); ``approx='matsuda'`` needs ``order >= 12`` for that
    (measured 1.0 % at 10 pairs, 0.33 % at 12).

    Parameters
    ----------
    %(rational_parameters)s

    Returns
    -------
    control.TransferFunction
        Input ``'x_b'``, output ``'x'``.
    """
    import control  # heavy (about 1 s of start-up): only the python-control models need it

    m, k, b, a = _coefficients(p)
    mt = _mount(p)
    if b == 0.0 and mt is None:
        return control.tf([k], [m, 0.0, k], inputs="x_b", outputs="x", name="T_tf")
    if b == 0.0:
        Nf, Df, kint = np.array([0.0]), np.array([1.0]), 0
    else:
        zf, pf, gf, kint = _approx_zpk(a, order, w_low, w_high, approx)
        Nf = gf * np.real(np.poly(zf)) if len(zf) else np.array([gf])
        Df = np.real(np.poly(pf)) if len(pf) else np.array([1.0])
    damp = b * np.concatenate([Nf, np.zeros(kint)])
    num = np.polyadd(k * Df, damp)
    if mt is None:
        den = np.polyadd(np.polymul([m, 0.0, 0.0], Df), num)
        return control.tf(num, den, inputs="x_b", outputs="x", name="T_tf")
    Mp, mpay, kc, cc = mt
    Zc = np.array([cc, kc])
    Dc = np.polyadd([mpay, 0.0, 0.0], Zc)                       # Z_c + m s^2
    num_t = np.polymul(num, Dc)                                  # K D (Z_c + m s^2)
    den = np.polyadd(np.polymul(np.polyadd(num, np.polymul([Mp, 0.0, 0.0], Df)), Dc),
                     np.polymul(np.polymul([mpay, 0.0, 0.0], Zc), Df))
    return control.tf(num_t, den, inputs="x_b", outputs="x", name="T_tf")
