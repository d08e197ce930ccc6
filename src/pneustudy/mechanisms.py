"""Physics of the Table 2 candidates: how each explanation predicts the transmissibility of a row.

The paper's rig itself (mass, springs, payload mount) is :mod:`pneustudy.linear`; this module adds
what the candidate explanations of Table 2 put on top of it, at one operating point: a coupled
payload fraction, a parallel dashpot, a measurement floor ``sqrt(T^2 + (T_fl40 (f/40 Hz)^-beta)^2)``,
Coulomb friction on the relative velocity by its describing function, a Zener rubber, loose payload
plates lifting off above 1 g, a compliant drive path at the source sensor, the rubber's ``b`` set by
its loss factor at 100 Hz (:func:`with_eta`), and Eq 21-22 read with their integrals over time
(:func:`time_integral_ss`).

The **row predictors** (``predict_*``, :func:`nonlinear_predictor`) have the signature of
:attr:`pneustudy.calibrate.ModelSpec.predict`, ``(pset, extras, rows) -> |T|`` per row of a frame
with ``freq_hz``, ``mass_kg``, ``pressure_bar``; the candidates of :mod:`pneustudy.studies.table2`
are these functions with their free parameters. Each row is driven as Table 2 is
(``row_excitation``, :func:`source_amplitude`: the quoted source peak velocity at 40/100 Hz,
the printed 5 mm elsewhere).
"""
from __future__ import annotations

import functools
import math
from typing import Callable, Mapping

import numpy as np
import pandas as pd

from . import linear, protocol, spring, units
from .params import ParameterSet

#: Printed displacement amplitude of the exciter (Section 5.1), m.
AMPLITUDE_PRINTED = 5e-3

Predictor = Callable[[ParameterSet, Mapping[str, float], pd.DataFrame], np.ndarray]


@functools.lru_cache(maxsize=1)
def _vmax_by_freq() -> dict[float, float]:
    from . import paperdata

    ex = paperdata.experiments()
    return {float(f): float(v) for f, v in ex.groupby("freq_hz")["source_peak_velocity_m_s"].first().items()}


def source_vmax() -> float:
    """Velocity limit of the exciter (m/s): mean of the quoted 40 and 100 Hz source maxima (1.462, 1.475 m/s)."""
    return float(np.mean(list(_vmax_by_freq().values())))


def source_amplitude(freq_hz) -> np.ndarray:
    """Bogie amplitude (m) per row: the measured source peak velocity / w at 40/100 Hz, else 5 mm.

    Parameters
    ----------
    freq_hz : array_like
        Row frequencies (Hz).
    """
    vmax = _vmax_by_freq()
    f = np.asarray(freq_hz, float)
    return np.array([vmax[float(fi)] / (2 * math.pi * fi) if float(fi) in vmax else AMPLITUDE_PRINTED for fi in f])


def row_excitation(p: ParameterSet, freq_hz: float) -> ParameterSet:
    """The bogie drive of a Table 2 row: the measured source peak velocity at 40/100 Hz, else 5 mm.

    At the frequencies where the paper quotes the exciter's measured peak velocity
    (:func:`pneustudy.paperdata.experiments`, Section 5.2: 40 and 100 Hz) the row is driven at
    that velocity; elsewhere (3, 7, 10 Hz) at the printed 5 mm amplitude (Section 5.1).

    Parameters
    ----------
    p : ParameterSet
        Operating point.
    freq_hz : float
        Row frequency (Hz).
    """
    vmax = _vmax_by_freq()
    key = float(freq_hz)
    if key in vmax:
        return p.with_values({"excitation.amplitude": 0.0, "excitation.peak_velocity": vmax[key]},
                             source="paper", note="measured source peak velocity (Section 5.2)")
    return p.with_values({"excitation.amplitude": AMPLITUDE_PRINTED, "excitation.peak_velocity": 0.0},
                         source="paper", note="printed 5 mm amplitude (Section 5.1)")


def op_groups(pset: ParameterSet, rows: pd.DataFrame):
    """Yield ``(p, idx, w)`` per operating point of ``rows``: the set there, row indices, rad/s.

    Parameters
    ----------
    pset : ParameterSet
        The model; each group's payload and pressure are set on it.
    rows : pandas.DataFrame
        Columns ``freq_hz``, ``mass_kg``, ``pressure_bar``.
    """
    f = rows["freq_hz"].to_numpy(float)
    groups: dict[tuple[float, float], list[int]] = {}
    for i, k in enumerate(zip(rows["mass_kg"].astype(float), rows["pressure_bar"].astype(float))):
        groups.setdefault(k, []).append(i)
    for (m, pb), idx in groups.items():
        yield pset.operating_point(mass_kg=m, pressure_bar=pb), np.asarray(idx), 2.0 * math.pi * f[idx]


_ROWS_PARAMS = """

    Parameters
    ----------
    pset : ParameterSet
        The model (each row's payload and pressure are set on it).
    ex : mapping
        The model's extra parameters (SI).
    rows : pandas.DataFrame
        Columns ``freq_hz``, ``mass_kg``, ``pressure_bar``.

    Returns
    -------
    numpy.ndarray
        ``|T|`` (ratio) per row.
    """


def _rows_doc(fun: Callable) -> Callable:
    """Append the row predictors' common Parameters section to ``fun``'s one-line docstring."""
    fun.__doc__ = (fun.__doc__ or "").rstrip() + _ROWS_PARAMS
    return fun


def _per_point(pset: ParameterSet, rows: pd.DataFrame, fun: Callable) -> np.ndarray:
    """``T[idx] = fun(p, w, idx)`` over :func:`op_groups`."""
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        T[idx] = fun(p, w, idx)
    return T


def transmissibility_of(K: np.ndarray, m: float, w: np.ndarray) -> np.ndarray:
    """``|K / (K - m w^2)|``: a mass ``m`` on the complex stiffness ``K(jw)``, base-driven.

    Parameters
    ----------
    K, m, w
        The complex stiffness at ``w`` (N/m, array), the moving mass (kg) and the angular
        frequency (rad/s, array).
    """
    return np.abs(linear.mass_transfer(K, m, 1j * w))


def _w(freq_hz) -> np.ndarray:
    return 2.0 * math.pi * np.atleast_1d(np.asarray(freq_hz, dtype=float))


def coupled_mass_transmissibility(p: ParameterSet, freq_hz, coupling: float) -> np.ndarray:
    """T with the moving mass ``platform_mass + coupling * payload``.

    Parameters
    ----------
    p : ParameterSet
        Operating point.
    freq_hz : float or array
        Frequencies (Hz).
    coupling : float
        Fraction ``c`` of the payload that moves with the platform, in [0, 1].
    """
    w = _w(freq_hz)
    return transmissibility_of(linear.k_eff(p, w), p.rig.platform_mass + coupling * p.rig.payload, w)


def parallel_path_transmissibility(p: ParameterSet, freq_hz, c_par: float) -> np.ndarray:
    """T of the one-mass rig with a dashpot ``c_par`` (N s/m, >= 0) beside the spring path.

    Parameters
    ----------
    p, freq_hz
        As :func:`coupled_mass_transmissibility`.
    c_par : float
        The parallel viscous path bogie-platform: ``j w c_par`` added to ``k_eff``.
    """
    w = _w(freq_hz)
    return transmissibility_of(linear.k_eff(p, w) + 1j * w * c_par, p.rig.moving_mass, w)


def measurement_floor(T: np.ndarray, freq_hz, t40: float, beta: float) -> np.ndarray:
    """``sqrt(T^2 + (t40 (f / 40 Hz)^-beta)^2)``: a floor uncorrelated with the motion.

    Parameters
    ----------
    T : array
        True transmissibility (ratio) at ``freq_hz``.
    freq_hz : float or array
        Frequencies (Hz).
    t40 : float
        Floor at 40 Hz (ratio).
    beta : float
        The floor falls as ``f^-beta``.
    """
    f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    return np.sqrt(np.asarray(T, float) ** 2 + (t40 * (f / 40.0) ** (-beta)) ** 2)


def relative_friction_transmissibility(p: ParameterSet, freq_hz, mu: float, amplitude) -> np.ndarray:
    """Describing-function T with Coulomb friction on the relative velocity.

    ``m X0'' = -K (X0 - Xi) - F sign(X0' - Xi')``, ``F = 2 mu m0 g``; friction replaced by the
    equivalent dashpot ``c_eq = 4 F / (pi w Z)`` at the relative amplitude ``Z``:
    ``Z = m w^2 Y / |K + j w c_eq - m w^2|``, iterated to a fixed point (damped, 200 steps).

    Parameters
    ----------
    p : ParameterSet
        Operating point (moving mass ``p.rig.moving_mass``, payload ``m0 = p.rig.payload``).
    freq_hz : float or array
        Frequencies (Hz).
    mu : float
        Bearing friction coefficient.
    amplitude : float or array
        Bogie displacement amplitude ``Y`` (m) at each frequency.
    """
    w = _w(freq_hz)
    m = p.rig.moving_mass
    K = linear.k_eff(p, w)
    Y = np.broadcast_to(np.asarray(amplitude, dtype=float), w.shape)
    F = 2.0 * mu * p.rig.payload * units.G
    Z = m * w**2 * Y / np.abs(K - m * w**2)
    for _ in range(200):
        ceq = 4.0 * F / (math.pi * w * np.maximum(Z, 1e-12))
        Kt = K + 1j * w * ceq
        Zn = m * w**2 * Y / np.abs(Kt - m * w**2)
        if np.allclose(Zn, Z, rtol=1e-10, atol=0):
            Z = Zn
            break
        Z = 0.5 * (Z + Zn)
    Kt = K + 1j * w * 4.0 * F / (math.pi * w * np.maximum(Z, 1e-12))
    return transmissibility_of(Kt, m, w)


def zener_transmissibility(p: ParameterSet, w: np.ndarray, k1: float, tau: float) -> np.ndarray:
    """T of the rig with a Zener rubber: spring path ``n (k_g + k_x + k1 tau s / (1 + tau s)) + k_s``.

    Parameters
    ----------
    p : ParameterSet
        Operating point (its ``rubber.b`` is not used: the Zener arm replaces the fractional term).
    w : array
        Angular frequency (rad/s).
    k1, tau : float
        Relaxing arm stiffness (N/m) and relaxation time (s).
    """
    s = 1j * np.asarray(w, float)
    K = spring.static_stiffness(p) + p.rig.n_springs * k1 * tau * s / (1.0 + tau * s)
    return np.abs(linear.body_transfer(K, p.rig, s))


def liftoff_transmissibility(p: ParameterSet, w: np.ndarray, kappa: float, amplitude) -> np.ndarray:
    """Loose payload on the platform (unilateral contact) by its describing function.

    Below 1 g of platform acceleration ``A_p`` the payload moves with it; above, it separates each
    cycle and acts as a mass ``m0 c``, ``c = min(1, kappa g / A_p)``, ``A_p = w^2 T Y`` (the contact
    force's fundamental is at most ``kappa m0 g``); ``c`` by bisection on [0, 1].

    Parameters
    ----------
    p : ParameterSet
        Operating point.
    w : array
        Angular frequency (rad/s).
    kappa : float
        Contact-force fundamental over ``m0 g``.
    amplitude : array
        Bogie amplitude ``Y`` (m) at each ``w``.
    """
    w = np.asarray(w, float)
    K = linear.k_eff(p, w)
    Mp, m0, y = p.rig.platform_mass, p.rig.payload, np.asarray(amplitude, float)

    def gap(c):
        Tm = np.abs(K / (K - (Mp + c * m0) * w**2))
        return c - np.minimum(1.0, kappa * units.G / np.maximum(w**2 * Tm * y, 1e-12))

    lo, hi = np.zeros_like(w), np.ones_like(w)   # gap(0) <= 0 <= gap(1): bisection on [0, 1]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        neg = gap(mid) < 0
        lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
    c = 0.5 * (lo + hi)
    return np.abs(K / (K - (Mp + c * m0) * w**2))


def drive_path_factor(freq_hz, fn: float, zeta: float) -> np.ndarray:
    """``|H_d|``, ``H_d = (1 + 2 j zeta r) / (1 - r^2 + 2 j zeta r)``, ``r = f / f_d``: bogie over source sensor.

    Parameters
    ----------
    freq_hz : array
        Frequencies (Hz).
    fn, zeta : float
        Resonance (Hz) and damping ratio of the drive path between the exciter's sensor and the bogie.
    """
    r = np.asarray(freq_hz, float) / fn
    return np.abs((1 + 2j * zeta * r) / (1 - r**2 + 2j * zeta * r))


def connector_loss_factor(p: ParameterSet, freq_hz, zener: tuple[float, float] | None = None) -> np.ndarray:
    """Loss factor ``Im K_r / Re K_r`` of the connector's own stiffness at ``freq_hz``.

    ``K_r = k_x + b (j w)^a`` (Eq 12, 15; ``k_x`` of Eq 17 at the equilibrium height, 0 if
    slack), or ``k_x + k1 j w tau / (1 + j w tau)`` for a Zener rubber. A non-positive storage
    part counts as an infinite loss factor.

    Parameters
    ----------
    p : ParameterSet
        Geometry and rubber.
    freq_hz : array
        Frequencies (Hz).
    zener : (float, float), optional
        ``(k1, tau)`` of a Zener rubber instead of the fractional term.
    """
    w = 2 * math.pi * np.asarray(freq_hz, float)
    kx = spring.rubber_stiffness(p.geometry, p.rubber) if p.geometry.L2 > p.rubber.h0 else 0.0
    if zener is not None:
        k1, tau = zener
        K = kx + k1 * 1j * w * tau / (1 + 1j * w * tau)
    else:
        K = kx + p.rubber.b * (1j * w) ** p.rubber.alpha
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(K.real > 0, K.imag / K.real, np.inf)


def rubber_b_from_eta(p: ParameterSet, eta100: float) -> float:
    """The ``b`` that gives the connector the loss factor ``eta100`` at 100 Hz (Eq 15 solved for b).

    For ``0 < a <= 1`` the loss factor of ``k_x + b (j w)^a`` rises with frequency, so
    ``eta100 <= 1`` keeps it at most 1 over 1-100 Hz:
    ``b = eta k_x / (w^a (sin(a pi/2) - eta cos(a pi/2)))``, ``w = 2 pi 100 Hz``.

    Parameters
    ----------
    p : ParameterSet
        Geometry and rubber (``k_x`` of Eq 17, ``a``).
    eta100 : float
        Loss factor at 100 Hz, ``0 <= eta100 < tan(a pi/2)``.
    """
    kx = spring.rubber_stiffness(p.geometry, p.rubber)
    try:
        return spring.damping_for_loss_factor(kx, p.rubber.alpha, eta100, 2 * math.pi * 100.0)
    except ValueError as exc:
        raise ValueError(str(exc).replace("eta:", "eta100:", 1)) from None


def with_eta(pset: ParameterSet, ex: Mapping[str, float]) -> ParameterSet:
    """``pset`` with ``rubber.b`` from ``ex['rubber_eta100']`` (:func:`rubber_b_from_eta`).

    Parameters
    ----------
    pset : ParameterSet
        The set (its ``rubber.b`` is replaced).
    ex : mapping
        Extras with ``rubber_eta100``.
    """
    return pset.with_values({"rubber.b": rubber_b_from_eta(pset, ex["rubber_eta100"])}, source="calibrated",
                            note="from the fitted loss factor at 100 Hz (rubber_eta100)")


def time_integral_ss(p: ParameterSet, *, order: int = 5) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """State space ``(A, B, C, D)`` (``A (n, n)``, ``B (n,)``, ``C (n,)``, float) of Eq 21-22 read with their integrals over time.

    ``K_t(s) = (k + n b s^a) / s``, ``T = K_t / (K_t + m s^2)``; ``s^a = s^floor(a) s^r`` with
    ``s^r`` by Oustaloup's filter on :data:`pneustudy.linear.DEFAULT_BAND`
    (:func:`pneustudy.fractional.oustaloup`); one moving mass ``m = rig.moving_mass``.

    Parameters
    ----------
    p : ParameterSet
        Operating point (the paper's one-mass rig).
    order : int
        Oustaloup order.
    """
    import control

    from . import fractional

    if p.rig.has_mount:
        raise ValueError("p: the time-integral reading is the paper's one-mass rig; allowed: a set without a mount")
    k = spring.static_stiffness(p)
    a, nb, m = p.rubber.alpha, p.rig.n_springs * p.rubber.b, p.rig.moving_mass
    s = control.tf("s")
    ai = math.floor(a)
    Sa = s**ai if ai > 0 else control.tf([1.0], [1.0])
    if a - ai > 1e-12:
        Sa = Sa * fractional.oustaloup(a - ai, *linear.DEFAULT_BAND, order=order)
    Kt = k + nb * Sa
    G = control.ss(control.minreal(Kt / (Kt + m * s**3), verbose=False))
    return np.asarray(G.A), np.asarray(G.B)[:, 0], np.asarray(G.C)[0], float(np.asarray(G.D)[0, 0])


def time_integral_poles(p: ParameterSet) -> np.ndarray:
    """Poles (1/s, complex, the largest real part first) of :func:`time_integral_ss`'s rational model.

    Parameters
    ----------
    p : ParameterSet
        Operating point of the paper's one-mass rig (the paper's kind of rubber puts poles at ``Re > 0``).
    """
    lam = np.linalg.eigvals(time_integral_ss(p)[0])
    return lam[np.argsort(-lam.real)]



@_rows_doc
def predict_linear(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """The linear rig's steady-state ``|T|`` per row (:func:`pneustudy.linear.transmissibility`)."""
    return _per_point(pset, rows, lambda p, w, idx: linear.transmissibility(p, w / (2.0 * math.pi)))


@_rows_doc
def predict_nonlinear(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Eq 28 from the nonlinear simulator, each row driven as ``row_excitation`` says."""
    from . import simulate

    T = np.empty(len(rows))
    for i, r in enumerate(rows.itertuples(index=False)):
        p = row_excitation(pset.operating_point(mass_kg=float(r.mass_kg), pressure_bar=float(r.pressure_bar)),
                           float(r.freq_hz))
        T[i] = simulate.simulate(p, float(r.freq_hz), timeseries=False).summary["T_pct"] / 100.0
    return T


def nonlinear_predictor(friction_on: str, source: str, protocol_name: str = "paper") -> Predictor:
    """A predictor running the nonlinear simulator on each row.

    Parameters
    ----------
    friction_on : {'absolute', 'relative'}
        Eq 19 on the platform velocity or on the velocity relative to the bogie.
    source : {'amplitude', 'velocity'}
        The stated 5 mm, or the quoted peak velocities at 40/100 Hz (5 mm elsewhere).
    protocol_name : {'paper', 'steady'}
        How T is read (:mod:`pneustudy.protocol`).

    Returns
    -------
    callable
        A :attr:`~pneustudy.calibrate.ModelSpec.predict`; a row whose run hits an end stop is NaN.
    """
    protocol.check_protocol(protocol_name)
    opts = protocol.simulate_options(protocol_name)

    def predict(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
        from . import simulate
        from .rig import RigError

        T = np.empty(len(rows))
        for i, r in enumerate(rows.itertuples(index=False)):
            p = pset.operating_point(mass_kg=float(r.mass_kg), pressure_bar=float(r.pressure_bar))
            p = protocol.paper_source(p) if source == "amplitude" else row_excitation(p, float(r.freq_hz))
            try:
                T[i] = simulate.simulate(p, float(r.freq_hz), timeseries=False, friction_on=friction_on,
                                         **opts).summary["T_pct"] / 100.0
            except RigError:
                T[i] = math.nan
        return T
    return predict


def _linear_paper(method: str) -> Predictor:
    def predict(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
        return _per_point(pset, rows, lambda p, w, idx: protocol.transmissibility(
            p, w / (2 * math.pi), protocol="paper", method=method))
    predict.__name__ = f"linear_paper_{method}"
    predict.__doc__ = f"The linear rig under the paper protocol (1 s from rest, {method} transient)."
    return _rows_doc(predict)


#: The linear rig (with its mount if any) under the paper protocol: exact, and the rational form
#: the fits use (about 15 times faster, within 0.6 %).
predict_linear_paper = _linear_paper("exact")
predict_linear_paper_rational = _linear_paper("rational")


@_rows_doc
def predict_mass(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`coupled_mass_transmissibility` per row, extra ``mass_coupling``."""
    return _per_point(pset, rows, lambda p, w, idx: coupled_mass_transmissibility(
        p, w / (2.0 * math.pi), ex["mass_coupling"]))


@_rows_doc
def predict_parallel(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`parallel_path_transmissibility` per row, extra ``c_par``."""
    return _per_point(pset, rows, lambda p, w, idx: parallel_path_transmissibility(
        p, w / (2.0 * math.pi), ex["c_par"]))


def _floor(T: np.ndarray, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    return measurement_floor(T, rows["freq_hz"].to_numpy(float), ex["floor_t40"], ex["floor_beta"])


@_rows_doc
def predict_floor(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`predict_linear` seen through :func:`measurement_floor`, extras ``floor_t40``, ``floor_beta``."""
    return _floor(predict_linear(pset, ex, rows), ex, rows)


def _friction(pset: ParameterSet, mu: float, rows: pd.DataFrame, vmax: float | None) -> np.ndarray:
    """:func:`relative_friction_transmissibility` per row, source ``Y = min(5 mm, vmax / w)`` (5 mm
    at every row when ``vmax`` is None)."""
    def one(p, w, idx):
        Y = np.full_like(w, AMPLITUDE_PRINTED) if vmax is None else np.minimum(AMPLITUDE_PRINTED, vmax / w)
        return relative_friction_transmissibility(p, w / (2.0 * math.pi), mu, Y)
    return _per_point(pset, rows, one)


@_rows_doc
def predict_friction(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Relative friction (extra ``friction_rel``), source ``Y = min(5 mm, V_max / w)``, ``V_max`` :func:`source_vmax`."""
    return _friction(pset, ex["friction_rel"], rows, source_vmax())


@_rows_doc
def predict_friction_5mm(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Relative friction (extra ``friction_rel``), the printed 5 mm source at every row."""
    return _friction(pset, ex["friction_rel"], rows, None)


@_rows_doc
def predict_steady_friction(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Relative friction with the set's own ``rig.friction``, 5 mm source, steady state."""
    return _friction(pset, pset.rig.friction, rows, None)


@_rows_doc
def predict_zener(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`zener_transmissibility` per row, extras ``zener_k1``, ``zener_tau``."""
    return _per_point(pset, rows, lambda p, w, idx: zener_transmissibility(p, w, ex["zener_k1"], ex["zener_tau"]))


@_rows_doc
def predict_liftoff(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`liftoff_transmissibility` per row (extra ``liftoff_kappa``), source :func:`source_amplitude`."""
    Y = source_amplitude(rows["freq_hz"].to_numpy(float))
    return _per_point(pset, rows, lambda p, w, idx: liftoff_transmissibility(p, w, ex["liftoff_kappa"], Y[idx]))


@_rows_doc
def predict_drive_path(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """Measured T = (platform / bogie) x :func:`drive_path_factor`, extras ``drive_fn``, ``drive_zeta``."""
    f = rows["freq_hz"].to_numpy(float)
    return predict_linear(pset, ex, rows) * drive_path_factor(f, ex["drive_fn"], ex["drive_zeta"])


def _loss_factor_rig(rig: Predictor, name: str, doc: str) -> Predictor:
    """``rig`` with ``b`` set by the loss factor ``rubber_eta100`` (:func:`with_eta`); NaN where none gives it."""
    def predict(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
        try:
            p = with_eta(pset, ex)
        except ValueError:
            return np.full(len(rows), np.nan)
        return rig(p, ex, rows)
    predict.__name__ = predict.__qualname__ = name
    predict.__doc__ = doc
    return _rows_doc(predict)


#: The linear rig, steady state, and under the paper protocol (rational closed form, as fitted),
#: with ``b`` set by the loss factor at 100 Hz.
predict_lf = _loss_factor_rig(predict_linear, "predict_lf", "The linear rig, steady state, ``b`` set by the loss "
                              "factor ``rubber_eta100`` (:func:`with_eta`; NaN if impossible).")
predict_lf_paper = _loss_factor_rig(predict_linear_paper_rational, "predict_lf_paper", "As :func:`predict_lf` under "
                                    "the paper protocol (rational closed form, as fitted).")


@_rows_doc
def predict_floor_lf(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`predict_lf` (steady state) seen through :func:`measurement_floor`."""
    return _floor(predict_lf(pset, ex, rows), ex, rows)


@_rows_doc
def predict_floor_lf_paper(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`predict_lf_paper` (1 s from rest) seen through :func:`measurement_floor`."""
    return _floor(predict_lf_paper(pset, ex, rows), ex, rows)


@_rows_doc
def predict_time_integral_1s(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`time_integral_ss` over the paper's 1 s record from rest (:func:`pneustudy.protocol.transient_ratio_ss`)."""
    def one(p, w, idx):
        A, B, C, D = time_integral_ss(p)
        return protocol.transient_ratio_ss(A, B, C, D, w / (2 * math.pi))
    return _per_point(pset, rows, one)
