"""Simulations 1-3 of the paper (Section 5.1, Fig 9-13), one function each.

Each function returns a :class:`Study`: named DataFrames for the book to plot (``traces``,
``summary``, ``scan``, ``grid``) and a ``comparison`` frame that puts every number the
paper quotes for that simulation beside ours. Every setting of a simulation (payload,
pressure, frequency, amplitude, duration, grids) is read from ``data/paper`` through
:mod:`pneustudy.paperdata`; nothing of the paper is retyped here.

Two models run side by side:

``"nonlinear"``
    the time-domain rig simulator, :mod:`pneustudy.simulate` (Eq 18-25: polytropic gas,
    slack/active rubber, fractional damping, Coulomb friction), run for the paper's 1 s;
``"linear"``
    the linearised rig, :mod:`pneustudy.linear` (exact fractional frequency response);
    its "traces" are the steady-state sinusoids ``v0 = |T| V cos(w t + arg T)``.

Excitation. The paper gives both a 5 mm displacement amplitude and a 1.154 m/s maximum
source velocity for the same 20 Hz run; they disagree (``2 pi 20 Hz 5 mm = 0.628 m/s``).
``excitation="amplitude"`` (default) drives the bogie with the paper's 5 mm at every
frequency; ``excitation="peak_velocity"`` drives it with 1.154 m/s peak velocity at every
frequency (amplitude ``1.154 / (2 pi f)``).

Column conventions: see :mod:`pneustudy.plotting` (``t, vi, v0`` in s and m/s;
``freq_hz, mass_kg, pressure_bar, eps2, model, T_pct, vi_peak_m_s, v0_peak_m_s``).
Pressures in bar are absolute, as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .. import linear, paperdata, params as _params
from .._api import fill_doc as _fill_doc
from ..params import ParameterSet
from ._common import Timer as _Timer, comparison_frame as _frame, comparison_row as _row, run_keys as _keys

__all__ = ["Study", "MODELS", "EXCITATIONS", "EPS2_GRID", "DEFAULT_SET", "available_models", "load_params",
           "excite", "run_summary", "run_traces", "sim1", "sim2", "sim3", "crossing_from_scan",
           "paper_settings", "resolve_models"]

#: Models a study can run, in the order the figures draw them.
MODELS = ("nonlinear", "linear")
#: Readings of the paper's excitation (see module docstring).
EXCITATIONS = ("amplitude", "peak_velocity")
#: eps2 values of simulation 1. The paper does not give its grid (data/paper note on
#: ``sim1.eps2_best_velocity``); 0.1-0.9 covers the open interval (0, 1) of Eq 7.
EPS2_GRID = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)

SUMMARY_COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "eps2", "model", "excitation",
                   "T_pct", "vi_peak_m_s", "v0_peak_m_s"]
TRACE_COLUMNS = ["t", "vi", "v0"]


@dataclass(frozen=True)
class Study:
    """The result of one of the paper's studies.

    Parameters
    ----------
    name : str
        ``"sim1"``, ``"sim2"``, ``"sim3"``, ``"experiments"``.
    frames : dict of str to DataFrame
        Named tidy frames (``traces``, ``summary``, ``scan``, ``grid``, ...).
    comparison : DataFrame
        One row per number the paper quotes: ``key`` (the key in
        ``data/paper/text_numbers.csv``, with a ``:suffix`` when one number is compared in two
        ways), ``quantity``, ``unit``, ``paper``, ``ours``, ``difference``
        (ours - paper, in ``unit``), ``ratio`` (ours / paper), ``model``, ``note``.
    settings : dict
        The settings the study ran with (SI, plus ``params`` and ``excitation``).
    timings : dict
        Wall time (s) of each part of the study.
    """

    name: str
    frames: Mapping[str, pd.DataFrame]
    comparison: pd.DataFrame
    settings: Mapping[str, Any] = field(default_factory=dict)
    timings: Mapping[str, float] = field(default_factory=dict)

    def __getitem__(self, key: str) -> pd.DataFrame:
        """The frame named ``key`` (``study["summary"]``)."""
        try:
            return self.frames[key]
        except KeyError:
            raise KeyError(f"{self.name}: no frame {key!r}; available: {', '.join(self.frames)}") from None

    def claim(self, key: str, model: str | None = None) -> pd.Series:
        """The comparison row for paper number ``key`` (and ``model``, if several).

        Parameters
        ----------
        key : str
            Key of the paper's number, e.g. ``"sim2.t_20hz"``.
        model : str, optional
            ``"nonlinear"`` or ``"linear"``; default the first row with that key.
        """
        rows = self.comparison[self.comparison["key"] == key]
        if model is not None:
            rows = rows[rows["model"] == model]
        if rows.empty:
            raise KeyError(f"{self.name}: no comparison row {key!r}" + (f" for model {model!r}" if model else ""))
        return rows.iloc[0]


# --------------------------------------------------------------------------------------------
# building blocks

def available_models() -> tuple[str, ...]:
    """Models whose implementation is importable here (the nonlinear simulator may be absent)."""
    try:
        from .. import simulate  # noqa: F401
    except ImportError:
        return ("linear",)
    return MODELS


#: The parameter set the studies use by default: the toolbox's default set
#: (:data:`pneustudy.params.DEFAULT_SET`, the paper's own model ``paper``).
DEFAULT_SET = _params.DEFAULT_SET


def load_params(params: str | ParameterSet | None = None) -> ParameterSet:
    """A parameter set by name (``data/params/NAME.toml``), path, or as given; default :data:`DEFAULT_SET`.

    Parameters
    ----------
    params : str or ParameterSet, optional
        Set name, TOML path or a :class:`~pneustudy.params.ParameterSet`.
    """
    if params is None:
        return _params.load(DEFAULT_SET)
    if isinstance(params, ParameterSet):
        return params
    return _params.load(params)


def _q(key: str) -> float:
    """A quoted number of the paper in SI (see :func:`pneustudy.paperdata.quoted`)."""
    return paperdata.quoted(key)


def _qp(key: str) -> float:
    """A quoted number in the paper's own unit (bar, %, kg, Hz)."""
    return float(paperdata.quoted_row(key)["value"])


def paper_settings(prefix: str) -> dict[str, float]:
    """Every quoted setting ``prefix.*`` of ``text_numbers.csv``, in SI, keyed without the prefix.

    Parameters
    ----------
    prefix : str
        ``"sim1"``, ``"sim2"``, ``"sim3"`` or ``"exp"``.
    """
    tn = paperdata.text_numbers()
    rows = tn[tn["key"].str.startswith(prefix + ".")]
    if rows.empty:
        raise ValueError(f"prefix: no quoted number starts with {prefix!r}.")
    return {k.split(".", 1)[1]: float(v) for k, v in zip(rows["key"], rows["value_si"])}


def excite(p: ParameterSet, excitation: str = "amplitude", *, amplitude_m: float | None = None,
           peak_velocity_m_s: float | None = None) -> ParameterSet:
    """Set the bogie excitation of ``p``: a displacement amplitude or a peak velocity.

    Parameters
    ----------
    p : ParameterSet
        Parameter set to copy.
    excitation : {'amplitude', 'peak_velocity'}
        Which reading of the paper to use.
    amplitude_m : float, optional
        Displacement amplitude (m) for ``'amplitude'``; default the paper's 5 mm
        (``sim1.amplitude``).
    peak_velocity_m_s : float, optional
        Peak bogie velocity (m/s) for ``'peak_velocity'``; default the paper's 1.154 m/s
        (``sim1.source_peak_velocity``).

    Returns
    -------
    ParameterSet
    """
    if excitation not in EXCITATIONS:
        raise ValueError(f"excitation: {excitation!r} is not allowed; allowed: {', '.join(EXCITATIONS)}")
    if excitation == "amplitude":
        a = _q("sim1.amplitude") if amplitude_m is None else float(amplitude_m)
        return p.with_values({"excitation.amplitude": a, "excitation.peak_velocity": 0.0},
                             source="paper", note="excitation by displacement amplitude")
    v = _q("sim1.source_peak_velocity") if peak_velocity_m_s is None else float(peak_velocity_m_s)
    return p.with_values({"excitation.amplitude": 0.0, "excitation.peak_velocity": v},
                         source="paper", note="excitation by peak source velocity")


def _source_peak(p: ParameterSet, freq_hz: np.ndarray) -> np.ndarray:
    f = np.asarray(freq_hz, float)
    ex = p.excitation
    if ex.amplitude > 0:
        return 2 * math.pi * f * ex.amplitude
    return np.full_like(f, ex.peak_velocity)


def _excitation_name(p: ParameterSet) -> str:
    return "amplitude" if p.excitation.amplitude > 0 else "peak_velocity"


def _linear_summary(p: ParameterSet, freq_hz: Sequence[float]) -> pd.DataFrame:
    f = np.atleast_1d(np.asarray(freq_hz, float))
    T = linear.transmissibility(p, f)
    vi = _source_peak(p, f)
    df = pd.DataFrame({"freq_hz": f, **_keys(p, "linear", _excitation_name(p)), "T_pct": 100.0 * T,
                       "vi_peak_m_s": vi, "v0_peak_m_s": T * vi})
    return df[SUMMARY_COLUMNS]


def _duration(duration: float | None, freq_hz: float) -> float:
    """Like the simulator's default: the paper's 1 s, but at least 20 periods."""
    if duration is not None:
        return float(duration)
    return max(_q("sim1.duration"), _MIN_PERIODS / float(freq_hz))


_MIN_PERIODS = 20


def _linear_traces(p: ParameterSet, freq_hz: float, duration: float | None, points_per_period: int = 40,
                   max_points: int = 20001) -> pd.DataFrame:
    duration = _duration(duration, freq_hz)
    n = int(min(max_points, max(401, math.ceil(duration * freq_hz * points_per_period) + 1)))
    t = np.linspace(0.0, duration, n)
    w = 2 * math.pi * freq_hz
    V = float(_source_peak(p, np.array([freq_hz]))[0])
    Tc = complex(linear.transmissibility_complex(p, [freq_hz])[0])
    # bogie Xi = A sin(w t): vi = V cos(w t); steady state of the linear rig
    return pd.DataFrame({"t": t, "vi": V * np.cos(w * t), "v0": abs(Tc) * V * np.cos(w * t + np.angle(Tc))})


def run_summary(p: ParameterSet, freq_hz: Sequence[float], *, model: str = "nonlinear",
                duration: float | None = None) -> pd.DataFrame:
    """T and peak velocities of ``p`` at each frequency, one row per frequency.

    Parameters
    ----------
    p : ParameterSet
        Operating point and excitation (see :func:`excite`).
    freq_hz : sequence of float
        Excitation frequencies (Hz).
    model : {'nonlinear', 'linear'}
        Time-domain simulator or linear frequency response.
    duration : float, optional
        Simulated time (s) of the nonlinear runs; default the simulator's: the paper's 1 s,
        extended to at least 20 periods at low frequency, and further
        until T is steady.

    Returns
    -------
    DataFrame
        The columns of ``SUMMARY_COLUMNS``. ``vi_peak_m_s``/``v0_peak_m_s``: peak absolute velocity of the
        source and the platform over the run (nonlinear) or the steady-state amplitudes
        (linear); ``T_pct``: Eq 28 in per cent. A nonlinear run that hits an end stop of the
        rig has no T: its row is NaN (:class:`~pneustudy.rig.RigError` is not raised).
    """
    if model == "linear":
        return _linear_summary(p, freq_hz)
    if model != "nonlinear":
        raise ValueError(f"model: {model!r} is not allowed; allowed: {', '.join(MODELS)}")
    from .. import simulate

    f = np.atleast_1d(np.asarray(freq_hz, float))
    df = simulate.sweep(freq_hz=f, params=p, duration=duration, progress=False, on_error="flag")
    return _from_sweep(df, p)


def _from_sweep(df: pd.DataFrame, p: ParameterSet) -> pd.DataFrame:
    out = pd.DataFrame({
        "freq_hz": df["freq_hz"].to_numpy(float),
        "mass_kg": df["mass_kg"].to_numpy(float),
        "pressure_bar": df["pressure_bar"].to_numpy(float),
        "eps2": df["eps2"].to_numpy(float),
        "model": "nonlinear",
        "excitation": _excitation_name(p),
        "T_pct": df["T_pct"].to_numpy(float),
        "vi_peak_m_s": df[_col(df, "vi_peak")].to_numpy(float),
        "v0_peak_m_s": df[_col(df, "v0_peak")].to_numpy(float),
    })
    return out[SUMMARY_COLUMNS]


#: Our summary columns -> the simulator's (:data:`pneustudy.simulate.SUMMARY_COLUMNS`).
_SIM_NAMES = {"vi_peak": "v_source_peak_mps", "v0_peak": "v_platform_peak_mps"}


def _col(df: pd.DataFrame, stem: str) -> str:
    c = _SIM_NAMES[stem]
    if c not in df.columns:
        raise KeyError(f"simulator output has no {c!r} column; columns: {', '.join(df.columns)}")
    return c


def run_traces(p: ParameterSet, freq_hz: float, *, model: str = "nonlinear", duration: float | None = None
               ) -> tuple[pd.DataFrame, dict[str, float]]:
    """Time traces of one run and its summary.

    Parameters
    ----------
    p : ParameterSet
        Operating point and excitation.
    freq_hz : float
        Excitation frequency (Hz).
    model : {'nonlinear', 'linear'}
        Simulator or steady-state linear response.
    duration : float, optional
        Simulated time (s); default the paper's 1 s, at least 20 periods.

    Returns
    -------
    traces : DataFrame
        ``t`` (s), ``vi``, ``v0`` (m/s).
    summary : dict
        ``T_pct``, ``vi_peak_m_s``, ``v0_peak_m_s``.
    """
    if model == "linear":
        tr = _linear_traces(p, float(freq_hz), duration)
        s = _linear_summary(p, [freq_hz]).iloc[0]
        return tr, {k: float(s[k]) for k in ("T_pct", "vi_peak_m_s", "v0_peak_m_s")}
    if model != "nonlinear":
        raise ValueError(f"model: {model!r} is not allowed; allowed: {', '.join(MODELS)}")
    from .. import simulate

    res = simulate.simulate(p, freq_hz=float(freq_hz), duration=duration)
    ts = res.timeseries
    tr = pd.DataFrame({"t": ts["t"].to_numpy(float), "vi": ts["vi"].to_numpy(float), "v0": ts["v0"].to_numpy(float)})
    summ = res.summary
    return tr, {"T_pct": float(summ["T_pct"]), "vi_peak_m_s": float(summ[_skey(summ, "vi_peak")]),
                "v0_peak_m_s": float(summ[_skey(summ, "v0_peak")])}


def _skey(summ: Mapping[str, Any], stem: str) -> str:
    c = _SIM_NAMES[stem]
    if c not in summ:
        raise KeyError(f"simulator summary has no {c!r} entry; keys: {', '.join(summ)}")
    return c


def resolve_models(models: Sequence[str] | None) -> list[str]:
    """The models to run: all available ones (None) or the given ones, checked.

    Parameters
    ----------
    models : sequence of str or None
        Keys of :data:`MODELS`.

    Returns
    -------
    list of str
    """
    av = available_models()
    if models is None:
        return list(av)
    bad = [m for m in models if m not in MODELS]
    if bad:
        raise ValueError(f"models: {bad[0]!r} is not allowed; allowed: {', '.join(MODELS)}")
    missing = [m for m in models if m not in av]
    if missing:
        raise ValueError(f"models: {missing[0]!r} is not available (pneustudy.simulate does not import)")
    return list(models)


# --------------------------------------------------------------------------------------------
# Simulation 1

#: Parameters entries of :func:`sim1`, :func:`sim2`, :func:`sim3` (``params``: of the last two).
_PARAMS_DOC = "params : str or ParameterSet, optional\n    Parameter set (default :data:`DEFAULT_SET`)."
_EXCITATION_DOC = "excitation : {'amplitude', 'peak_velocity'}\n    5 mm (default) or 1.154 m/s peak source velocity."
_DURATION_DOC = """duration : float, optional
    Simulated time (s). Default (``None``): the simulator's, the paper's 1 s extended
    to at least 20 periods at low frequency and further until T is steady; pass 1.0
    for the paper's literal setting."""


@_fill_doc(excitation=_EXCITATION_DOC, duration=_DURATION_DOC)
def sim1(params: str | ParameterSet | None = None, *, eps2: Sequence[float] = EPS2_GRID,
         models: Sequence[str] | None = None, excitation: str = "amplitude",
         trace_model: str | None = None, duration: float | None = None) -> Study:
    """Simulation 1 (Fig 9-10): eps2 sweep at the paper's 30 kg, 20 Hz, 1.6 bar, 5 mm, 1 s.

    Parameters
    ----------
    params : str or ParameterSet, optional
        Parameter set (default :data:`DEFAULT_SET`); payload, pressure, eps2 and excitation are
        replaced by the paper's settings.
    eps2 : sequence of float
        Connector ratios to sweep (default :data:`EPS2_GRID`; the paper's is not given).
    models : sequence of str, optional
        Default: every available model.
    %(excitation)s
    trace_model : str, optional
        Model of the velocity traces (Fig 9a); default the first of ``models``.
    %(duration)s

    Returns
    -------
    Study
        Frames ``traces`` (``t, vi, v0, eps2, model``) and ``summary`` (one row per eps2 and
        model); comparison rows ``sim1.source_peak_velocity``, ``sim1.t_max``,
        ``sim1.eps2_best_velocity``, ``sim1.eps2_best_t``.
    """
    s = paper_settings("sim1")
    models = resolve_models(models)
    trace_model = trace_model or models[0]
    base = excite(load_params(params), excitation)
    timer = _Timer()
    rows, traces = [], []
    for e in eps2:
        p = base.operating_point(mass_kg=s["payload"], pressure_bar=s["pressure"] / 1e5, eps2=float(e))
        for m in models:
            if m == trace_model:
                tr, summ = timer(m, lambda: run_traces(p, s["frequency"], model=m, duration=duration))
                traces.append(tr.assign(eps2=float(e), model=m))
                rows.append({"freq_hz": s["frequency"], **_keys(p, m, excitation), **summ})
            else:
                rows.append(timer(m, lambda: run_summary(p, [s["frequency"]], model=m, duration=duration)
                                  ).iloc[0].to_dict())
    summary = pd.DataFrame(rows)[SUMMARY_COLUMNS]
    traces_df = pd.concat(traces, ignore_index=True)
    comp = []
    for m in models:
        d = summary[summary["model"] == m].reset_index(drop=True)
        comp.append(_row("sim1.source_peak_velocity", "peak source velocity", "m/s",
                         _q("sim1.source_peak_velocity"), d["vi_peak_m_s"].iloc[0], m,
                         "ours is 2 pi f A of the excitation chosen"))
        comp.append(_row("sim1.t_max", "largest T over the eps2 sweep (paper: a bound)", "%",
                         _qp("sim1.t_max"), d["T_pct"].max(), m))
        comp.append(_row("sim1.eps2_best_velocity", "eps2 with the lowest peak platform velocity", "-",
                         _q("sim1.eps2_best_velocity"), d["eps2"].iloc[int(np.argmin(d["v0_peak_m_s"]))], m))
        comp.append(_row("sim1.eps2_best_t", "eps2 with the lowest T", "-",
                         _q("sim1.eps2_best_t"), d["eps2"].iloc[int(np.argmin(d["T_pct"]))], m))
    return Study("sim1", {"traces": traces_df, "summary": summary}, _frame(comp),
                 settings={**s, "params": base.name, "excitation": excitation, "eps2": tuple(eps2)},
                 timings=timer.t)


# --------------------------------------------------------------------------------------------
# Simulation 2

def crossing_from_scan(freq_hz: Sequence[float], T_pct: Sequence[float], level_pct: float = 100.0) -> float:
    """Frequency (Hz) where T falls through ``level_pct`` for good, interpolated in log T.

    The last downward crossing in the scan: above it T stays below the level up to the end
    of the scan. ``nan`` if T never rises above the level, or ends above it.

    Parameters
    ----------
    freq_hz : sequence of float
        Increasing frequencies (Hz).
    T_pct : sequence of float
        Transmissibility (per cent) at each frequency.
    level_pct : float
        Level (per cent), default 100.
    """
    f = np.asarray(freq_hz, float)
    T = np.asarray(T_pct, float)
    if f.shape != T.shape or f.ndim != 1:
        raise ValueError("T_pct: must have the shape of freq_hz (1-D)")
    above = T >= level_pct
    if not above.any() or above[-1]:
        return math.nan
    k = int(np.flatnonzero(above)[-1])
    y0, y1 = math.log(T[k]), math.log(T[k + 1])
    x = math.log(level_pct)
    return float(f[k] + (f[k + 1] - f[k]) * (y0 - x) / (y0 - y1))


@_fill_doc(params=_PARAMS_DOC, excitation=_EXCITATION_DOC, duration=_DURATION_DOC)
def sim2(params: str | ParameterSet | None = None, *, models: Sequence[str] | None = None,
         excitation: str = "amplitude", scan_freq_hz: Sequence[float] | None = None,
         trace_freq_hz: Sequence[float] | None = None, trace_model: str | None = None,
         duration: float | None = None) -> Study:
    """Simulation 2 (Fig 11-12): frequency effect at 30 kg, 1.6 bar, 5 mm, eps2 = 0.5, 1 s.

    Parameters
    ----------
    %(params)s
    models : sequence of str, optional
        Default: every available model.
    %(excitation)s
    scan_freq_hz : sequence of float, optional
        Frequencies of Fig 12; default the paper's 1-100 Hz in 1 Hz steps.
    trace_freq_hz : sequence of float, optional
        Frequencies of Fig 11; default the paper's 5, 10, 20, 50, 100, 500 Hz.
    trace_model : str, optional
        Model of the traces when only one is wanted; default all of ``models``.
    %(duration)s

    Returns
    -------
    Study
        Frames ``traces`` (``t, vi, v0, freq_hz, model``), ``trace_summary`` and ``scan``
        (one row per frequency and model); comparison rows ``sim2.effective_above``,
        ``sim2.stable_velocity``, ``sim2.t_20hz``, ``sim2.no_effect_freq``.
    """
    s = paper_settings("sim2")
    models = resolve_models(models)
    base = excite(load_params(params), excitation)
    p = base.operating_point(mass_kg=s["payload"], pressure_bar=s["pressure"] / 1e5, eps2=s["eps2"])
    if scan_freq_hz is None:
        n = int(round((s["scan_freq_stop"] - s["scan_freq_start"]) / s["scan_freq_step"])) + 1
        scan_freq_hz = s["scan_freq_start"] + s["scan_freq_step"] * np.arange(n)
    if trace_freq_hz is None:
        trace_freq_hz = [s[f"fig11_freq_{i}"] for i in range(1, 7)]
    timer = _Timer()
    scan = pd.concat([timer(f"scan {m}", lambda: run_summary(p, scan_freq_hz, model=m, duration=duration))
                      for m in models], ignore_index=True)
    traces, tsum = [], []
    ends: dict[float, float] = {}
    for m in ([trace_model] if trace_model else models):
        for f in trace_freq_hz:
            # the linear steady state is drawn over the same time span as the simulator's run
            dur = duration if duration is not None or m == "nonlinear" else ends.get(float(f))
            tr, summ = timer(f"traces {m}", lambda: run_traces(p, f, model=m, duration=dur))
            ends.setdefault(float(f), float(tr["t"].iloc[-1]))
            traces.append(tr.assign(freq_hz=float(f), model=m))
            tsum.append({"freq_hz": float(f), **_keys(p, m, excitation), **summ})
    comp = []
    for m in models:
        d = scan[scan["model"] == m].sort_values("freq_hz")
        d = d[np.isfinite(d["T_pct"])]          # runs that hit an end stop have no T (left out)
        fx = crossing_from_scan(d["freq_hz"], d["T_pct"])
        comp.append(_row("sim2.effective_above", "frequency where T falls below 100 %", "Hz",
                         _q("sim2.effective_above"), fx, m, "interpolated between 1 Hz steps"))
        hi = d[d["freq_hz"] > _q("sim2.stable_above")]
        comp.append(_row("sim2.stable_velocity", "mean peak platform velocity beyond 20 Hz", "m/s",
                         _q("sim2.stable_velocity"), hi["v0_peak_m_s"].mean(), m,
                         f"ours spans {hi['v0_peak_m_s'].min():.3g}-{hi['v0_peak_m_s'].max():.3g} m/s"))
        # interpolated (log T) if the scan does not hold the frequency itself
        t20 = float(np.exp(np.interp(20.0, d["freq_hz"], np.log(d["T_pct"]))))
        comp.append(_row("sim2.t_20hz", "T at 20 Hz", "%", _qp("sim2.t_20hz"), t20, m))
        f5 = _q("sim2.no_effect_freq")
        t5 = float(np.exp(np.interp(f5, d["freq_hz"], np.log(d["T_pct"]))))
        comp.append(_row("sim2.no_effect_freq", "T at 5 Hz (paper: no isolation, i.e. T >= 100 %)", "%",
                         _qp("sim2.t_effective"), t5, m, "paper column holds the 100 % threshold"))
    if "linear" in models:
        comp.append(_row("sim2.effective_above", "exact crossing |T| = 1 of the linear model", "Hz",
                         _q("sim2.effective_above"), linear.crossing_frequency_hz(p), "linear (exact)"))
    return Study("sim2", {"traces": pd.concat(traces, ignore_index=True), "trace_summary": pd.DataFrame(tsum),
                          "scan": scan}, _frame(comp),
                 settings={**s, "params": base.name, "excitation": excitation,
                           "natural_frequency_hz": linear.natural_frequency_hz(p)}, timings=timer.t)


# --------------------------------------------------------------------------------------------
# Simulation 3

def _grid(s: Mapping[str, float], name: str, scale: float = 1.0) -> np.ndarray:
    start, stop, step = s[f"{name}_start"] * scale, s[f"{name}_stop"] * scale, s[f"{name}_step"] * scale
    n = int(round((stop - start) / step)) + 1
    return np.round(start + step * np.arange(n), 10)


@_fill_doc(params=_PARAMS_DOC, excitation=_EXCITATION_DOC, duration=_DURATION_DOC)
def sim3(params: str | ParameterSet | None = None, *, model: str | None = None,
         excitation: str = "amplitude", duration: float | None = None) -> Study:
    """Simulation 3 (Fig 13): the 125-run grid of frequency x payload x pressure, eps2 = 0.5.

    Parameters
    ----------
    %(params)s
    model : {'nonlinear', 'linear'}, optional
        Default: the nonlinear simulator when available. The linear grid is always added
        as frame ``grid_linear``.
    %(excitation)s
    %(duration)s

    Returns
    -------
    Study
        Frames ``grid`` (125 rows, ``model``) and ``grid_linear``, ``marks`` (the paper's
        quoted points, for :func:`pneustudy.plotting.fig13_grid`); comparison rows
        ``sim3.v_low_20hz``, ``sim3.v_high_20hz``, ``sim3.t_100hz`` and where the paper's
        extreme velocities fall in our 20 Hz grid.
    """
    s = paper_settings("sim3")
    model = model or available_models()[0]
    resolve_models([model])
    base = excite(load_params(params), excitation).operating_point(eps2=s["eps2"])
    freqs = _grid(s, "freq")
    masses = _grid(s, "mass")
    press_bar = _grid(s, "pressure", 1e-5)
    timer = _Timer()

    def linear_grid() -> pd.DataFrame:
        out = []
        for mk in masses:
            for pb in press_bar:
                out.append(_linear_summary(base.operating_point(mass_kg=mk, pressure_bar=pb), freqs))
        return pd.concat(out, ignore_index=True)

    grid_lin = timer("linear", linear_grid)
    if model == "linear":
        grid = grid_lin
    else:
        from .. import simulate

        grid = timer("nonlinear", lambda: _from_sweep(
            simulate.sweep(freq_hz=freqs, mass_kg=masses, pressure_bar=press_bar, params=base,
                           duration=duration, progress=False), base))
    grid = grid.sort_values(["freq_hz", "mass_kg", "pressure_bar"]).reset_index(drop=True)
    f20 = s["quote_freq"]
    marks = pd.DataFrame([
        {"key": "sim3.v_low_20hz", "freq_hz": f20, "mass_kg": s["v_low_20hz_mass"],
         "pressure_bar": s["v_low_20hz_pressure"] / 1e5, "quantity": "v0_peak_m_s", "value": s["v_low_20hz"]},
        {"key": "sim3.v_high_20hz", "freq_hz": f20, "mass_kg": s["v_high_20hz_mass"],
         "pressure_bar": s["v_high_20hz_pressure"] / 1e5, "quantity": "v0_peak_m_s", "value": s["v_high_20hz"]},
    ])
    comp = []
    for g, m in ((grid, model), (grid_lin, "linear")) if model != "linear" else ((grid, model),):
        for _, mk in marks.iterrows():
            hit = g[np.isclose(g["freq_hz"], mk["freq_hz"]) & np.isclose(g["mass_kg"], mk["mass_kg"])
                    & np.isclose(g["pressure_bar"], mk["pressure_bar"])]
            comp.append(_row(mk["key"], f"peak platform velocity at {mk['freq_hz']:g} Hz, {mk['mass_kg']:g} kg, "
                             f"{mk['pressure_bar']:g} bar", "m/s", mk["value"], hit["v0_peak_m_s"].iloc[0], m))
        at20 = g[np.isclose(g["freq_hz"], f20)]
        lo, hi = at20.loc[at20["v0_peak_m_s"].idxmin()], at20.loc[at20["v0_peak_m_s"].idxmax()]
        comp.append(_row("sim3.v_low_20hz:grid_min", "lowest peak platform velocity in our 20 Hz grid", "m/s",
                         s["v_low_20hz"], lo["v0_peak_m_s"], m,
                         f"ours at {lo['mass_kg']:g} kg, {lo['pressure_bar']:g} bar"))
        comp.append(_row("sim3.v_high_20hz:grid_max", "highest peak platform velocity in our 20 Hz grid", "m/s",
                         s["v_high_20hz"], hi["v0_peak_m_s"], m,
                         f"ours at {hi['mass_kg']:g} kg, {hi['pressure_bar']:g} bar"))
        at100 = g[np.isclose(g["freq_hz"], s["freq_stop"])]
        comp.append(_row("sim3.t_100hz", "median T at 100 Hz over the 25 payload/pressure cases", "%",
                         _qp("sim3.t_100hz"), at100["T_pct"].median(), m,
                         f"ours spans {at100['T_pct'].min():.3g}-{at100['T_pct'].max():.3g} %"))
    return Study("sim3", {"grid": grid, "grid_linear": grid_lin, "marks": marks}, _frame(comp),
                 settings={**s, "params": base.name, "excitation": excitation, "model": model,
                           "n_runs": len(grid)}, timings=timer.t)
