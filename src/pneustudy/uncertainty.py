"""Uncertainty of the transmissibility from the calibration of a parameter set.

A calibrated set (``data/params/NAME.toml`` written by :func:`pneustudy.calibrate.save`) keeps
its fit's record in ``[meta]``: the free parameters, the rows it was fitted to (frequency,
payload, pressure, target T) and the residuals. :func:`calibration` reads that record **at run
time** and rebuilds the fit's Jacobian covariance at the set's values, exactly as
:func:`pneustudy.calibrate.fit` defines it: residuals ``r_i = ln(T_model,i / T_target,i)`` of
the linear model (:func:`pneustudy.linear.transmissibility`), internal coordinates ``u``
(``log10`` of the parameters that span decades, :data:`pneustudy.calibrate.PHYSICAL_BOUNDS`),
``Sigma_u = s^2 (J^T J)^+`` with ``s^2 = RSS / (n - k)``. The residuals recomputed from the
set must match the stored ones (else the file's record is stale and an error says so), so a
re-adopted set brings its own covariance with it.

A set fitted with a model of the measurement on top of the rig records it in ``[meta]``, and
the residuals are rebuilt with it: ``protocol = "paper"`` (the rig's 1 s transient from rest,
:func:`pneustudy.protocol.transmissibility`, rational form, as fitted), ``extra_rubber_eta100``
(``rubber.b`` tied to the thickness and order by the loss factor at 100 Hz,
:func:`pneustudy.spring.damping_for_loss_factor`), ``extra_floor_t40`` / ``extra_floor_beta``
(the measurement floor, :func:`pneustudy.mechanisms.measurement_floor`); free extras are
coordinates of the covariance like the set's fields. The band (:func:`band`) is that of the
*rig's* steady-state ``T``: the extras of the measurement model do not enter it, so they are
marginalised out (their derivative is zero); the tie of ``rubber.b`` is kept.

:func:`band` propagates ``Sigma_u`` to ``ln T(f)`` by the delta method (first order):
``sigma_f^2 = g_f^T Sigma_u g_f`` with ``g_f = d ln T(f) / d u`` (central differences), and
returns ``T exp(-+ z sigma_f)``, ``z`` the normal quantile of the level. The band is the
uncertainty of the *model's prediction* given the fit (the parameters are strongly
correlated: individually their standard errors can be wider than their values while the
prediction at the fitted rows is pinned within a few per cent); it is linearised, and it says
nothing about model error beyond the scatter of the residuals (``s``). Where ``sigma_f``
exceeds about 0.5 the linearisation is no longer quantitative: the fit does not constrain
``T`` there (far from its rows) and the band only says so. (Sampling the Gaussian
approximation instead, truncated to physical values, was tried: it draws parameter sets that
miss the fitted rows by factors of 3 and gives bands wider than the data allow even at the
fitted rows, so it is not offered.)

Examples
--------
>>> from pneustudy import params, uncertainty
>>> cal = uncertainty.calibration("adopted")                                   # doctest: +SKIP
>>> p = params.load("adopted").operating_point(mass_kg=10, pressure_bar=1.2)    # doctest: +SKIP
>>> lo, T, hi = uncertainty.band(p, [3, 40, 100], 0.95, cal=cal)               # doctest: +SKIP
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ._validate import check_range
from .params import ParameterSet

__all__ = ["Calibration", "calibration", "band", "sigma_log_T", "rig_at", "STEP"]

#: Central-difference step in the internal coordinates (log10 units or plain SI / value scale).
STEP = 1e-5


@dataclass(frozen=True)
class Calibration:
    """The fit record of a set and its covariance, rebuilt at run time.

    Attributes
    ----------
    name : str
        Set name.
    free : tuple of str
        Free parameters of the fit.
    log : tuple of bool
        Whether each is fitted in ``log10``.
    u : numpy.ndarray
        The set's values in internal coordinates.
    cov : numpy.ndarray
        ``Sigma_u`` (internal coordinates).
    stderr : dict
        Standard errors in SI (delta method, as in the fit's ``[meta]``).
    rows : pandas.DataFrame
        ``freq_hz, mass_kg, pressure_bar, target_pct`` of the fit.
    s : float
        Residual scale ``sqrt(RSS / (n - k))`` of the log ratio.
    extras : dict
        The fit's extra parameters (``[meta] extra_*``: fixed and free), SI; empty for the
        plain rig.
    protocol : str
        ``'steady'`` or ``'paper'``: how the fit computed the rows.
    """

    name: str
    free: tuple[str, ...]
    log: tuple[bool, ...]
    u: np.ndarray
    cov: np.ndarray
    stderr: dict
    rows: object
    s: float
    extras: dict = field(default_factory=dict)
    protocol: str = "steady"

    @property
    def rig_keys(self) -> tuple[str, ...]:
        """The set fields the calibrated rig depends on through the fit: its free fields, and
        ``rubber.alpha`` and ``rubber.b`` when ``b`` is tied to a fixed loss factor."""
        keys = [k for k in self.free if k not in self.extras]
        if "rubber_eta100" in self.extras:
            keys += [k for k in ("rubber.alpha", "rubber.b") if k not in keys]
        return tuple(keys)

    def values(self, u: np.ndarray) -> dict[str, float]:
        """SI values of the free parameters at internal coordinates ``u``.

        Parameters
        ----------
        u : numpy.ndarray
            Internal coordinates, one per free parameter.
        """
        return {k: (10.0 ** ui if lg else float(ui)) for k, lg, ui in zip(self.free, self.log, u)}

    @property
    def corr(self) -> np.ndarray:
        """Correlation matrix of the free parameters."""
        sd = np.sqrt(np.clip(np.diag(self.cov), 0, None))
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.cov / np.outer(sd, sd)


def rig_at(p: ParameterSet, cal: Calibration, u: np.ndarray) -> ParameterSet:
    """``p`` with the calibration's set fields at internal coordinates ``u`` (extras left out),
    and ``rubber.b`` re-tied to the fixed loss factor if the fit tied it.

    Parameters
    ----------
    p : ParameterSet
        An operating point of the calibrated set.
    cal : Calibration
    u : numpy.ndarray
        Internal coordinates, one per free parameter.
    """
    from . import spring

    vals = {k: v for k, v in cal.values(u).items() if k not in cal.extras}
    q = p.with_values(vals, source="calibrated", note="uncertainty") if vals else p
    eta = cal.values(u).get("rubber_eta100", cal.extras.get("rubber_eta100"))
    if eta is not None:
        kx = spring.rubber_stiffness(q.geometry, q.rubber)
        q = q.with_values({"rubber.b": spring.damping_for_loss_factor(kx, q.rubber.alpha, float(eta),
                                                                       2 * math.pi * 100.0)},
                          source="calibrated", note="uncertainty: tied to the loss factor at 100 Hz")
    return q


def _fit_rows_T(q: ParameterSet, ex: dict, rows, protocol_name: str) -> np.ndarray:
    """The rows as the fit computed them: the rig (steady, or the paper's 1 s, rational form),
    then the measurement floor if the fit had one."""
    from . import calibrate, mechanisms, protocol

    if protocol_name == "paper":
        f = rows["freq_hz"].to_numpy(float)
        T = np.empty(len(rows))
        keys = list(zip(rows["mass_kg"].astype(float), rows["pressure_bar"].astype(float)))
        for key in dict.fromkeys(keys):
            idx = np.array([i for i, k in enumerate(keys) if k == key])
            qq = q.operating_point(mass_kg=key[0], pressure_bar=key[1])
            T[idx] = protocol.transmissibility(qq, f[idx], protocol="paper", method="rational")
    else:
        T = calibrate._predict_linear(q, {}, rows)
    if "floor_t40" in ex:
        T = mechanisms.measurement_floor(T, rows["freq_hz"].to_numpy(float), ex["floor_t40"], ex["floor_beta"])
    return T


def _steps(log: Sequence[bool], u: np.ndarray) -> np.ndarray:
    return np.array([STEP if lg else STEP * max(abs(ui), 1e-3) for lg, ui in zip(log, u)])


def calibration(pset: ParameterSet | str | Path) -> Calibration:
    """Rebuild the calibration covariance of a set from its ``[meta]`` fit record (module doc).

    Parameters
    ----------
    pset : ParameterSet, str or pathlib.Path
        A set name, a ``.toml`` path, or a loaded set (its ``name`` locates the file in
        ``data/params``).

    Raises
    ------
    ValueError
        The set has no fit record (``free``, ``freq_hz``, ``mass_kg``, ``pressure_bar``,
        ``target_pct``, ``log_residual`` in ``[meta]``), the fit is not identifiable
        (``n <= k``), or the stored residuals do not match the set's values (stale record).
    """
    import pandas as pd

    from . import calibrate, linear
    from . import params as _params

    if isinstance(pset, ParameterSet):
        p, where = pset, pset.name
    else:
        p, where = _params.load(pset), pset
    meta = calibrate.read_meta(where)
    need = ("free", "freq_hz", "mass_kg", "pressure_bar", "target_pct", "log_residual")
    missing = [k for k in need if k not in meta]
    if missing:
        raise ValueError(f"set {p.name!r}: no calibration record in [meta] (missing {missing[0]!r}); "
                         "uncertainty needs a set written by calibrate.save")
    free = tuple(s.strip() for s in str(meta["free"]).split(",") if s.strip())
    extras = {k[len("extra_"):]: float(v) for k, v in meta.items() if k.startswith("extra_")}
    known = {"rubber_eta100", "floor_t40", "floor_beta"}
    for k in list(free) + list(extras):
        if k not in calibrate.PHYSICAL_BOUNDS and not (k in extras and k in known):
            raise ValueError(f"set {p.name!r}: free parameter {k!r} is neither a set field nor a recorded "
                             f"extra of the measurement model ({', '.join(sorted(known))}); it cannot be propagated")
    proto = str(meta.get("protocol", "steady"))
    if proto not in ("steady", "paper"):
        raise ValueError(f"set {p.name!r}: [meta] protocol {proto!r} is not allowed; allowed: 'steady', 'paper'")
    value = {k: (extras[k] if k in extras else p.get(k)) for k in free}
    log = tuple(k not in extras and bool(calibrate.PHYSICAL_BOUNDS[k][2]) and value[k] > 0 for k in free)
    rows = pd.DataFrame({c: [float(v) for v in meta[c]] for c in ("freq_hz", "mass_kg", "pressure_bar", "target_pct")})
    y = rows["target_pct"].to_numpy() / 100.0
    n, k = len(rows), len(free)
    if n <= k:
        raise ValueError(f"set {p.name!r}: {n} rows for {k} free parameters; the covariance needs n > k")
    u0 = np.array([math.log10(value[key]) if lg else value[key] for key, lg in zip(free, log)])
    shell = Calibration(p.name, free, log, u0, np.zeros((k, k)), {}, rows, 0.0, extras, proto)

    def resid(u: np.ndarray) -> np.ndarray:
        ex = {**extras, **{kk: v for kk, v in shell.values(u).items() if kk in extras}}
        return np.log(_fit_rows_T(rig_at(p, shell, u), ex, rows, proto) / y)

    r0 = resid(u0)
    stored = np.array([float(v) for v in meta["log_residual"]])
    if stored.shape != r0.shape or np.max(np.abs(stored - r0)) > 1e-5:
        raise ValueError(f"set {p.name!r}: the stored residuals do not match the set's values "
                         f"(largest difference {np.max(np.abs(stored - r0)) if stored.shape == r0.shape else math.inf:.3g}); "
                         "the [meta] fit record is stale")
    h = _steps(log, u0)
    J = np.empty((n, k))
    for j in range(k):
        e = np.zeros(k)
        e[j] = h[j]
        J[:, j] = (resid(u0 + e) - resid(u0 - e)) / (2 * h[j])
    rss = float(np.sum(r0**2))
    s2 = rss / (n - k)
    cov = s2 * np.linalg.pinv(J.T @ J)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    stderr = {key: float(value[key] * math.log(10) * s) if lg else float(s) for key, lg, s in zip(free, log, sd)}
    del linear
    return Calibration(name=p.name, free=free, log=log, u=u0, cov=cov, stderr=stderr, rows=rows, s=math.sqrt(s2),
                       extras=extras, protocol=proto)


def sigma_log_T(p: ParameterSet, freq_hz, cal: Calibration | None = None) -> np.ndarray:
    """Standard deviation of ``ln T(f)`` propagated from the calibration (delta method).

    The free parameters of ``cal`` take their values from ``p`` (so ``p`` may be any
    operating point of the calibrated set).

    Parameters
    ----------
    p : ParameterSet
        Operating point of a calibrated set.
    freq_hz : array_like
        Frequencies (Hz), > 0.
    cal : Calibration, optional
        Default :func:`calibration` of ``p``'s set.
    """
    from . import linear

    cal = cal or calibration(p)
    f = np.atleast_1d(np.asarray(freq_hz, float))
    u0 = np.array([cal.u[j] if key in cal.extras else (math.log10(p.get(key)) if lg else p.get(key))
                   for j, (key, lg) in enumerate(zip(cal.free, cal.log))])
    h = _steps(cal.log, u0)
    G = np.zeros((len(f), len(u0)))
    for j, key in enumerate(cal.free):
        if key in cal.extras and key != "rubber_eta100":
            continue  # a parameter of the measurement model: the rig's T does not depend on it
        e = np.zeros(len(u0))
        e[j] = h[j]
        up = linear.transmissibility(rig_at(p, cal, u0 + e), f)
        dn = linear.transmissibility(rig_at(p, cal, u0 - e), f)
        G[:, j] = (np.log(up) - np.log(dn)) / (2 * h[j])
    var = np.einsum("fi,ij,fj->f", G, cal.cov, G)
    return np.sqrt(np.clip(var, 0, None))


def band(p: ParameterSet, freq_hz, level: float = 0.95, *, cal: Calibration | None = None,
         T: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(T_lo, T, T_hi)`` (ratios): the two-sided ``level`` band of ``T(f)`` (module doc).

    Parameters
    ----------
    p, freq_hz, cal
        As in :func:`sigma_log_T`.
    level : float
        Coverage, in (0, 1).
    T : numpy.ndarray, optional
        Centre values (e.g. from the nonlinear simulator); default the linear model. The
        relative band of the linear model is applied to them.
    """
    from scipy.stats import norm

    from . import linear

    check_range("level", level, 0, 1, lo_open=True, hi_open=True)
    sig = sigma_log_T(p, freq_hz, cal)
    Tc = linear.transmissibility(p, freq_hz) if T is None else np.asarray(T, float)
    z = float(norm.ppf(0.5 + level / 2.0))
    return Tc * np.exp(-z * sig), Tc, Tc * np.exp(z * sig)
