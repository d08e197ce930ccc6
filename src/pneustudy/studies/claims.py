"""The out-of-sample test: the paper's Fig 9-13 claims, recomputed for a fitted parameter set.

Every candidate is fitted to Table 2 only. The simulations of Section 5.1 (Fig 9-13) quote
numbers that no fit used; :func:`paper_claims` recomputes each of them for a parameter set,
run the way the paper ran its simulations (:mod:`pneustudy.protocol` ``paper``: the nonlinear
rig of Eq 18-25 from rest, 1 s, Eq 28 over the record, the stated 5 mm source), and says
whether the claim holds. The criteria are fixed here, not tuned:

* a quoted value (T in %, a velocity in m/s) holds when ours is within :data:`TOLERANCE_PCT`
  (20 %, the paper's own agreement criterion) of it;
* a bound ("below 10 %", "no isolation at 5 Hz": T >= 100 %) holds when ours satisfies it;
* a frequency ("effective above 6 Hz") holds when our crossing of T = 100 %, from a 0.25 Hz
  scan, is within 1 Hz of it;
* a trend ("T falls with frequency from 20 to 100 Hz" over the 25 payload/pressure cells of
  simulation 3; "velocity amplitudes largely the same at 40-100 Hz") holds when it holds in
  every cell (the trend), or when the largest over the smallest peak velocity of the
  40-100 Hz cells is below 1.5 (the spread).

A set saved by ``pneustudy.studies.readings.save_paper`` brings its friction reading
(``[meta] friction_on``); every other set uses Eq 19 on the platform velocity.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from .. import calibrate, paperdata, protocol, units
from ..params import ParameterSet

__all__ = ["TOLERANCE_PCT", "paper_claims"]

#: Agreement criterion for quoted values (%), the paper's own "error rates below 20 %".
TOLERANCE_PCT = 20.0


def _q(key: str) -> float:
    return float(paperdata.quoted(key))


def _bar(key: str) -> float:
    return units.pa_to_bar(paperdata.quoted(key))


def _run(p: ParameterSet, f: float, mass: float, bar: float, friction_on: str) -> dict[str, Any]:
    """One run as the paper ran it; a run that reaches an end stop gives T and velocities of inf
    (the platform hits the bogie or the top of the stroke: certainly no isolation)."""
    from .. import simulate
    from ..rig import RigError

    q = protocol.paper_source(p.operating_point(mass_kg=mass, pressure_bar=bar))
    try:
        return simulate.simulate(q, f, timeseries=False, friction_on=friction_on,
                                 **protocol.simulate_options("paper")).summary
    except RigError:
        return {"T_pct": math.inf, "v_platform_peak_mps": math.inf}


def paper_claims(pset: ParameterSet | str = "flanking") -> pd.DataFrame:
    """Each Fig 9-13 claim of the paper against the set's nonlinear rig run as the paper did.

    Parameters
    ----------
    pset : ParameterSet or str
        The set (or its name in ``data/params``).

    Returns
    -------
    pandas.DataFrame
        One row per claim: ``claim``, ``key`` (in ``data/paper/text_numbers.csv``), ``paper``,
        ``ours``, ``unit``, ``criterion`` and ``holds`` (bool).
    """
    friction_on = "absolute"
    if isinstance(pset, str):
        meta = calibrate.read_meta(pset)
        friction_on = meta.get("friction_on", "absolute")
        if friction_on == "none":
            friction_on = "absolute"
        p = calibrate.resolve_base(pset)
    else:
        p = pset
    rows: list[dict[str, Any]] = []
    tol = TOLERANCE_PCT / 100

    def value(claim, key, paper, ours, unit):
        rows.append({"claim": claim, "key": key, "paper": paper, "ours": ours, "unit": unit,
                     "criterion": f"within {TOLERANCE_PCT:g} %", "holds": bool(abs(ours / paper - 1) <= tol)})

    m1, b1, f1 = _q("sim1.payload"), _bar("sim1.pressure"), _q("sim1.frequency")
    s1 = _run(p.operating_point(eps2=_q("sim1.eps2_best_velocity")), f1, m1, b1, friction_on)
    rows.append({"claim": "sim 1: T below 10 % (30 kg, 1.6 bar, 20 Hz)", "key": "sim1.t_max",
                 "paper": 100 * _q("sim1.t_max"), "ours": s1["T_pct"], "unit": "%", "criterion": "ours < paper",
                 "holds": bool(s1["T_pct"] < 100 * _q("sim1.t_max"))})
    value("sim 2: T at 20 Hz", "sim2.t_20hz", 100 * _q("sim2.t_20hz"), s1["T_pct"], "%")
    m2, b2 = _q("sim2.payload"), _bar("sim2.pressure")
    scan = np.arange(1.0, 15.0 + 1e-9, 0.25)
    T = np.array([_run(p, f, m2, b2, friction_on)["T_pct"] for f in scan])
    above = np.flatnonzero(T >= 100.0)
    cross = float(scan[above[-1] + 1]) if above.size and above[-1] + 1 < scan.size else math.nan
    rows.append({"claim": "sim 2: effective (T < 100 %) above 6 Hz", "key": "sim2.effective_above",
                 "paper": _q("sim2.effective_above"), "ours": cross, "unit": "Hz", "criterion": "within 1 Hz",
                 "holds": bool(abs(cross - _q("sim2.effective_above")) <= 1.0)})
    f5 = _q("sim2.no_effect_freq")
    T5 = float(T[np.argmin(np.abs(scan - f5))])
    rows.append({"claim": "sim 2: no isolation at 5 Hz (T >= 100 %)", "key": "sim2.no_effect_freq",
                 "paper": 100.0, "ours": T5, "unit": "%", "criterion": "ours >= 100 %", "holds": bool(T5 >= 100.0)})
    v_hi = [_run(p, f, m2, b2, friction_on)["v_platform_peak_mps"] for f in (20.0, 50.0, 100.0)]
    value("sim 2: platform velocity about 0.1 m/s beyond 20 Hz (mean of 20, 50, 100 Hz)", "sim2.stable_velocity",
          _q("sim2.stable_velocity"), float(np.mean(v_hi)), "m/s")
    fq = _q("sim3.quote_freq")
    lo = _run(p, fq, _q("sim3.v_low_20hz_mass"), _bar("sim3.v_low_20hz_pressure"), friction_on)
    value("sim 3: platform velocity 0.117 m/s (20 kg, 1.4 bar, 20 Hz)", "sim3.v_low_20hz", _q("sim3.v_low_20hz"),
          lo["v_platform_peak_mps"], "m/s")
    v_high = _run(p, fq, _q("sim3.v_high_20hz_mass"), _bar("sim3.v_high_20hz_pressure"), friction_on)[
        "v_platform_peak_mps"]
    value("sim 3: platform velocity 2.458 m/s (10 kg, 2 bar, 20 Hz)", "sim3.v_high_20hz", _q("sim3.v_high_20hz"),
          v_high, "m/s")
    freqs = np.arange(_q("sim3.freq_start"), _q("sim3.freq_stop") + 1e-9, _q("sim3.freq_step"))
    masses = np.arange(_q("sim3.mass_start"), _q("sim3.mass_stop") + 1e-9, _q("sim3.mass_step"))
    pressures = np.round(np.arange(_bar("sim3.pressure_start"), _bar("sim3.pressure_stop") + 1e-9,
                                   paperdata.quoted("sim3.pressure_step") / units.BAR), 6)
    grid = []
    for m in masses:
        for b in pressures:
            for f in freqs:
                s = _run(p, float(f), float(m), float(b), friction_on)
                grid.append((m, b, f, s["T_pct"], s["v_platform_peak_mps"]))
    g = pd.DataFrame(grid, columns=["mass_kg", "pressure_bar", "freq_hz", "T_pct", "v_peak"])
    t100 = g[g["freq_hz"] == freqs[-1]]["T_pct"]
    value("sim 3: T about 11.5 % at 100 Hz (median of the 25 cells)", "sim3.t_100hz", 100 * _q("sim3.t_100hz"),
          float(t100.median()), "%")
    falls = g.groupby(["mass_kg", "pressure_bar"])["T_pct"].apply(lambda s: bool(np.all(np.diff(s.to_numpy()) < 0)))
    rows.append({"claim": "sim 3: T falls with frequency, 20 to 100 Hz, in every cell", "key": "sim3.freq_start",
                 "paper": 1.0, "ours": float(falls.mean()), "unit": "fraction of cells", "criterion": "all cells",
                 "holds": bool(falls.all() and len(falls) == len(masses) * len(pressures))})
    band = g[(g["freq_hz"] >= _q("sim3.stable_freq_low")) & (g["freq_hz"] <= _q("sim3.stable_freq_high"))]["v_peak"]
    spread = float(band.max() / band.min())
    rows.append({"claim": "sim 3: velocity amplitudes largely the same at 40-100 Hz", "key": "sim3.stable_freq_low",
                 "paper": 1.0, "ours": spread, "unit": "max/min", "criterion": "max/min < 1.5",
                 "holds": bool(spread < 1.5)})
    return pd.DataFrame(rows)
