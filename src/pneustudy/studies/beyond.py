"""The chapter "Beyond the paper": optimal springs, uncertainty bands, Sobol maps, and their figures.

Compute functions return tidy :class:`pandas.DataFrame` objects (or the toolbox's result
objects); ``plot_*`` functions draw them and return a :class:`matplotlib.figure.Figure` with
every axis labelled with its unit. The physics is in :mod:`pneustudy.design`,
:mod:`pneustudy.uncertainty` and :mod:`pneustudy.sensitivity`; this module only arranges it.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from .. import design, paperdata, params as _params, sensitivity, simulate, uncertainty
from ..params import ParameterSet

__all__ = ["optimal_springs", "stroke_tradeoff", "fig12_band", "table2_band", "sobol_map",
           "fit_bounds", "calibrated", "parameter_intervals", "family_band",
           "plot_sections", "plot_curves", "plot_tradeoff", "plot_band", "plot_parity", "parity_limits", "plain_name", "name_set", "plot_sobol",
           "plot_family_band"]


def _base(p: ParameterSet | str) -> ParameterSet:
    return _params.load(p) if isinstance(p, str) else p


def fit_bounds(p: ParameterSet | str) -> dict | None:
    """The bounds the set's fit had: those of the Table 2 candidate its ``[meta]`` names
    (``pneustudy.studies.selection.all_candidates``), or None.

    Parameters
    ----------
    p : ParameterSet or str
        A calibrated set.
    """
    from .. import calibrate
    from . import selection

    base = _base(p)
    try:
        cand = calibrate.read_meta(base.name).get("candidate")
    except (ValueError, OSError):
        return None
    c = selection.all_candidates().get(str(cand)) if cand else None
    return dict(c.bounds) if c is not None else None


def calibrated(p: ParameterSet | str, cal: uncertainty.Calibration | None = None
               ) -> tuple[ParameterSet, uncertainty.Calibration]:
    """The set and its calibration (``cal``, else :func:`pneustudy.uncertainty.calibration` of
    the set with the bounds of its fit, :func:`fit_bounds`).

    Parameters
    ----------
    p : ParameterSet or str
        A calibrated set.
    cal : Calibration, optional
        Given calibration.
    """
    base = _base(p)
    return base, cal or uncertainty.calibration(base, bounds=fit_bounds(base))


_calibrated = calibrated


def parameter_intervals(cal: uncertainty.Calibration, boot: uncertainty.Bootstrap, level: float = 0.95
                        ) -> pd.DataFrame:
    """The free parameters: value, standard error (delta method), bootstrap interval, bound.

    Parameters
    ----------
    cal : Calibration
    boot : Bootstrap
    level : float
        Coverage of the bootstrap interval.

    Returns
    -------
    pandas.DataFrame
        :func:`pneustudy.uncertainty.intervals` with the fit's bounds ``bound_lo``, ``bound_hi``.
    """
    df = uncertainty.intervals(cal, boot, level)
    df["bound_lo"] = [cal.bounds[k][0] for k in df.index]
    df["bound_hi"] = [cal.bounds[k][1] for k in df.index]
    return df


def family_band(members: Sequence[tuple[str, ParameterSet | str]], level: float = 0.95, *,
                n_boot: int = 100, freq_hz: Sequence[float] | None = None) -> pd.DataFrame:
    """The Fig 12 setting's band across a family of sets: each member's band and their envelope.

    Parameters
    ----------
    members : sequence of (str, ParameterSet or str)
        Named members.
    level : float
        Coverage of each member's band.
    n_boot : int
        Bootstrap refits per member.
    freq_hz : sequence of float, optional
        Frequencies (Hz); default 1-100 Hz in 1 Hz steps.

    Returns
    -------
    pandas.DataFrame
        :func:`pneustudy.uncertainty.family_band` (rig's ``T``), the setting in ``attrs``.
    """
    from . import simulations as sims

    s2 = sims.paper_settings("sim2")
    f = np.arange(1.0, 101.0) if freq_hz is None else np.asarray(freq_hz, float)
    named, cals = [], {}
    for name, m in members:
        base = _base(m)
        try:
            cals[name] = calibrated(base)[1]
        except ValueError:   # no fit record: the member contributes its curve
            pass
        named.append((name, base.with_values({"geometry.eps2": s2["eps2"]}, note="Fig 12 setting")))
    df = uncertainty.family_band(named, f, s2["payload"], s2["pressure"] / 1e5, level, n_boot=n_boot, cals=cals)
    df.attrs.update(payload=s2["payload"], pressure_bar=s2["pressure"] / 1e5, eps2=s2["eps2"], level=level)
    return df


def optimal_springs(p, masses: Sequence[float], band=(5.0, 100.0), *, starts: int = 6,
                    cons: design.Constraints | None = None, check: bool = True):
    """Optimum per payload and its nonlinear check.

    Parameters
    ----------
    p : ParameterSet, str or sequence of them
        Reference set, or a family (:func:`pneustudy.design.optimise`).
    masses : sequence of float
        Payloads (kg).
    band : (float, float)
        Band (Hz).
    starts : int
        IPOPT starts.
    cons : Constraints, optional
        Default :func:`pneustudy.design.load_constraints`.
    check : bool
        Run the nonlinear check (:func:`pneustudy.design.confirm`); without it the nonlinear
        column is NaN.

    Returns
    -------
    (list of DesignResult, pandas.DataFrame)
        The results and :func:`pneustudy.design.results_frame` with the nonlinear check and details.
    """
    base = p if isinstance(p, (list, tuple)) else _base(p)
    cons = cons or design.load_constraints()
    results = [design.optimise(float(m), band, base=base, cons=cons, starts=starts) for m in masses]
    chk = design.confirm(results) if check else None
    return results, design.results_frame(results, chk, details=True)


def stroke_tradeoff(p: ParameterSet | str, masses: Sequence[float], strokes_mm: Sequence[float],
                    band=(5.0, 100.0), *, starts: int = 3, cons: design.Constraints | None = None) -> pd.DataFrame:
    """Band-averaged T of the optimum (and the paper's spring) against the static-stroke limit.

    Parameters
    ----------
    p, masses, band, starts
        As in :func:`optimal_springs`.
    strokes_mm : sequence of float
        Stroke limits (mm).
    cons : Constraints, optional
        The other constraints (default :func:`pneustudy.design.load_constraints`).

    Returns
    -------
    pandas.DataFrame
        ``payload_kg, stroke_mm, band_T_opt_pct`` (NaN where infeasible), ``band_T_paper_pct``,
        ``paper_feasible``, ``factor`` (paper / optimum, NaN where the paper's spring is not
        feasible) and ``binding``.
    """
    from dataclasses import replace

    base = _base(p)
    cons = cons or design.load_constraints()
    rows = []
    for m in masses:
        for s in strokes_mm:
            c = replace(cons, stroke=float(s) * 1e-3)
            try:
                r = design.optimise(float(m), band, base=base, cons=c, starts=starts)
                rows.append({"payload_kg": float(m), "stroke_mm": float(s), "band_T_opt_pct": 100 * r.band_T,
                             "band_T_paper_pct": 100 * r.band_T_paper, "paper_feasible": r.paper_feasible,
                             "factor": r.improvement if r.paper_feasible else np.nan,
                             "binding": "; ".join(r.binding)})
            except design.DesignInfeasible as exc:
                rows.append({"payload_kg": float(m), "stroke_mm": float(s), "band_T_opt_pct": np.nan,
                             "band_T_paper_pct": np.nan, "paper_feasible": False, "factor": np.nan,
                             "binding": f"infeasible: {exc.constraint}"})
    return pd.DataFrame(rows)


def fig12_band(p: ParameterSet | str, level: float = 0.95, *, cal: uncertainty.Calibration | None = None,
               boot: uncertainty.Bootstrap | None = None, nonlinear_every: int = 3) -> pd.DataFrame:
    """T with its calibration band at the Fig 12 setting (the paper's Simulation 2), 1-100 Hz.

    Parameters
    ----------
    p : ParameterSet or str
        A calibrated set.
    level : float
        Band coverage.
    cal : Calibration, optional
        Default :func:`calibrated` of the set.
    boot : Bootstrap, optional
        Refits (default :func:`pneustudy.uncertainty.bootstrap` of ``cal`` when the band needs them).
    nonlinear_every : int
        Simulate every n-th frequency with the nonlinear rig (the others NaN).

    Returns
    -------
    pandas.DataFrame
        ``freq_hz, T_pct, T_lo_pct, T_hi_pct, sigma_lnT, T_nonlinear_pct``; the setting and the
        band's method (``'bootstrap'`` where a parameter sits at a bound, else ``'delta'``) in ``attrs``.
    """
    from . import simulations as sims

    base, cal = calibrated(p, cal)
    method = "bootstrap" if cal.at_bound else "delta"
    if method == "bootstrap" and boot is None:
        boot = uncertainty.bootstrap(cal)
    s2 = sims.paper_settings("sim2")
    q = base.operating_point(mass_kg=s2["payload"], pressure_bar=s2["pressure"] / 1e5, eps2=s2["eps2"])
    f = np.arange(1.0, 101.0)
    lo, T, hi = uncertainty.band(q, f, level, cal=cal, boot=boot, method=method)
    Tn = np.full(f.size, np.nan)
    Tn[::nonlinear_every] = simulate.sweep(f[::nonlinear_every], params=q, progress=False)["T_pct"].to_numpy()
    df = pd.DataFrame({"freq_hz": f, "T_pct": 100 * T, "T_lo_pct": 100 * lo, "T_hi_pct": 100 * hi,
                       "sigma_lnT": uncertainty.sigma_log_T(q, f, cal), "T_nonlinear_pct": Tn})
    df.attrs.update(payload=s2["payload"], pressure_bar=s2["pressure"] / 1e5, eps2=s2["eps2"], level=level,
                    method=method)
    return df


def table2_band(p: ParameterSet | str, level: float = 0.95, *, cal: uncertainty.Calibration | None = None,
                boot: uncertainty.Bootstrap | None = None) -> pd.DataFrame:
    """Table 2's experimental column against the model *as measured*, with its bands.

    The model is the set's measurement model (the rig under the fit's protocol, seen through
    its fitted floor, :func:`pneustudy.uncertainty.measured_at`); ``fit_lo_pct``,
    ``fit_hi_pct`` is the band of that curve over the bootstrap refits, ``lo_pct``, ``hi_pct``
    adds the scatter of one measurement (the prediction band), and ``covered`` says whether
    the measurement lies inside the prediction band (``covered_fit``: inside the curve's band).
    ``rig_pct`` is the rig alone (steady, linear) and ``rig_lo_pct``, ``rig_hi_pct`` its band,
    ``covered_rig`` whether that band (no measurement model) covers the measurement.

    Parameters
    ----------
    p, level, cal
        As in :func:`fig12_band`.
    boot : Bootstrap, optional
        Default :func:`pneustudy.uncertainty.bootstrap` of ``cal``.

    Returns
    -------
    pandas.DataFrame
        ``freq_hz, mass_kg, pressure_bar, exp_pct, rig_pct, rig_lo_pct, rig_hi_pct, model_pct,
        fit_lo_pct, fit_hi_pct, lo_pct, hi_pct, covered_fit, covered, covered_rig``.
    """
    base, cal = calibrated(p, cal)
    boot = boot or uncertainty.bootstrap(cal)
    out = []
    for r in paperdata.table2().itertuples():
        q = base.operating_point(mass_kg=r.mass_kg, pressure_bar=r.pressure_bar)
        flo, T, fhi = uncertainty.band(q, [r.freq_hz], level, cal=cal, boot=boot, measurement=True, noise=False)
        lo, _, hi = uncertainty.band(q, [r.freq_hz], level, cal=cal, boot=boot, measurement=True, noise=True)
        rlo, rT, rhi = uncertainty.band(q, [r.freq_hz], level, cal=cal, boot=boot)
        out.append({"freq_hz": r.freq_hz, "mass_kg": r.mass_kg, "pressure_bar": r.pressure_bar,
                    "exp_pct": r.exp_pct, "rig_pct": 100 * rT[0], "rig_lo_pct": 100 * rlo[0],
                    "rig_hi_pct": 100 * rhi[0],
                    "model_pct": 100 * T[0], "fit_lo_pct": 100 * flo[0], "fit_hi_pct": 100 * fhi[0],
                    "lo_pct": 100 * lo[0], "hi_pct": 100 * hi[0]})
    df = pd.DataFrame(out)
    df["covered_fit"] = (df.exp_pct >= df.fit_lo_pct) & (df.exp_pct <= df.fit_hi_pct)
    df["covered"] = (df.exp_pct >= df.lo_pct) & (df.exp_pct <= df.hi_pct)
    df["covered_rig"] = (df.exp_pct >= df.rig_lo_pct) & (df.exp_pct <= df.rig_hi_pct)
    return df


def sobol_map(p: ParameterSet | str, freq_hz: Sequence[float], n: int, *, mass_kg: float = 10.0,
              pressure_bar: float = 1.2, **kwargs) -> sensitivity.SobolResult:
    """Sobol indices at several frequencies; the ranges follow the set (:func:`pneustudy.sensitivity.resolve`).

    Parameters
    ----------
    p : ParameterSet or str
        Base set.
    freq_hz : sequence of float
        Frequencies (Hz).
    n : int
        Base samples (power of two).
    mass_kg, pressure_bar : float
        Operating point.
    **kwargs
        Passed to :func:`pneustudy.sensitivity.sobol`.
    """
    return sensitivity.sobol(freq_hz, mass_kg, pressure_bar, n, params=_base(p), **kwargs)


# --------------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------------

def _subplots(*args, **kwargs):
    """``matplotlib.pyplot.subplots`` (pyplot is imported only when a figure is drawn)."""
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def _laid_out(fig):
    """``fig`` after ``tight_layout``: what every ``plot_*`` here returns."""
    fig.tight_layout()
    return fig


def name_set(fig, name: str):
    """``fig`` with the parameter set it shows named above its panels (laid out again).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure of this module.
    name : str
        The set's name.
    """
    import warnings

    fig.suptitle(f"parameter set {name}", fontsize=10)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fig.tight_layout()
    if caught:  # axes tight_layout cannot place (a colour bar, equal aspect): leave room for the title
        fig.subplots_adjust(top=0.88)
    return fig


def plot_sections(designs: Sequence[tuple[str, dict]]):
    """Half cross-sections to scale: bore, step, conical connector, floating part.

    Parameters
    ----------
    designs : sequence of (str, dict)
        Title and design (:data:`pneustudy.design.VARIABLES`, SI) of each panel.
    """
    from matplotlib.patches import Polygon, Rectangle

    # at most 8 in wide, so that the page shows it near its natural size (text >= 9 px at 1280 px)
    fig, axes = _subplots(1, len(designs), figsize=(min(2.3 * len(designs), 8.0), 4.2), sharey=True, squeeze=False)
    top = max(1e3 * d["L2"] for _, d in designs) + 5
    width = max(1e3 * d["D2"] / 2 for _, d in designs) + 5
    bottom = -max(1e3 * d["L1"] for _, d in designs) - 5
    for ax, (title, d) in zip(axes[0], designs):
        D1, D2, L1, L2, lm = (1e3 * d[k] for k in ("D1", "D2", "L1", "L2", "lm"))
        dm = d["eps2"] * D1
        ax.add_patch(Rectangle((0, -L1), D1 / 2, L1, fc="0.92", ec="0.3", label="step D1 x L1"))
        ax.add_patch(Rectangle((0, 0), D2 / 2, L2, fc="0.8", ec="0.3", label="bore D2 x L2"))
        ax.add_patch(Polygon([(D1 / 2, 0), (dm / 2, L2), (0, L2), (0, 0)], fc="tab:orange", alpha=0.5,
                                 ec="tab:orange", label="connector D1 -> d_m"))
        ax.add_patch(Rectangle((0, L2 - lm), dm / 2, lm, fc="tab:blue", alpha=0.5, ec="tab:blue",
                                   label="floating part l_m"))
        ax.set(title=title, xlim=(0, width), ylim=(bottom, top), aspect="equal", xlabel="radius (mm)")
    axes[0, 0].set_ylabel("height above the step (mm)")
    axes[0, -1].legend(fontsize=8, loc="lower right")
    return _laid_out(fig)


def plot_curves(results, base: ParameterSet, *, band=(5.0, 100.0), n_nonlinear: int = 12):
    """T of the paper's spring and of the optimum, linear lines and nonlinear circles, the peak bound dotted.

    Parameters
    ----------
    results : sequence of DesignResult
        Optima (three or fewer read best).
    base : ParameterSet
        Reference set.
    band : (float, float)
        Band (Hz), shaded.
    n_nonlinear : int
        Nonlinear points per optimum.
    """
    f = np.logspace(np.log10(1), np.log10(150), 600)
    fb = design.band_grid(band, n_nonlinear)
    fig, ax = _subplots(figsize=(8, 4.5))
    for i, r in enumerate(results):
        col = f"C{i}"
        paper = design.paper_design(r.base, r.mass_kg, r.cons)
        ax.loglog(f, 100 * design.linear_transmissibility(r.base, paper, r.mass_kg, f, r.cons), color=col, ls="--",
                  lw=1, label=f"paper, {r.mass_kg:g} kg")
        ax.loglog(f, 100 * design.linear_transmissibility(r.base, r.design, r.mass_kg, f, r.cons), color=col,
                  label=f"optimum, {r.mass_kg:g} kg")
        Tn = simulate.sweep(fb, params=r.params, progress=False, on_error="flag",
                            inlet_damping=r.design["c_support"])["T_pct"]
        ax.loglog(fb, Tn, "o", color=col, ms=4, mfc="none")
    ax.axvspan(*band, color="0.95", zorder=0)
    ax.axhline(100, color="0.6", lw=0.8)
    if results:
        ax.axhline(100 * results[0].cons.peak_max, color="k", lw=0.8, ls=":", label="peak bound")
    ax.set(xlabel="frequency (Hz)", ylabel="transmissibility T (%)",
           title="lines: linear model; circles: nonlinear simulator (optimum); shaded: the band")
    ax.legend(fontsize=8, ncol=2)
    return _laid_out(fig)


def plot_tradeoff(trade: pd.DataFrame):
    """Band-averaged T of the optimum against the stroke limit, one line per payload.

    Parameters
    ----------
    trade : pandas.DataFrame
        Columns ``payload_kg``, ``stroke_mm`` and ``band_T_opt_pct``, as :func:`stroke_tradeoff`
        returns.
    """
    fig, ax = _subplots(figsize=(6, 3.8))
    for m, d in trade.groupby("payload_kg"):
        ax.plot(d["stroke_mm"], d["band_T_opt_pct"], "o-", label=f"{m:g} kg")
    ax.set(xlabel="static stroke limit for a 10 % payload change (mm)", ylabel="band-averaged T, optimum (%)")
    ax.legend()
    return _laid_out(fig)


def plot_band(df: pd.DataFrame):
    """The Fig 12 curve with its band; grey where the linearised band is not quantitative.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`fig12_band`'s columns (``T_pct`` and its band, ``T_nonlinear_pct``, ``sigma_lnT``) and
        its setting in ``attrs``.
    """
    a = df.attrs
    fig, ax = _subplots(figsize=(8, 4))
    ax.fill_between(df.freq_hz, df.T_lo_pct, df.T_hi_pct, color="tab:blue", alpha=0.25,
                    label=f"{100 * a.get('level', 0.95):g} % band (calibration, {a.get('method', 'delta')})")
    ax.semilogy(df.freq_hz, df.T_pct, color="tab:blue", label="linear model")
    ax.semilogy(df.freq_hz, df.T_nonlinear_pct, "k.", label="nonlinear simulator")
    ax.fill_between(df.freq_hz, 1, 1000, where=df.sigma_lnT > 0.5, color="0.85", zorder=0,
                    label="sigma(ln T) > 0.5: not constrained")
    ax.axhline(100, color="0.6", lw=0.8)
    ax.set(ylim=(1, 1000), xlabel="frequency (Hz)", ylabel="transmissibility T (%)",
           title=f"Fig 12 setting: {a.get('payload', 0):g} kg, {a.get('pressure_bar', 0):g} bar, "
                 f"eps2 = {a.get('eps2', 0):g}")
    ax.legend(fontsize=8)
    return _laid_out(fig)


def plot_parity(df: pd.DataFrame, set_name: str | None = None):
    """Table 2 parity plot: the measurement model with its prediction band (bars) and the
    band of the fitted curve (thick bars); the rig alone as grey points when given.

    The log axes span every positive value drawn (points and bar ends), so no row is cut off.

    Parameters
    ----------
    df : pandas.DataFrame
        One row per Table 2 point with ``exp_pct``, ``model_pct``, ``lo_pct`` and ``hi_pct``
        (and optionally ``fit_lo_pct``, ``fit_hi_pct``, ``rig_pct``; :func:`table2_band`).
    set_name : str, optional
        The parameter set the model columns come from, named in the title.
    """
    fig, ax = _subplots(figsize=(5.4, 5.2))
    ax.errorbar(df.exp_pct, df.model_pct, yerr=[df.model_pct - df.lo_pct, df.hi_pct - df.model_pct],
                fmt="o", capsize=3, label="measurement model, 95 % prediction band")
    if {"fit_lo_pct", "fit_hi_pct"} <= set(df.columns):
        ax.errorbar(df.exp_pct, df.model_pct, yerr=[df.model_pct - df.fit_lo_pct, df.fit_hi_pct - df.model_pct],
                    fmt="none", elinewidth=4, alpha=0.5, color="tab:blue", label="95 % band of the fitted curve")
    if "rig_pct" in df.columns:
        ax.plot(df.exp_pct, df.rig_pct, "x", color="0.5", label="rig alone (no measurement model)")
    lim = parity_limits(df)
    ax.loglog(lim, lim, color="0.5", lw=0.8, label="parity")
    ax.set(xlim=lim, ylim=lim, xlabel="Table 2, experiment (%)", ylabel="model (%)")
    if set_name:
        ax.set_title(f"set {set_name}", fontsize=10)
    ax.legend(fontsize=8)
    return _laid_out(fig)


#: What a parameter of the sensitivity ranges is, in words (:func:`plain_name`).
PLAIN_NAMES = {
    "rubber.E*rubber.thickness": "the stiffness of the rubber connector's wall",
    "rubber.alpha": "the fractional order of the rubber",
    "rubber.b": "the damping coefficient of the rubber",
    "gas.polytropic_index": "the polytropic index of the gas",
    "rig.friction": "the friction of the bearings",
    "rubber.h0": "the activation length of the connector",
    "rig.platform_mass": "the mass of the platform",
    "geometry.lm": "how far the floating part reaches into the chamber",
    "rig.mount_stiffness": "the stiffness of the payload mount",
    "rig.mount_damping_ratio": "the damping of the payload mount",
}


def plain_name(key: str) -> str:
    """A parameter key in words (``'rubber.alpha'`` -> *the fractional order of the rubber*);
    a key without words is returned as it is.

    Parameters
    ----------
    key : str
        A key of the sensitivity ranges (``data/sensitivity/ranges.toml``).
    """
    return PLAIN_NAMES.get(key, key)


def parity_limits(df: pd.DataFrame) -> list[float]:
    """Limits of a log parity plot that hold every positive finite value of the drawn columns,
    with a factor 1.5 of margin on each side.

    Parameters
    ----------
    df : pandas.DataFrame
        As :func:`plot_parity` takes it.

    Returns
    -------
    list of float
        ``[low, high]`` (%).
    """
    cols = [c for c in ("exp_pct", "model_pct", "lo_pct", "hi_pct", "fit_lo_pct", "fit_hi_pct", "rig_pct")
            if c in df.columns]
    v = df[cols].to_numpy(dtype=float).ravel()
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0:
        raise ValueError("df: no positive finite value to plot on log axes")
    return [float(v.min()) / 1.5, float(v.max()) * 1.5]


def plot_family_band(df: pd.DataFrame):
    """Each member's band and the family's envelope (:func:`family_band`).

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`family_band`'s rows (members and ``'envelope'``) and its setting in ``attrs``.
    """
    a = df.attrs
    fig, ax = _subplots(figsize=(8, 4))
    env = df[df.member == "envelope"]
    ax.fill_between(env.freq_hz, env.T_lo_pct, env.T_hi_pct, color="0.85", label="envelope of the members' bands")
    for i, (name, d) in enumerate((k, g) for k, g in df.groupby("member", sort=False) if k != "envelope"):
        col = f"C{i}"
        ax.semilogy(d.freq_hz, d.T_pct, color=col, label=f"{name}" + ("" if d.banded.all() else " (no fit record)"))
        if d.banded.all():
            ax.semilogy(d.freq_hz, d.T_lo_pct, color=col, lw=0.6, ls="--")
            ax.semilogy(d.freq_hz, d.T_hi_pct, color=col, lw=0.6, ls="--")
    ax.axhline(100, color="0.6", lw=0.8)
    ax.set(yscale="log", xlabel="frequency (Hz)", ylabel="transmissibility T (%)",
           title=f"{a.get('payload', 0):g} kg, {a.get('pressure_bar', 0):g} bar, eps2 = {a.get('eps2', 0):g}: "
                 f"{100 * a.get('level', 0.95):g} % bands (dashed) and their envelope (grey)")
    ax.legend(fontsize=8)
    return _laid_out(fig)


def plot_sobol(res: sensitivity.SobolResult):
    """Heat maps of S1 and ST, parameter x frequency, with the values written in.

    Parameters
    ----------
    res : SobolResult
        From :func:`sobol_map` or :func:`pneustudy.sensitivity.sobol`.
    """
    idx = res.indices
    keys = [r.key for r in res.ranges]
    fs = list(res.freq_hz)
    fig, axes = _subplots(1, 2, figsize=(8.0, 0.45 * len(keys) + 1.8), sharey=True)
    im = None
    for ax, col in zip(axes, ("S1", "ST")):
        M = idx.pivot(index="parameter", columns="freq_hz", values=col).loc[keys].to_numpy()
        im = ax.imshow(np.clip(M, 0, 1), cmap="viridis", vmin=0, vmax=1, aspect="auto")
        ax.set_xticks(range(len(fs)), [f"{f:g}" for f in fs])
        ax.set_yticks(range(len(keys)), keys)
        ax.set(xlabel="frequency (Hz)", title=f"{col} ({'first order' if col == 'S1' else 'total'})")
        for (i, j), v in np.ndenumerate(M):
            ax.text(j, i, f"{v:.2f}", ha="center", va="center", color="w" if v < 0.5 else "k", fontsize=8)
    axes[0].set_ylabel("parameter (-)")
    fig.colorbar(im, ax=list(axes), label="Sobol index (-)", shrink=0.9)
    return fig
