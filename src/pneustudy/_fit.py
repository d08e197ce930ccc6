"""The least-squares machinery of :mod:`pneustudy.calibrate`: free parameters, starts, uncertainty; private.

:func:`pneustudy.calibrate.fit` is the public face; this module holds its steps: the free
parameters in their fitting coordinates (:func:`parse_free`), the start points
(:func:`start_points`), the best of several trust-region runs (:func:`best_of_starts`), the
Jacobian covariance (:func:`jacobian_uncertainty`), the information criteria
(:func:`information_criteria`) and the bootstrap over rows (:func:`bootstrap_samples`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import params as _params
from .params import ParameterSet

#: Physical bounds (SI) and scaling (``True``: fit ``log10``) of the parameters a fit may free.
PHYSICAL_BOUNDS: dict[str, tuple[float, float, bool]] = {
    "rubber.alpha": (0.05, 1.95, False),
    "rubber.b": (1e-2, 1e5, True),
    "rubber.thickness": (0.05e-3, 20e-3, True),
    "rubber.E": (0.1e6, 100e6, True),
    "rubber.h0": (0.0, 0.056, False),
    "rig.platform_mass": (0.0, 500.0, False),
    "rig.friction": (0.0, 1.0, False),
    "rig.support_stiffness": (1.0, 1e7, True),
    "rig.mount_stiffness": (1e2, 1e8, True),
    "rig.mount_damping_ratio": (0.0, 1.0, False),
    "gas.polytropic_index": (1.0, 1.67, False),
    "geometry.eps2": (0.2, 0.9, False),
    "geometry.lm": (0.0, 0.023, False),
}


@dataclass(frozen=True)
class Free:
    """One free parameter of a fit in its fitting coordinate ``u`` (``log10 x`` or ``x``).

    Parameters
    ----------
    key : str
        Dotted set key or the name of a model extra.
    is_extra : bool
        A model extra (not a field of the set).
    lo, hi : float
        Fitting bounds (SI).
    log : bool
        Fitted as ``log10``.
    unit : str
        SI unit.
    """

    key: str
    is_extra: bool
    lo: float
    hi: float
    log: bool
    unit: str

    def to_u(self, x: float) -> float:
        """The fitting coordinate of the value ``x``.

        Parameters
        ----------
        x : float
            Value (SI).
        """
        return math.log10(x) if self.log else x

    def to_x(self, u: float) -> float:
        """The value (SI) of the fitting coordinate ``u``.

        Parameters
        ----------
        u : float
            Fitting coordinate.
        """
        return 10.0**u if self.log else u


def _bound(key: str, pair: Any, lo: float, hi: float, unit: str) -> tuple[float, float]:
    try:
        blo, bhi = (float(v) for v in pair)
    except (TypeError, ValueError):
        raise ValueError(f"bounds: {key!r} must be a pair (lo, hi), got {pair!r}") from None
    if not (math.isfinite(blo) and math.isfinite(bhi)) or blo >= bhi:
        raise ValueError(f"bounds: {key!r} = ({blo:g}, {bhi:g}) is inverted or empty; need lo < hi")
    if blo < lo or bhi > hi:
        raise ValueError(f"bounds: {key!r} = ({blo:g}, {bhi:g}) leaves the physical range [{lo:g}, {hi:g}] {unit}")
    return blo, bhi


def parse_free(spec: Any, free: Sequence[str], bounds: Mapping[str, tuple[float, float]] | None) -> list[Free]:
    """Validated free parameters of a fit with their bounds (what :func:`pneustudy.calibrate.fit` refines).

    Parameters
    ----------
    spec : pneustudy.calibrate.ModelSpec
        The model (its extras may be free too).
    free : sequence of str
        Dotted parameter keys (or the model's extras) to fit.
    bounds : mapping, optional
        ``{key: (lo, hi)}`` narrowing the physical bounds (``PHYSICAL_BOUNDS``, or the extra's own).

    Returns
    -------
    list of Free
        One entry per free parameter, in order.
    """
    free = [free] if isinstance(free, str) else list(free)
    if not free:
        raise ValueError("free: give at least one parameter to fit")
    if len(set(free)) != len(free):
        raise ValueError(f"free: duplicate parameter in {free}")
    bounds = dict(bounds or {})
    for k in bounds:
        if k not in free:
            raise ValueError(f"bounds: {k!r} is not a free parameter; free: {', '.join(free)}")
    out = []
    for key in free:
        if key in spec.extras:
            e = spec.extras[key]
            lo, hi, log, unit, is_extra = e.lo, e.hi, e.log, e.unit, True
        elif key in PHYSICAL_BOUNDS:
            lo, hi, log = PHYSICAL_BOUNDS[key]
            section, name = key.split(".")
            unit, is_extra = _params.SPECS[section][name].unit, False
        else:
            allowed = sorted(PHYSICAL_BOUNDS) + sorted(spec.extras)
            raise ValueError(f"free: {key!r} is not a parameter that can be fitted with model "
                             f"{spec.name!r}; allowed: {', '.join(allowed)}")
        if key in bounds:
            lo, hi = _bound(key, bounds[key], lo, hi, unit)
        out.append(Free(key, is_extra, lo, hi, log and lo > 0, unit))
    return out


def assemble(base: ParameterSet, frees: Sequence[Free], x: Sequence[float], fixed_extras: Mapping[str, float],
             note: str) -> tuple[ParameterSet, dict[str, float]]:
    """The set and the extras at the values ``x`` of the free parameters.

    Parameters
    ----------
    base : ParameterSet
        The set whose other values are kept.
    frees : sequence of Free
        The free parameters.
    x : sequence of float
        Their values (SI).
    fixed_extras : mapping
        The model's extras that are not free.
    note : str
        Provenance note of the fitted fields (provenance ``calibrated``).
    """
    extras = dict(fixed_extras)
    pvals = {}
    for fr, xi in zip(frees, x):
        if fr.is_extra:
            extras[fr.key] = float(xi)
        else:
            pvals[fr.key] = float(xi)
    pset = base.with_values(pvals, source="calibrated", note=note) if pvals else base
    return pset, extras


def information_criteria(n: int, k: int, rss: float) -> tuple[float, float, float]:
    """``(AIC, AICc, BIC)`` of a log-ratio fit: ``n`` rows, ``k`` free parameters (AICc NaN if ``n <= k + 1``).

    Parameters
    ----------
    n, k : int
        Rows and free parameters.
    rss : float
        Residual sum of squares.
    """
    rss = max(rss, 1e-300)
    base = n * math.log(rss / n)
    aic = base + 2 * k
    aicc = aic + 2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.nan
    return aic, aicc, base + k * math.log(n)


def start_points(frees: Sequence[Free], base: ParameterSet, fixed: Mapping[str, float], starts: int,
                 seed: int) -> list[np.ndarray]:
    """Start 0 at the base set's values (clipped into the box), then ``starts - 1`` seeded uniform draws.

    Parameters
    ----------
    frees : sequence of Free
        The free parameters.
    base : ParameterSet
        Values of the free set fields at start 0.
    fixed : mapping
        Values of the free extras at start 0.
    starts, seed : int
        Number of starts and the seed of the draws (``numpy.random.default_rng``).
    """
    ulo = np.array([f.to_u(f.lo) for f in frees])
    uhi = np.array([f.to_u(f.hi) for f in frees])
    rng = np.random.default_rng(seed)
    start0 = [f.to_u(min(max(fixed[f.key] if f.is_extra else base.get(f.key), f.lo), f.hi)) for f in frees]
    return [np.clip(np.array(start0), ulo, uhi)] + [ulo + (uhi - ulo) * rng.uniform(size=len(frees))
                                                    for _ in range(starts - 1)]


def best_of_starts(residual: Callable, u0s: Sequence[np.ndarray], ulo: np.ndarray, uhi: np.ndarray,
                   max_nfev: int) -> list[tuple[float, int, Any]]:
    """Trust-region least squares from each start; ``(cost, start, result)`` sorted best first.

    Parameters
    ----------
    residual : callable
        ``u -> residual vector``.
    u0s : sequence of numpy.ndarray
        Starts (fitting coordinates), each kept strictly inside the box.
    ulo, uhi : numpy.ndarray
        The box.
    max_nfev : int
        Evaluations per start.

    Raises
    ------
    RuntimeError
        Every start failed.
    """
    from scipy.optimize import least_squares  # about 0.3 s of start-up, only when fitting

    results = []
    for i, u0 in enumerate(u0s):
        u0 = np.clip(u0, ulo + 1e-9 * (uhi - ulo), uhi - 1e-9 * (uhi - ulo))  # trf needs an interior point
        try:
            r = least_squares(residual, u0, bounds=(ulo, uhi), method="trf", max_nfev=max_nfev, x_scale="jac")
            results.append((float(r.cost), i, r))
        except (ValueError, RuntimeError, ArithmeticError):
            continue
    if not results:
        raise RuntimeError("fit: every start failed")
    results.sort(key=lambda t: (t[0], t[1]))
    return results


def jacobian_uncertainty(frees: Sequence[Free], x: np.ndarray, jac: np.ndarray, rss: float, n: int
                         ) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """Covariance ``s^2 (J^T J)^+`` (fitting coordinates), its correlation and the SI standard errors.

    Parameters
    ----------
    frees : sequence of Free
        The free parameters.
    x : numpy.ndarray
        Their fitted values (SI): a ``log10`` parameter gets ``sigma_x = x ln(10) sigma_u``.
    jac : numpy.ndarray
        Jacobian of the residuals at the optimum.
    rss : float
        Residual sum of squares; ``s^2 = rss / (n - k)`` (NaN if ``n <= k``).
    n : int
        Rows.
    """
    J = np.asarray(jac, float)
    k = len(frees)
    s2 = rss / (n - k) if n > k else math.nan
    cov_u = s2 * np.linalg.pinv(J.T @ J)
    sd_u = np.sqrt(np.clip(np.diag(cov_u), 0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov_u / np.outer(sd_u, sd_u)
    stderr = {f.key: float(xi * math.log(10) * s) if f.log else float(s) for f, xi, s in zip(frees, x, sd_u)}
    return cov_u, corr, stderr


def bootstrap_samples(residual: Callable, u: np.ndarray, ulo: np.ndarray, uhi: np.ndarray, frees: Sequence[Free],
                      n: int, draws: int, seed: int, max_nfev: int) -> list[dict[str, float]]:
    """Refits from the optimum ``u`` on ``draws`` resamples of the ``n`` rows (``default_rng(seed + 1)``).

    Parameters
    ----------
    residual : callable
        ``(u, idx) -> residual vector`` on the rows ``idx``.
    u : numpy.ndarray
        The optimum (fitting coordinates).
    ulo, uhi : numpy.ndarray
        The box.
    frees : sequence of Free
        The free parameters.
    n, draws, seed, max_nfev : int
        Rows, resamples, the fit's seed, evaluations per refit.

    Returns
    -------
    list of dict
        One ``{key: value (SI)}`` per refit that ran.
    """
    from scipy.optimize import least_squares

    rng = np.random.default_rng(seed + 1)
    span = uhi - ulo
    samples = []
    for _ in range(draws):
        idx = rng.integers(0, n, size=n)
        try:
            rb = least_squares(lambda uu: residual(uu, idx), np.clip(u, ulo + 1e-9 * span, uhi - 1e-9 * span),
                               bounds=(ulo, uhi), method="trf", max_nfev=max_nfev, x_scale="jac")
        except (ValueError, RuntimeError, ArithmeticError):
            continue
        samples.append({f.key: f.to_x(v) for f, v in zip(frees, rb.x)})
    return samples
