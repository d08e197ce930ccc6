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
set fitted anew brings its own covariance with it.

A set fitted with a model of the measurement on top of the rig records it in ``[meta]``, and
the residuals are rebuilt with it: ``protocol = "paper"`` (the rig's 1 s transient from rest,
:func:`pneustudy.protocol.transmissibility`, rational form, as fitted), ``extra_rubber_eta100``
(``rubber.b`` tied to the thickness and order by the loss factor at 100 Hz,
:func:`pneustudy.spring.damping_for_loss_factor`), ``extra_floor_t40`` / ``extra_floor_beta``
(the measurement floor, :func:`pneustudy.mechanisms.measurement_floor`); free extras are
coordinates of the covariance like the set's fields. The band (:func:`band`) is that of the
*rig's* steady-state ``T``: the extras of the measurement model do not enter it, so they are
marginalised out (their derivative is zero); the tie of ``rubber.b`` is kept.

Bands
-----
:func:`band` has two methods. ``method='delta'`` propagates ``Sigma_u`` to ``ln T(f)`` by the
delta method (first order, below). ``method='bootstrap'`` refits the calibration to
residual-bootstrap copies of its rows (:func:`bootstrap`: ``y*_i = T_fit,i exp(e*_i)``, ``e*``
drawn with replacement from the centred residuals scaled by ``sqrt(n / (n - k))``; the fit's
bounds, :attr:`Calibration.bounds`, hold in every refit) and takes the percentiles of ``T``
over the refits. The delta method needs an interior optimum: where a free parameter sits at a
bound of the fit (:attr:`Calibration.at_bound`) its standard error describes a Gaussian
that half lies outside the bounds, so ``method='auto'`` (default) uses the bootstrap then, and
:func:`intervals` gives each parameter's bootstrap percentile interval beside the standard
error.

A band compared with a *measurement* must include the measurement model the set was fitted
with: ``measurement=True`` gives the band of the measured ``T``: the rig under the fit's
protocol (the paper's 1 s record when ``protocol = "paper"``), seen through the fitted floor,
each refit with its own floor values, and (``noise=True``, default with ``measurement``) the
scatter of one new measurement about it, one bootstrap residual per refit: a prediction band.
Across a family of sets (:func:`family_band`) the band is the envelope of the members' bands
(lowest lower edge, highest upper edge), each member with its own calibration; a member
without a fit record contributes its curve.

Delta method
------------
:func:`band` with ``method='delta'`` propagates ``Sigma_u`` to ``ln T(f)`` by the delta method (first order):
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

__all__ = ["Calibration", "Bootstrap", "calibration", "bootstrap", "intervals", "band", "family_band",
           "sigma_log_T", "rig_at", "measured_at", "STEP", "EXTRA_BOUNDS", "METHODS"]

#: Central-difference step in the internal coordinates (log10 units or plain SI / value scale).
STEP = 1e-5
#: Bounds (SI) of the measurement model's extras in the bootstrap refits, unless the caller
#: gives the fit's own: loss factor, floor at 40 Hz (ratio), floor exponent.
EXTRA_BOUNDS = {"rubber_eta100": (0.0, 1.0), "floor_t40": (0.0, 1.0), "floor_beta": (0.0, 3.0)}
#: Methods of :func:`band`.
METHODS = ("auto", "delta", "bootstrap")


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
    bounds : dict
        ``{free: (lo, hi)}`` (SI) the fit was bounded by: the caller's (the candidate's), else
        :data:`pneustudy.calibrate.PHYSICAL_BOUNDS` and :data:`EXTRA_BOUNDS`.
    pset : ParameterSet or None
        The calibrated set.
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
    bounds: dict = field(default_factory=dict)
    pset: ParameterSet | None = field(default=None, repr=False, compare=False)

    def u_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """:attr:`bounds` in internal coordinates (``log10`` where fitted in logs)."""
        lo, hi = [], []
        for k, lg in zip(self.free, self.log):
            a, b = self.bounds.get(k, (-math.inf, math.inf))
            if lg:
                a, b = (math.log10(a) if a > 0 else -math.inf), (math.log10(b) if b > 0 else -math.inf)
            lo.append(a)
            hi.append(b)
        return np.array(lo), np.array(hi)

    @property
    def at_bound(self) -> tuple[str, ...]:
        """Free parameters at a bound of the fit (within 1e-6 of the span, or 1e-9 relative)."""
        lo, hi = self.u_bounds()
        out = []
        for k, ui, a, b in zip(self.free, self.u, lo, hi):
            span = b - a if math.isfinite(b - a) else max(abs(ui), 1.0)
            tol = max(1e-6 * span, 1e-9 * max(abs(ui), 1.0))
            if (math.isfinite(a) and ui - a <= tol) or (math.isfinite(b) and b - ui <= tol):
                out.append(k)
        return tuple(out)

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
        T = calibrate.predict_linear(q, {}, rows)
    if "floor_t40" in ex:
        T = mechanisms.measurement_floor(T, rows["freq_hz"].to_numpy(float), ex["floor_t40"], ex["floor_beta"])
    return T


def _steps(log: Sequence[bool], u: np.ndarray) -> np.ndarray:
    return np.array([STEP if lg else STEP * max(abs(ui), 1e-3) for lg, ui in zip(log, u)])


def calibration(pset: ParameterSet | str | Path, bounds: dict | None = None) -> Calibration:
    """Rebuild the calibration covariance of a set from its ``[meta]`` fit record (module doc).

    Parameters
    ----------
    pset : ParameterSet, str or pathlib.Path
        A set name, a ``.toml`` path, or a loaded set (its ``name`` locates the file in
        ``data/params``).
    bounds : dict, optional
        ``{free: (lo, hi)}`` (SI): the bounds the fit had (a candidate's, narrower than the
        physical ones); the others come from the record's ``bound_<key> = [lo, hi]`` if it has
        them, else :data:`pneustudy.calibrate.PHYSICAL_BOUNDS` and :data:`EXTRA_BOUNDS`. They decide :attr:`Calibration.at_bound` and bound the
        bootstrap refits.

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
    bd = {}
    for key in free:
        b = (bounds or {}).get(key)
        rec = meta.get(f"bound_{key.replace('.', '_')}")   # a fit record may carry its bounds
        if b is None and isinstance(rec, (list, tuple)) and len(rec) == 2:
            b = (float(rec[0]), float(rec[1]))
        if b is None:
            b = EXTRA_BOUNDS.get(key) if key in extras else calibrate.PHYSICAL_BOUNDS[key][:2]
        if b is None:
            b = (-math.inf, math.inf)
        bd[key] = (float(b[0]), float(b[1]))
    shell = Calibration(p.name, free, log, u0, np.zeros((k, k)), {}, rows, 0.0, extras, proto, bd, p)
    resid = _residual_fn(shell, y)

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
                       extras=extras, protocol=proto, bounds=bd, pset=p)


def _extras_at(cal: Calibration, u: np.ndarray) -> dict:
    return {**cal.extras, **{k: v for k, v in cal.values(u).items() if k in cal.extras}}


def _residual_fn(cal: Calibration, y: np.ndarray):
    """``u -> ln(T_fit_rows(u) / y)``; the rig's part is cached by the rig's coordinates (the
    extras of the measurement floor do not change the rig)."""
    from . import mechanisms

    rig_idx = [j for j, k in enumerate(cal.free) if k not in cal.extras or k == "rubber_eta100"]
    cache: dict = {}
    f = cal.rows["freq_hz"].to_numpy(float)

    def resid(u: np.ndarray) -> np.ndarray:
        key = tuple(float(u[j]) for j in rig_idx)
        T = cache.get(key)
        if T is None:
            T = _fit_rows_T(rig_at(cal.pset, cal, u), {}, cal.rows, cal.protocol)
            if len(cache) < 4096:
                cache[key] = T
        ex = _extras_at(cal, u)
        if "floor_t40" in ex:
            T = mechanisms.measurement_floor(T, f, ex["floor_t40"], ex["floor_beta"])
        return np.log(T / y)

    return resid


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


@dataclass(frozen=True)
class Bootstrap:
    """Residual-bootstrap refits of a calibration (:func:`bootstrap`).

    Attributes
    ----------
    U : numpy.ndarray
        Refitted internal coordinates, ``(B, k)``.
    noise : numpy.ndarray
        One residual (``ln``, centred and rescaled) drawn for each refit, ``(B,)``: the scatter
        of a new measurement, for prediction bands.
    T_rows : numpy.ndarray
        The refits' measured ``T`` (ratio) at the fit's rows, ``(B, n)``.
    seed : int
        Seed of the resampling.
    """

    U: np.ndarray
    noise: np.ndarray
    T_rows: np.ndarray
    seed: int = 0

    def values(self, cal: Calibration):
        """The refits in SI, one column per free parameter (a :class:`pandas.DataFrame`).

        Parameters
        ----------
        cal : Calibration
            The calibration that was resampled.
        """
        import pandas as pd

        return pd.DataFrame([cal.values(u) for u in self.U], columns=list(cal.free))


def bootstrap(cal: Calibration, n: int = 100, seed: int = 0, *, max_nfev: int = 200) -> Bootstrap:
    """Refit the calibration to ``n`` residual-bootstrap copies of its rows (module doc, Bands).

    Each copy is ``y*_i = T_fit,i exp(e*_i)``, ``e*`` drawn with replacement from the fit's
    centred log residuals scaled by ``sqrt(n_rows / (n_rows - k))``; the refit is the fit's least
    squares on the log ratio, inside :attr:`Calibration.bounds`, started at the set's values.

    Parameters
    ----------
    cal : Calibration
        From :func:`calibration`.
    n : int
        Number of refits (>= 10).
    seed : int
        Seed of the resampling.
    max_nfev : int
        Evaluations per refit.

    Returns
    -------
    Bootstrap
    """
    from scipy.optimize import least_squares

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 10:
        raise ValueError(f"n: {n!r} is out of range; allowed integers >= 10 (bootstrap refits)")
    if cal.pset is None:
        raise ValueError("cal: a calibration without its set (build it with uncertainty.calibration)")
    y = cal.rows["target_pct"].to_numpy(float) / 100.0
    r_fit = _residual_fn(cal, y)(cal.u)
    T_fit = y * np.exp(r_fit)
    N, k = len(y), len(cal.free)
    e = (r_fit - r_fit.mean()) * math.sqrt(N / (N - k))
    lo, hi = cal.u_bounds()
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    u0 = np.clip(cal.u, lo + 1e-9 * span, hi - 1e-9 * span)
    rng = np.random.default_rng(seed)
    one = _residual_fn(cal, np.ones(N))   # ln T(u): shares one cache of the rig's rows over the refits
    U, noise, Trows = [], [], []
    for _ in range(int(n)):
        ystar = T_fit * np.exp(e[rng.integers(0, N, size=N)])
        lny = np.log(ystar)
        try:
            res = least_squares(lambda uu: one(uu) - lny, u0, bounds=(lo, hi), method="trf", x_scale="jac",
                                max_nfev=max_nfev)
        except (ValueError, RuntimeError, ArithmeticError):
            continue
        U.append(res.x)
        noise.append(float(e[rng.integers(0, N)]))
        Trows.append(np.exp(one(res.x)))
    if len(U) < 10:
        raise RuntimeError(f"bootstrap: only {len(U)} of {n} refits succeeded")
    return Bootstrap(np.array(U), np.array(noise), np.array(Trows), int(seed))


def intervals(cal: Calibration, boot: Bootstrap | None = None, level: float = 0.95):
    """Each free parameter: value, delta-method standard error, bootstrap percentile interval.

    Parameters
    ----------
    cal : Calibration
    boot : Bootstrap, optional
        Default :func:`bootstrap` of ``cal``.
    level : float
        Coverage of the interval, in (0, 1).

    Returns
    -------
    pandas.DataFrame
        Index the free parameters; ``value, stderr, lo, hi, at_bound`` (SI).
    """
    import pandas as pd

    check_range("level", level, 0, 1, lo_open=True, hi_open=True)
    boot = boot or bootstrap(cal)
    V = boot.values(cal)
    q = (0.5 - level / 2, 0.5 + level / 2)
    vals = cal.values(cal.u)
    return pd.DataFrame({"value": [vals[k] for k in cal.free], "stderr": [cal.stderr[k] for k in cal.free],
                         "lo": [float(V[k].quantile(q[0])) for k in cal.free],
                         "hi": [float(V[k].quantile(q[1])) for k in cal.free],
                         "at_bound": [k in cal.at_bound for k in cal.free]}, index=list(cal.free))


def measured_at(p: ParameterSet, cal: Calibration, u: np.ndarray, freq_hz) -> np.ndarray:
    """``T`` (ratio) as the set's fit saw a measurement at ``p``'s operating point: the rig
    with the fit's coordinates ``u`` under the fit's protocol, then its measurement floor.

    Parameters
    ----------
    p : ParameterSet
        Operating point of the calibrated set.
    cal : Calibration
    u : numpy.ndarray
        Internal coordinates.
    freq_hz : array_like
        Frequencies (Hz).
    """
    import pandas as pd

    f = np.atleast_1d(np.asarray(freq_hz, float))
    rows = pd.DataFrame({"freq_hz": f, "mass_kg": p.rig.payload, "pressure_bar": p.gas.pressure_abs / 1e5})
    return _fit_rows_T(rig_at(p, cal, u), _extras_at(cal, u), rows, cal.protocol)


def _u_at(p: ParameterSet, cal: Calibration) -> np.ndarray:
    return np.array([cal.u[j] if key in cal.extras else (math.log10(p.get(key)) if lg else p.get(key))
                     for j, (key, lg) in enumerate(zip(cal.free, cal.log))])


def band(p: ParameterSet, freq_hz, level: float = 0.95, *, cal: Calibration | None = None,
         T: np.ndarray | None = None, method: str = "auto", boot: Bootstrap | None = None,
         measurement: bool = False, noise: bool | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(T_lo, T, T_hi)`` (ratios): the two-sided ``level`` band of ``T(f)`` (module doc).

    Parameters
    ----------
    p, freq_hz, cal
        As in :func:`sigma_log_T`.
    level : float
        Coverage, in (0, 1).
    T : numpy.ndarray, optional
        Centre values (e.g. from the nonlinear simulator); default the linear model (with
        ``measurement``: the measurement model at the set's values). The relative band is
        applied to them.
    method : {'auto', 'delta', 'bootstrap'}
        ``auto``: the bootstrap when a free parameter sits at a bound or ``measurement`` is
        set, else the delta method.
    boot : Bootstrap, optional
        Refits for the bootstrap (default :func:`bootstrap` of ``cal``, 100 refits).
    measurement : bool
        Band of the *measured* ``T``: the fit's protocol and measurement floor on top of the
        rig (bootstrap only).
    noise : bool, optional
        Add one bootstrap residual per refit (a prediction band for one new measurement);
        default ``measurement``.
    """
    from scipy.stats import norm

    from . import linear

    check_range("level", level, 0, 1, lo_open=True, hi_open=True)
    if method not in METHODS:
        raise ValueError(f"method: {method!r} is not allowed; allowed {', '.join(METHODS)}")
    cal = cal or calibration(p)
    noise = measurement if noise is None else bool(noise)
    if method == "auto":
        method = "bootstrap" if (cal.at_bound or measurement or noise) else "delta"
    if method == "delta":
        if measurement or noise:
            raise ValueError("method: the band of a measurement (measurement model, noise) needs "
                             "method 'bootstrap' or 'auto'")
        sig = sigma_log_T(p, freq_hz, cal)
        Tc = linear.transmissibility(p, freq_hz) if T is None else np.asarray(T, float)
        z = float(norm.ppf(0.5 + level / 2.0))
        return Tc * np.exp(-z * sig), Tc, Tc * np.exp(z * sig)
    boot = boot or bootstrap(cal)
    f = np.atleast_1d(np.asarray(freq_hz, float))
    u_p = _u_at(p, cal)
    rig_j = [j for j, k in enumerate(cal.free) if k not in cal.extras or k == "rubber_eta100"]

    def model(u: np.ndarray) -> np.ndarray:
        return measured_at(p, cal, u, f) if measurement else linear.transmissibility(rig_at(p, cal, u), f)

    T0 = model(u_p)
    samples = []
    for b, ub in enumerate(boot.U):
        u = u_p.copy()
        # the refit moves the set's fitted values by ub - cal.u (so p may be any operating point)
        u[rig_j] = u_p[rig_j] + (ub[rig_j] - cal.u[rig_j])
        ex_j = [j for j in range(len(u)) if j not in rig_j]
        u[ex_j] = ub[ex_j]
        Tb = model(u)
        if noise:
            Tb = Tb * math.exp(boot.noise[b])
        samples.append(Tb / T0)
    R = np.array(samples)
    qlo, qhi = np.quantile(R, [0.5 - level / 2, 0.5 + level / 2], axis=0)
    Tc = T0 if T is None else np.asarray(T, float)
    return Tc * np.minimum(qlo, 1.0), Tc, Tc * np.maximum(qhi, 1.0)


def family_band(members, freq_hz, mass_kg: float, pressure_bar: float, level: float = 0.95, *,
                measurement: bool = False, noise: bool | None = None, n_boot: int = 100, seed: int = 0,
                method: str = "auto", cals: dict | None = None):
    """The band across a family: the envelope of the members' bands (module doc, Bands).

    Parameters
    ----------
    members : sequence of (str, ParameterSet or str)
        The members, named (e.g. :func:`pneustudy.sensitivity.family_members`).
    freq_hz : array_like
        Frequencies (Hz).
    mass_kg, pressure_bar : float
        Operating point (kg, bar absolute).
    level : float
        Coverage of each member's band.
    measurement, noise, method
        As in :func:`band`.
    n_boot : int
        Bootstrap refits per member.
    seed : int
        Seed of the bootstrap.
    cals : dict, optional
        ``{member: Calibration}`` (e.g. built with the members' fit bounds); default
        :func:`calibration` of each member.

    Returns
    -------
    pandas.DataFrame
        ``member, freq_hz, T_pct, T_lo_pct, T_hi_pct, banded`` for every member, then rows of
        member ``'envelope'`` (lowest lower edge, highest upper edge; ``T_pct`` NaN).
    """
    import pandas as pd

    from . import linear
    from . import params as _params

    f = np.atleast_1d(np.asarray(freq_hz, float))
    rows = []
    for name, pset in members:
        pset = _params.load(pset) if isinstance(pset, str) else pset
        q = pset.operating_point(mass_kg=mass_kg, pressure_bar=pressure_bar)
        try:
            cal = (cals or {}).get(name) or calibration(pset)
        except ValueError:
            T = linear.transmissibility(q, f)
            lo, hi, banded = T, T, False
        else:
            boot = bootstrap(cal, n_boot, seed) if method != "delta" else None
            lo, T, hi = band(q, f, level, cal=cal, boot=boot, measurement=measurement, noise=noise, method=method)
            banded = True
        rows.append(pd.DataFrame({"member": name, "freq_hz": f, "T_pct": 100 * T, "T_lo_pct": 100 * lo,
                                  "T_hi_pct": 100 * hi, "banded": banded}))
    df = pd.concat(rows, ignore_index=True)
    env = df.groupby("freq_hz", sort=False).agg(T_lo_pct=("T_lo_pct", "min"), T_hi_pct=("T_hi_pct", "max"))
    env = env.reset_index().assign(member="envelope", T_pct=np.nan, banded=True)
    return pd.concat([df, env[df.columns]], ignore_index=True)
