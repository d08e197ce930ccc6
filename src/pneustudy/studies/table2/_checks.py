"""Table 2 study: its three inconsistencies with a spring-mass isolator, under either protocol; private.

Re-exported by :mod:`pneustudy.studies.table2`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import differential_evolution, minimize

from ... import calibrate, paperdata, protocol
from ...params import ParameterSet


def mass_ratio_check(pset: ParameterSet | str = "baseline") -> pd.DataFrame:
    """Inconsistency 1: T at 50 kg over T at 10 kg, paper vs a spring-mass isolator.

    Parameters
    ----------
    pset : ParameterSet or str
        Set whose linear model gives the spring-mass ratio (default ``'baseline'``).

    Returns
    -------
    pandas.DataFrame
        Per frequency (40, 100 Hz) and pressure (1.2, 2 bar): ``paper_sim_ratio``,
        ``paper_exp_ratio`` (T50/T10 in Table 2), ``model_ratio`` (linear model) and
        ``mass_law_ratio`` = 10/50 (``T ~ k/(m w^2)`` above resonance with k fixed).
    """
    t2 = paperdata.table2()
    hi = t2[t2["freq_hz"] >= 40]
    ps = calibrate.resolve_base(pset)
    out = []
    for (f, pb), g in hi.groupby(["freq_hz", "pressure_bar"]):
        r10 = g[g["mass_kg"] == 10].iloc[0]
        r50 = g[g["mass_kg"] == 50].iloc[0]
        rows = pd.DataFrame({"freq_hz": [f, f], "mass_kg": [10.0, 50.0], "pressure_bar": [pb, pb]})
        T = calibrate.predict_pct(ps, rows)
        out.append({"freq_hz": f, "pressure_bar": pb,
                    "paper_sim_ratio": r50.sim_pct / r10.sim_pct, "paper_exp_ratio": r50.exp_pct / r10.exp_pct,
                    "model_ratio": T[1] / T[0], "mass_law_ratio": 10.0 / 50.0})
    return pd.DataFrame(out)


def alpha_needed() -> pd.DataFrame:
    """Inconsistency 2: the fractional order that T(100 Hz)/T(40 Hz) demands.

    Far above resonance ``T ~ |k + b (j w)^a| / (m w^2)``: with the elastic term dominant
    ``T ~ w^-2`` (ratio ``(40/100)^2 = 0.16``), with the fractional term dominant
    ``T ~ w^(a-2)``, so ``a = 2 + ln(ratio) / ln(100/40)``.

    Returns
    -------
    pandas.DataFrame
        Per payload/pressure and column (sim, exp): ``ratio`` = T(100)/T(40) and ``alpha``.
    """
    t2 = paperdata.table2()
    out = []
    for (m, pb), g in t2[t2["freq_hz"] >= 40].groupby(["mass_kg", "pressure_bar"]):
        a40 = g[g["freq_hz"] == 40].iloc[0]
        a100 = g[g["freq_hz"] == 100].iloc[0]
        for col in ("sim", "exp"):
            ratio = a100[f"{col}_pct"] / a40[f"{col}_pct"]
            out.append({"mass_kg": m, "pressure_bar": pb, "column": col, "ratio": ratio,
                        "alpha": 2.0 + math.log(ratio) / math.log(100.0 / 40.0)})
    return pd.DataFrame(out)


def low_frequency_bound(column: str = "exp", seed: int = 0) -> pd.DataFrame:
    """Inconsistency 3: the best any single damped resonance does on the 3/7/10 Hz rows.

    For a mass ``m`` on a spring ``K(jw)`` the transmissibility ``|K/(K - m w^2)|`` depends on
    ``K/m`` only, so the payload value does not matter. Minimises the largest relative error
    over the three 10 kg / 1.2 bar rows for (i) a viscous spring ``k + j w c`` (undamped
    natural frequency ``f_n``, damping ratio ``zeta``) and (ii) a fractional Kelvin-Voigt
    spring ``k + b (j w)^a``, ``0 < a < 2``, by differential evolution (seeded) and a
    Nelder-Mead polish.

    Parameters
    ----------
    column : {'exp', 'sim'}
        Table 2 column.
    seed : int
        Seed of the global search.

    Returns
    -------
    pandas.DataFrame
        One row per spring law: fitted parameters, the three model T (%), their errors (%) and
        ``max_abs_err_pct`` (the bound: no member of that family does better).
    """
    if column not in ("exp", "sim"):
        raise ValueError(f"column: {column!r} is not allowed; allowed: 'exp', 'sim'")
    t2 = paperdata.table2()
    low = t2[t2["freq_hz"] < 40].sort_values("freq_hz")
    f = low["freq_hz"].to_numpy(float)
    Tt = low[f"{column}_pct"].to_numpy(float) / 100.0
    w = 2 * math.pi * f

    def T_visc(th):
        fn, zeta = th
        r = f / fn
        return np.sqrt((1 + (2 * zeta * r) ** 2) / ((1 - r**2) ** 2 + (2 * zeta * r) ** 2))

    def T_frac(th):
        lk, lb, a = th  # per unit mass: k/m, b/m
        K = 10**lk + 10**lb * (1j * w) ** a
        return np.abs(K / (K - w**2))

    out = []
    for name, fun, box in [("viscous k + j w c", T_visc, [(0.5, 20.0), (0.0, 3.0)]),
                           ("fractional k + b (j w)^a", T_frac, [(0.0, 5.0), (-3.0, 5.0), (0.01, 1.99)])]:
        def obj(th, fun=fun, box=box):
            if any(not (lo <= v <= hi) for v, (lo, hi) in zip(th, box)):
                return 1e9
            with np.errstate(all="ignore"):
                e = np.max(np.abs(fun(th) / Tt - 1.0))
            return float(e) if np.isfinite(e) else 1e9
        de = differential_evolution(obj, box, seed=seed, tol=1e-8, maxiter=600, popsize=15, polish=False)
        nm = minimize(obj, de.x, method="Nelder-Mead", options=dict(xatol=1e-10, fatol=1e-12, maxiter=20000))
        th = nm.x if nm.fun <= de.fun else de.x
        T = fun(th)
        row: dict[str, Any] = {"spring": name}
        if fun is T_visc:
            row.update({"f_n_hz": th[0], "zeta": th[1], "alpha": np.nan})
        else:
            row.update({"f_n_hz": math.sqrt(10 ** th[0]) / (2 * math.pi), "zeta": np.nan, "alpha": th[2]})
        for fi, ti, ei in zip(f, 100 * T, 100 * (T / Tt - 1)):
            row[f"T_{fi:g}Hz_pct"] = ti
            row[f"err_{fi:g}Hz_pct"] = ei
        row["max_abs_err_pct"] = float(100 * np.max(np.abs(T / Tt - 1)))
        out.append(row)
    return pd.DataFrame(out)


def one_mass_pair_bound(column: str = "sim") -> pd.DataFrame:
    """The best any one-mass rig does on the 10 kg / 50 kg pair of rows at one frequency and pressure.

    At a fixed pressure and frequency the spring of a one-mass rig is one complex number
    ``K(j w)`` whatever its law (gas, rubber of any order, viscous or fractional damping,
    parallel paths), the same for both payloads; in steady state ``T_m = |K| / |K - m w^2|``
    (the payload ``m`` alone changes). With ``K = w^2 (a + j b)`` (``a``, ``b`` in kg) this
    is ``|a + j b| / |a - m + j b|``, so the pair bound is the smallest, over every ``a`` and
    ``b >= 0``, of the larger relative error of the two rows: found on a dense grid and
    polished by Nelder-Mead. No one-mass reading in steady state does better on that pair.

    Parameters
    ----------
    column : {'sim', 'exp'}
        Table 2 column.

    Returns
    -------
    pandas.DataFrame
        Per 40/100 Hz frequency and pressure: ``T10_pct``, ``T50_pct`` (the column), their
        ratio, ``a_kg``, ``b_kg`` of the best spring, the model's ``T10``/``T50`` and
        ``bound_pct`` (the larger relative error, %).
    """
    if column not in ("exp", "sim"):
        raise ValueError(f"column: {column!r} is not allowed; allowed: 'exp', 'sim'")
    t2 = paperdata.table2()
    A, B = np.meshgrid(np.linspace(-300.0, 300.0, 1201), np.concatenate([[0.0], np.geomspace(1e-3, 1e4, 281)]))
    out = []
    for (f, pb), g in t2[t2["freq_hz"] >= 40].groupby(["freq_hz", "pressure_bar"]):
        m = g["mass_kg"].to_numpy(float)
        Tt = g[f"{column}_pct"].to_numpy(float) / 100.0

        def err(a, b, m=m, Tt=Tt):
            with np.errstate(all="ignore"):
                e = [np.abs(np.hypot(a, b) / np.hypot(a - mi, b) / ti - 1.0) for mi, ti in zip(m, Tt)]
            return np.nan_to_num(np.maximum(*e), nan=np.inf)

        E = err(A, B)
        i = np.unravel_index(np.argmin(E), E.shape)
        nm = minimize(lambda th: float(err(th[0], abs(th[1]))), [A[i], B[i]], method="Nelder-Mead",
                      options=dict(xatol=1e-10, fatol=1e-12, maxiter=4000))
        a, b = (nm.x[0], abs(nm.x[1])) if nm.fun <= E[i] else (A[i], B[i])
        Tm = [float(np.hypot(a, b) / np.hypot(a - mi, b)) for mi in m]
        out.append({"freq_hz": f, "pressure_bar": pb, "column": column, "T10_pct": 100 * Tt[0], "T50_pct": 100 * Tt[1],
                    "ratio_50_10": Tt[1] / Tt[0], "a_kg": a, "b_kg": b, "model_T10_pct": 100 * Tm[0],
                    "model_T50_pct": 100 * Tm[1], "bound_pct": 100 * float(err(a, b))})
    return pd.DataFrame(out)


def sdof_transient_pct(f_n_hz: float, zeta: float, freq_hz, duration: float | None = None) -> np.ndarray:
    """T (%) of a viscous single resonance under the paper protocol (1 s from rest).

    ``T(s) = (2 zeta w_n s + w_n^2) / (s^2 + 2 zeta w_n s + w_n^2)``, closed form
    (:func:`pneustudy.protocol.transient_ratio_ss`).

    Parameters
    ----------
    f_n_hz, zeta : float
        Undamped natural frequency (Hz) and damping ratio.
    freq_hz : array_like
        Excitation frequencies (Hz).
    duration : float, optional
        Record (s), default 1 s.
    """
    from scipy import signal

    wn = 2 * math.pi * f_n_hz
    A, B, C, D = signal.tf2ss([2 * zeta * wn, wn**2], [1.0, 2 * zeta * wn, wn**2])
    return 100 * protocol.transient_ratio_ss(A, B[:, 0], C[0], float(D[0, 0]), freq_hz, duration)


def low_frequency_bound_paper(column: str = "exp", seed: int = 0) -> pd.DataFrame:
    """The bound of inconsistency 3 retested under the paper protocol (1 s from rest).

    The best viscous single resonance (``f_n``, ``zeta``) for the three 10 kg / 1.2 bar rows
    at 3, 7, 10 Hz, minimising the largest relative error, by differential evolution (seeded)
    and a Nelder-Mead polish, each T computed with :func:`sdof_transient_pct`.

    Parameters
    ----------
    column : {'exp', 'sim'}
    seed : int

    Returns
    -------
    pandas.DataFrame
        One row: ``f_n_hz``, ``zeta``, the model T and errors per frequency, ``max_abs_err_pct``.
    """
    if column not in ("exp", "sim"):
        raise ValueError(f"column: {column!r} is not allowed; allowed: 'exp', 'sim'")
    t2 = paperdata.table2()
    low = t2[t2["freq_hz"] < 40].sort_values("freq_hz")
    f = low["freq_hz"].to_numpy(float)
    Tt = low[f"{column}_pct"].to_numpy(float)

    def obj(th):
        fn, z = th
        if not (0.5 <= fn <= 20 and 0.0 <= z <= 3.0):
            return 1e9
        e = np.max(np.abs(sdof_transient_pct(fn, z, f) / Tt - 1))
        return float(e) if np.isfinite(e) else 1e9

    de = differential_evolution(obj, [(0.5, 20.0), (0.0, 3.0)], seed=seed, tol=1e-8, maxiter=200, popsize=15,
                                polish=False)
    nm = minimize(obj, de.x, method="Nelder-Mead", options=dict(xatol=1e-8, fatol=1e-10, maxiter=4000))
    th = nm.x if nm.fun <= de.fun else de.x
    T = sdof_transient_pct(th[0], th[1], f)
    row: dict[str, Any] = {"column": column, "protocol": "paper", "spring": "viscous k + j w c",
                           "f_n_hz": th[0], "zeta": th[1]}
    for fi, ti, ei in zip(f, T, 100 * (T / Tt - 1)):
        row[f"T_{fi:g}Hz_pct"] = ti
        row[f"err_{fi:g}Hz_pct"] = ei
    row["max_abs_err_pct"] = float(100 * np.max(np.abs(T / Tt - 1)))
    return pd.DataFrame([row])

