"""The paper's own model, read every defensible way, against the paper's simulated column.

Table 2's "simulation" column is what the authors' Simulink model gave. Which model that
was, the paper does not say precisely: the printed equations admit several readings. Each
reading below is a :class:`Reading`, fitted (log-ratio least squares, :mod:`pneustudy.calibrate`)
to the **simulated** column only, freeing only what the paper leaves unstated (the rubber's
order ``a``, coefficient ``b`` and wall thickness, and the bearing friction ``f`` where the
reading has friction), with the rig exactly as printed: one moving mass, the payload
(``platform_mass = 0``, Eq 25), no mount.

The readings (``READINGS``):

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
    is stable, barely damped (``time_integral_poles`` gives the poles of any set). The reading has no steady
    state in general, so only the 1 s record from rest is computed, exactly from the rational
    (Oustaloup) state space, growing transient included (:func:`pneustudy.protocol.transient_ratio_ss`).

Readings with friction on the moving mass instead of ``m0`` coincide with these, because the
paper's moving mass *is* ``m0``.

:func:`fit_reading` fits one; :func:`compare_readings` all; :func:`readings_table` reads or
recomputes the stored comparison. The readings are entries of the one registry of the Table 2
study (group ``reading`` of ``pneustudy.studies.table2.REGISTRY``, their physics
:mod:`pneustudy.mechanisms`). The command ``pneustudy table2 --readings --recompute`` writes the
best one to ``data/params/paper.toml`` with provenance ``calibrated`` against the simulated
column, its reading and protocol recorded in ``[meta]``.
"""

from __future__ import annotations

from typing import Sequence

import pandas as pd

from .. import calibrate
from ..mechanisms import time_integral_poles, time_integral_ss  # noqa: F401 (the readings' own physics)
from ..params import DATA_DIR, ParameterSet
from .table2 import READING_RUBBER as RUBBER
from .table2 import READINGS, Candidate, table2_frame

__all__ = ["Reading", "READINGS", "PAPER_SET", "RUBBER", "BOUNDS", "fit_reading", "compare_readings",
           "recompute_readings", "predict_reading", "time_integral_ss", "time_integral_poles", "add_readings",
           "readings_table", "STORE"]

#: A reading is a candidate of the Table 2 registry (group ``reading``).
Reading = Candidate
#: Name of the saved set.
PAPER_SET = "paper"
#: Fitting ranges of the readings with friction (SI): the paper does not bound its own choices, so the
#: physical bounds of ``pneustudy.calibrate.PHYSICAL_BOUNDS``, friction coefficient 0-1.
BOUNDS = {"rig.friction": (0.0, 1.0)}


def _base() -> ParameterSet:
    return calibrate.resolve_base("baseline").with_values(
        {"rig.friction": 0.0}, note="start of the reading fits")


def fit_reading(key: str, *, starts: int = 4, seed: int = 0, max_nfev: int | None = None
                ) -> calibrate.FitResult:
    """Fit one reading to Table 2's simulated column.

    Parameters
    ----------
    key : str
        Key of ``READINGS``.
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
    base = _base().with_values(dict(r.start), note="start of the reading fits") if r.start else _base()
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


def predict_reading(name: str = PAPER_SET) -> pd.DataFrame:
    """Table 2 rows of a saved reading set (its model and protocol from ``[meta]``).

    Parameters
    ----------
    name : str
        A set saved by ``save_paper`` (default ``'paper'``).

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
    """Fit readings missing from ``STORE`` and add their rows (the others are kept as stored).

    Parameters
    ----------
    keys : sequence of str
        Readings of ``READINGS``.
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


def recompute_readings(*, save: bool = True, **kw) -> tuple[pd.DataFrame, dict[str, calibrate.FitResult]]:
    """Fit every reading (minutes: the nonlinear ones run the simulator about 600 times each) and store the table.

    Parameters
    ----------
    save : bool
        Write ``STORE`` (the parameter set of the best reading is the command's to write).
    **kw
        Passed to :func:`compare_readings` (default ``starts=4``).

    Returns
    -------
    (pandas.DataFrame, dict)
        The table (best first, ``model_pct`` per row as JSON, ``starts``) and the fits by key.
    """
    import json

    from ..io import write_atomic

    kw.setdefault("starts", 4)
    df, fits = compare_readings(**kw)
    df["model_pct"] = [json.dumps([round(float(v), 6) for v in fits[k].rows["model_pct"]]) for k in df["reading"]]
    df["starts"] = kw["starts"]
    if save:
        STORE.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(STORE, df.to_csv(index=False, float_format="%.10g"))
    return df, fits


def readings_table(recompute: bool = False, *, save: bool = True, **kw) -> tuple[pd.DataFrame, str]:
    """The readings compared against the simulated column, read from ``STORE`` or recomputed.

    Parameters
    ----------
    recompute : bool
        Refit instead of reading the stored table (:func:`recompute_readings`).
    save : bool
        With ``recompute``, write ``STORE``.
    **kw
        Passed to :func:`compare_readings` (``starts``, ``seed``).

    Returns
    -------
    (pandas.DataFrame, str)
        The table (one row per reading, best first, with ``model_pct`` per row as JSON) and
        one line saying whether it was read or recomputed.
    """
    if not recompute:
        if not STORE.exists():
            raise ValueError(f"readings: no stored result {STORE}; run readings_table(recompute=True)")
        return pd.read_csv(STORE), f"readings: read from data/candidates/{STORE.name}"
    df, _ = recompute_readings(save=save, **kw)
    return df, f"readings: recomputed ({len(df)} readings)"
