"""A set's calibration, rebuilt from its file's record: the covariance of the fit's coordinates, the rig at a point of them, the residuals and the delta-method spread of ``ln T``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ..params import ParameterSet
from . import EXTRA_BOUNDS, STEP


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
        ``pneustudy.calibrate.PHYSICAL_BOUNDS`` and :data:`EXTRA_BOUNDS`.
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
    from .. import spring

    vals = {k: v for k, v in cal.values(u).items() if k not in cal.extras}
    q = p.with_values(vals, source="calibrated", note="uncertainty") if vals else p
    eta = cal.values(u).get("rubber_eta100", cal.extras.get("rubber_eta100"))
    if eta is not None:
        kx = spring.rubber_stiffness(q.geometry, q.rubber)
        q = q.with_values({"rubber.b": spring.damping_for_loss_factor(kx, q.rubber.alpha, float(eta),
                                                                       2 * math.pi * 100.0)},
                          source="calibrated", note="uncertainty: tied to the loss factor at 100 Hz")
    return q


def fit_rows_T(q: ParameterSet, ex: dict, rows, protocol_name: str) -> np.ndarray:
    """The rows as the fit computed them: the rig (steady, or the paper's 1 s, rational form),
    then the measurement floor if the fit had one."""
    from .. import calibrate, mechanisms, protocol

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


def steps(log: Sequence[bool], u: np.ndarray) -> np.ndarray:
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
        them, else ``pneustudy.calibrate.PHYSICAL_BOUNDS`` and :data:`EXTRA_BOUNDS`. They decide :attr:`Calibration.at_bound` and bound the
        bootstrap refits.

    Raises
    ------
    ValueError
        The set has no fit record (``free``, ``freq_hz``, ``mass_kg``, ``pressure_bar``,
        ``target_pct``, ``log_residual`` in ``[meta]``), the fit is not identifiable
        (``n <= k``), or the stored residuals do not match the set's values (stale record).
    """
    import pandas as pd

    from .. import calibrate, linear
    from .. import params as _params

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
    resid = residual_fn(shell, y)

    r0 = resid(u0)
    stored = np.array([float(v) for v in meta["log_residual"]])
    if stored.shape != r0.shape or np.max(np.abs(stored - r0)) > 1e-5:
        raise ValueError(f"set {p.name!r}: the stored residuals do not match the set's values "
                         f"(largest difference {np.max(np.abs(stored - r0)) if stored.shape == r0.shape else math.inf:.3g}); "
                         "the [meta] fit record is stale")
    h = steps(log, u0)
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


def extras_at(cal: Calibration, u: np.ndarray) -> dict:
    return {**cal.extras, **{k: v for k, v in cal.values(u).items() if k in cal.extras}}


def residual_fn(cal: Calibration, y: np.ndarray):
    """``u -> ln(T_fit_rows(u) / y)``; the rig's part is cached by the rig's coordinates (the
    extras of the measurement floor do not change the rig)."""
    from .. import mechanisms

    rig_idx = [j for j, k in enumerate(cal.free) if k not in cal.extras or k == "rubber_eta100"]
    cache: dict = {}
    f = cal.rows["freq_hz"].to_numpy(float)

    def resid(u: np.ndarray) -> np.ndarray:
        key = tuple(float(u[j]) for j in rig_idx)
        T = cache.get(key)
        if T is None:
            T = fit_rows_T(rig_at(cal.pset, cal, u), {}, cal.rows, cal.protocol)
            if len(cache) < 4096:
                cache[key] = T
        ex = extras_at(cal, u)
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
    from .. import linear

    cal = cal or calibration(p)
    f = np.atleast_1d(np.asarray(freq_hz, float))
    u0 = np.array([cal.u[j] if key in cal.extras else (math.log10(p.get(key)) if lg else p.get(key))
                   for j, (key, lg) in enumerate(zip(cal.free, cal.log))])
    h = steps(cal.log, u0)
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

