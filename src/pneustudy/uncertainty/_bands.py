"""Refits and bands: the bootstrap of a calibration, parameter intervals, the band of ``T`` of a set and of a family."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import check_range
from ..params import ParameterSet
from . import METHODS
from ._calibration import Calibration, calibration, extras_at, fit_rows_T, residual_fn, rig_at, sigma_log_T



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
    r_fit = residual_fn(cal, y)(cal.u)
    T_fit = y * np.exp(r_fit)
    N, k = len(y), len(cal.free)
    e = (r_fit - r_fit.mean()) * math.sqrt(N / (N - k))
    lo, hi = cal.u_bounds()
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    u0 = np.clip(cal.u, lo + 1e-9 * span, hi - 1e-9 * span)
    rng = np.random.default_rng(seed)
    one = residual_fn(cal, np.ones(N))   # ln T(u): shares one cache of the rig's rows over the refits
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
    return fit_rows_T(rig_at(p, cal, u), extras_at(cal, u), rows, cal.protocol)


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

    from .. import linear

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

    from .. import linear
    from .. import params as _params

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
