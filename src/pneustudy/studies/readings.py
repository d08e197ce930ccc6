"""The paper's own model, read every defensible way, against the paper's simulated column.

Table 2's "simulation" column is what the authors' Simulink model gave. Which model that
was, the paper does not say precisely: the printed equations admit several readings. Each
reading below is a :class:`Reading`, fitted (log-ratio least squares, :mod:`pneustudy.calibrate`)
to the **simulated** column only, freeing only what the paper leaves unstated (the rubber's
order ``a``, coefficient ``b`` and wall thickness, and the bearing friction ``f`` where the
reading has friction), with the rig exactly as printed: one moving mass, the payload
(``platform_mass = 0``, Eq 25), no mount.

The readings (:data:`READINGS`):

``steady``
    The linearised model, transient discarded (the study's default protocol).
``1s``
    The same model under the paper's protocol (:mod:`pneustudy.protocol`: from rest, 1 s,
    Eq 28 over the whole record), computed exactly from the linear transfer function.
``1s_fric_abs``
    The nonlinear rig of Eq 18-25 in time, paper protocol, source 5 mm as stated, Coulomb
    friction of Eq 19 literally: ``2 f m0 g`` on the absolute platform velocity.
``1s_fric_rel``
    The same with the friction on the velocity relative to the bogie (the bearings' rods
    move with the bogie).
``1s_fric_rel_vq``
    The same as ``1s_fric_rel`` with the source by the quoted peak velocities (1.462 and
    1.475 m/s at 40 and 100 Hz, 5 mm where the paper quotes none).
``steady_fric_rel``
    Relative friction by its describing function, steady state, 5 mm source.

``1s_time_integral``
    Eq 21-22 with their integrals read **over time** (a Simulink integrator on the force
    terms): the spring force is ``integral (k z + n b D^a z) dt``, ``K_t(s) = (k + n b s^a)/s``,
    ``T = K_t / (K_t + m s^2)``, characteristic equation ``m s^3 + n b s^a + k = 0``. With the
    paper's kind of rubber the rig is unstable (baseline rubber, ``a`` = 1.45: poles at
    +5.4 +- 10.2j 1/s; at ``a`` = 1 the ``s^2`` term is missing, and ``a`` = 0.5 was unstable too in
    the cases tried); with ``a`` between 1.5 and 1.95 and a large ``b`` (2038 N s^a/m, the fit's) it
    is stable, barely damped (:func:`time_integral_poles` gives the poles of any set). The reading has no steady
    state in general, so only the 1 s record from rest is computed, exactly from the rational
    (Oustaloup) state space, growing transient included (:func:`pneustudy.protocol.transient_ratio_ss`).

Readings with friction on the moving mass instead of ``m0`` coincide with these, because the
paper's moving mass *is* ``m0``.

:func:`fit_reading` fits one; :func:`compare_readings` all; :func:`save_paper` writes the best
one to ``data/params/paper.toml`` with provenance ``calibrated`` against the simulated
column, its reading and protocol recorded in ``[meta]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from .. import calibrate, linear, mechanisms, protocol
from ..calibrate import ModelSpec
from ..params import DATA_DIR, ParameterSet
from ._t2_candidates import AMPLITUDE_PRINTED, predict_linear
from ._t2_frame import table2_frame
from ._t2_protocol import append_meta, nonlinear_predictor, op_groups, predict_linear_paper_rational

__all__ = ["Reading", "READINGS", "PAPER_SET", "fit_reading", "compare_readings", "save_paper",
           "predict_reading", "time_integral_ss", "time_integral_poles", "add_readings"]

#: Name of the saved set.
PAPER_SET = "paper"
#: Rubber parameters every reading fits (E fixed at the assumed 2 MPa: only E x thickness enters).
RUBBER = ("rubber.alpha", "rubber.b", "rubber.thickness")
#: Fitting ranges of the readings (SI): the paper does not bound its own choices, so the
#: physical bounds of :data:`pneustudy.calibrate.PHYSICAL_BOUNDS`, thickness 0.05-20 mm.
BOUNDS = {"rig.friction": (0.0, 1.0)}


def _steady_fric_rel(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        T[idx] = mechanisms.relative_friction_transmissibility(p, w / (2 * math.pi), pset.rig.friction,
                                                               np.full_like(w, AMPLITUDE_PRINTED))
    return T


def time_integral_ss(p: ParameterSet, *, order: int = 5) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """State space ``(A, B, C, D)`` of the time-integral reading ``T = K_t / (K_t + m s^2)``.

    ``K_t(s) = (k + n b s^a) / s`` (module doc), ``s^a = s^floor(a) s^r`` with ``s^r`` by
    Oustaloup's filter on :data:`pneustudy.linear.DEFAULT_BAND`
    (:func:`pneustudy.fractional.oustaloup`); one moving mass ``m = rig.moving_mass``.

    Parameters
    ----------
    p : ParameterSet
        Operating point (the paper's one-mass rig).
    order : int
        Oustaloup order.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray, float)
        ``A (n, n)``, ``B (n,)``, ``C (n,)``, ``D``.
    """
    import control

    from .. import fractional, spring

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
    """Poles of the time-integral reading (rational model); some have ``Re > 0`` (module doc).

    Parameters
    ----------
    p : ParameterSet

    Returns
    -------
    numpy.ndarray
        Complex poles (1/s), the largest real part first.
    """
    lam = np.linalg.eigvals(time_integral_ss(p)[0])
    return lam[np.argsort(-lam.real)]


def _time_integral_1s(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    T = np.empty(len(rows))
    for p, idx, w in op_groups(pset, rows):
        A, B, C, D = time_integral_ss(p)
        T[idx] = protocol.transient_ratio_ss(A, B, C, D, w / (2 * math.pi))
    return T


@dataclass(frozen=True)
class Reading:
    """One reading of the paper's model: how its transmissibility is computed and what is free.

    Parameters
    ----------
    key : str
    title : str
    model : ModelSpec
    free : tuple of str
    protocol : {'steady', 'paper'}
    friction_on : str
        ``'none'``, ``'absolute'`` or ``'relative'``.
    source : str
        ``'amplitude'`` (5 mm) or ``'velocity'`` (quoted peak velocities).
    slow : bool
        Uses the nonlinear simulator (about 0.1 s per evaluation of the 11 rows).
    bounds : mapping
        Fitting ranges narrower than the physical bounds, ``{key: (lo, hi)}`` (SI).
    """

    key: str
    title: str
    model: ModelSpec
    free: tuple[str, ...]
    protocol: str
    friction_on: str
    source: str
    slow: bool = False
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)


def _readings() -> dict[str, Reading]:
    lin = ModelSpec("paper_steady", predict_linear, {}, "linearised paper model, steady state")
    fr = RUBBER + ("rig.friction",)
    return {
        "steady": Reading("steady", "linear, steady state", lin, RUBBER, "steady", "none", "amplitude"),
        "1s": Reading("1s", "linear, 1 s from rest", ModelSpec("paper_1s", predict_linear_paper_rational, {}, "linear, 1 s from rest"),
                      RUBBER, "paper", "none", "amplitude"),
        "steady_fric_rel": Reading(
            "steady_fric_rel", "relative friction (describing function), steady state, 5 mm",
            ModelSpec("paper_steady_fric_rel", _steady_fric_rel, {}, "describing function, 5 mm"), fr, "steady",
            "relative", "amplitude", bounds=BOUNDS),
        "1s_fric_abs": Reading(
            "1s_fric_abs", "nonlinear, 1 s, friction on the platform velocity (Eq 19), 5 mm",
            ModelSpec("paper_1s_fric_abs", nonlinear_predictor("absolute", "amplitude"), {}, "nonlinear, 1 s"), fr, "paper",
            "absolute", "amplitude", slow=True, bounds=BOUNDS),
        "1s_fric_rel": Reading(
            "1s_fric_rel", "nonlinear, 1 s, friction on the relative velocity, 5 mm",
            ModelSpec("paper_1s_fric_rel", nonlinear_predictor("relative", "amplitude"), {}, "nonlinear, 1 s"), fr, "paper",
            "relative", "amplitude", slow=True, bounds=BOUNDS),
        "1s_fric_rel_vq": Reading(
            "1s_fric_rel_vq", "nonlinear, 1 s, relative friction, quoted source velocities",
            ModelSpec("paper_1s_fric_rel_vq", nonlinear_predictor("relative", "velocity"), {}, "nonlinear, 1 s"), fr, "paper",
            "relative", "velocity", slow=True, bounds=BOUNDS),
        "1s_time_integral": Reading(
            "1s_time_integral", "Eq 21-22 integrated over time (unstable rig), 1 s from rest",
            ModelSpec("paper_1s_time_integral", _time_integral_1s, {}, "K_t = (k + n b s^a)/s, 1 s from rest"),
            RUBBER, "paper", "none", "amplitude"),
    }


#: The readings, by key.
READINGS: dict[str, Reading] = _readings()


def _base() -> ParameterSet:
    return calibrate.resolve_base("baseline").with_values(
        {"rig.friction": 0.0}, note="start of the reading fits")


def fit_reading(key: str, *, starts: int = 4, seed: int = 0, max_nfev: int | None = None
                ) -> calibrate.FitResult:
    """Fit one reading to Table 2's simulated column.

    Parameters
    ----------
    key : str
        Key of :data:`READINGS`.
    starts, seed : int
        Starts and their seed.
    max_nfev : int, optional
        Evaluations per start (default 2000 for linear readings, 150 for nonlinear ones).

    Returns
    -------
    pneustudy.calibrate.FitResult
    """
    if key not in READINGS:
        raise ValueError(f"reading: {key!r} is unknown; allowed: {', '.join(READINGS)}")
    r = READINGS[key]
    nfev = (150 if r.slow else 2000) if max_nfev is None else max_nfev
    base = _base()
    if "rig.friction" in r.free:
        base = base.with_values({"rig.friction": 0.05}, note="start of the reading fits")
    return calibrate.fit("sim", list(r.free), dict(r.bounds), r.model, starts=starts, seed=seed, base=base,
                         max_nfev=nfev, note=f"fitted to Table 2 simulated column (reading {key})")


def compare_readings(keys: Sequence[str] | None = None, **kw) -> tuple[pd.DataFrame, dict]:
    """Fit several readings and tabulate rows within 10 % / 20 % of the simulated column.

    Parameters
    ----------
    keys : sequence of str, optional
        Default: every reading.
    **kw
        Passed to :func:`fit_reading`.

    Returns
    -------
    (pandas.DataFrame, dict)
        One row per reading (``within_10``, ``within_20``, ``max_abs_err_pct``, ``rss``,
        ``aicc``, fitted values), sorted by ``within_10`` (more first) then AICc (lower first: a
        friction coefficient fitted to 0 does not buy a reading its extra parameter); and the
        fits by key.
    """
    keys = list(READINGS) if keys is None else list(keys)
    fits, rows = {}, []
    for k in keys:
        res = fit_reading(k, **kw)
        fits[k] = res
        rd = READINGS[k]
        rows.append({"reading": k, "title": rd.title, "protocol": rd.protocol, "friction_on": rd.friction_on,
                     "source": rd.source, "k": res.k, "within_10": res.count_within(10),
                     "within_20": res.count_within(20), "max_abs_err_pct": res.max_abs_err_pct, "rss": res.rss,
                     "aicc": res.aicc, "values": ", ".join(f"{kk}={v:.4g}" for kk, v in res.values.items())})
    df = pd.DataFrame(rows).sort_values(["within_10", "aicc"], ascending=[False, True], kind="stable")
    return df.reset_index(drop=True), fits


def save_paper(result: calibrate.FitResult, reading: str) -> object:
    """Write a reading's fit as ``data/params/paper.toml`` (provenance ``calibrated`` vs the sim column).

    Parameters
    ----------
    result : pneustudy.calibrate.FitResult
        Output of :func:`fit_reading`.
    reading : str
        Its key; recorded in ``[meta]`` with the protocol, friction and source.

    Returns
    -------
    pathlib.Path
    """
    rd = READINGS[reading]
    note = (f"fitted to Table 2's simulated column only (reading '{reading}': {rd.title}; log-ratio least squares, "
            "studies.readings)")
    pset = result.pset
    if rd.source == "amplitude":
        pset = protocol.paper_source(pset)
    result.pset = pset
    path = calibrate.save(result, PAPER_SET, note=note, description=(
        f"the paper's model (one moving mass m0, Eq 18-25), reading '{reading}' ({rd.title}), unstated rubber "
        "and friction values calibrated against Table 2's simulated column only"))
    append_meta(path, {"reading": reading, "protocol": rd.protocol, "friction_on": rd.friction_on,
                        "source": rd.source})
    return path


def predict_reading(name: str = PAPER_SET) -> pd.DataFrame:
    """Table 2 rows of a saved reading set (its model and protocol from ``[meta]``).

    Parameters
    ----------
    name : str
        A set saved by :func:`save_paper` (default ``'paper'``).

    Returns
    -------
    pandas.DataFrame
        As :func:`pneustudy.studies.table2.table2_frame`.
    """
    meta = calibrate.read_meta(name)
    key = meta.get("reading")
    if key not in READINGS:
        raise ValueError(f"set {name!r}: [meta] reading {key!r} is unknown; allowed: {', '.join(READINGS)}")
    return table2_frame(calibrate.resolve_base(name), model=READINGS[key].model)


def add_readings(keys: Sequence[str], **kw) -> pd.DataFrame:
    """Fit readings missing from :data:`STORE` and add their rows (the others are kept as stored).

    Parameters
    ----------
    keys : sequence of str
        Readings of :data:`READINGS`.
    **kw
        Passed to :func:`compare_readings` (default ``starts=4``).

    Returns
    -------
    pandas.DataFrame
        The stored table with the new rows, sorted as :func:`compare_readings` sorts.
    """
    import json

    from ..io import write_atomic

    kw.setdefault("starts", 4)
    old = pd.read_csv(STORE)
    df, fits = compare_readings(keys, **kw)
    df["model_pct"] = [json.dumps([round(float(v), 6) for v in fits[k].rows["model_pct"]]) for k in df["reading"]]
    df["starts"] = kw["starts"]
    out = pd.concat([old[~old["reading"].isin(df["reading"])], df], ignore_index=True)
    out = out.sort_values(["within_10", "aicc"], ascending=[False, True], kind="stable").reset_index(drop=True)
    write_atomic(STORE, out.to_csv(index=False, float_format="%.10g"))
    return out


#: Stored comparison of the readings (:func:`readings_table`).
STORE = DATA_DIR / "candidates" / "paper_readings.csv"


def readings_table(recompute: bool = False, *, save: bool = True, **kw) -> tuple[pd.DataFrame, str]:
    """The readings compared against the simulated column, read from :data:`STORE` or recomputed.

    With ``recompute`` every reading is fitted (minutes: the nonlinear ones run the simulator
    about 600 times each), the table stored, and the best reading saved as
    ``data/params/paper.toml`` (:func:`save_paper`) when ``save`` is true.

    Parameters
    ----------
    recompute : bool
        Refit instead of reading the stored table.
    save : bool
        With ``recompute``, write :data:`STORE` and ``paper.toml``.
    **kw
        Passed to :func:`compare_readings` (``starts``, ``seed``).

    Returns
    -------
    (pandas.DataFrame, str)
        The table (one row per reading, best first, with ``model_pct`` per row as JSON) and
        one line saying whether it was read or recomputed.
    """
    import json

    from ..io import write_atomic

    if not recompute:
        if not STORE.exists():
            raise ValueError(f"readings: no stored result {STORE}; run readings_table(recompute=True)")
        return pd.read_csv(STORE), f"readings: read from data/candidates/{STORE.name}"
    kw.setdefault("starts", 4)
    df, fits = compare_readings(**kw)
    df["model_pct"] = [json.dumps([round(float(v), 6) for v in fits[k].rows["model_pct"]]) for k in df["reading"]]
    df["starts"] = kw["starts"]
    if save:
        STORE.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(STORE, df.to_csv(index=False, float_format="%.10g"))
        best = str(df.iloc[0]["reading"])
        save_paper(fits[best], best)
    return df, f"readings: recomputed ({len(df)} readings)"
