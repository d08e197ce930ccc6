"""Active control across plants: the robust controller over the family and the mismatch corners, the floor, the ff mismatch curve.

Three results of the chapter "Towards the active spring", stored in ``data/active`` because
together they take several minutes (regenerate them with ``python -m pneustudy.studies.robust``):

``robust_family.csv``
    ``robust`` (and ``ff`` for comparison), designed once on the nominal member of the
    :data:`FAMILY` family at 10 kg / 1.2 bar, run on every member and on the nominal set
    with the rubber's ``E``, ``b`` and ``alpha`` each moved by +-20 % (the corners), both
    actuators, at :data:`FREQS` (:func:`pneustudy.active.evaluate_family`).
``floor.csv``
    The VC-A floor, band by band, passive and the :data:`FLOOR_CONTROLLERS`, on every member
    (:func:`pneustudy.active.floor_table`).
``ff_mismatch.csv``
    T(3 Hz) of ``ff`` and ``robust`` designed on the nominal set and run with the rubber's
    ``E`` and ``b`` scaled together, against the relative error ``|dK/K|`` of the dynamic
    stiffness the design assumed (:func:`ff_mismatch_curve`).

A unit test recomputes sample rows of each and compares them (the runs are deterministic).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from .. import active, params
from ._common import study_main as _study_main, study_parser as _study_parser

#: The family the chapter runs on.
FAMILY = "experiment"
#: Mismatch fraction of the rubber's E, b and alpha.
MISMATCH = 0.2
#: Frequencies (Hz).
FREQS = (1.0, 3.0, 7.0, 10.0, 20.0, 40.0, 100.0)
#: Operating point: payload (kg), absolute pressure (bar).
OPERATING_POINT = (10.0, 1.2)
#: Controllers of the family table.
FAMILY_CONTROLLERS = ("robust", "ff")
#: Controllers of the floor table.
FLOOR_CONTROLLERS = ("robust", "skyhook")
#: Measuring record of the stored floor table (s): 8 s resolves the 1 Hz band with 2 bins.
FLOOR_MEASURE_S = 8.0
#: Scale factors of the rubber's E and b for the ff mismatch curve.
SCALES = (0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2)
#: Frequency of the ff mismatch curve (Hz).
CURVE_HZ = 3.0


def data_path(name: str) -> Path:
    """Path of a stored table: ``data/active/<name>.csv``.

    Parameters
    ----------
    name : {'robust_family', 'floor', 'ff_mismatch'}
    """
    if name not in ("robust_family", "floor", "ff_mismatch"):
        raise ValueError(f"name: {name!r} is unknown; allowed robust_family, floor, ff_mismatch")
    return Path(params.DATA_DIR) / "active" / f"{name}.csv"


def family_table(actuators: Sequence[str] = ("force", "valve"), controllers: Sequence[str] = FAMILY_CONTROLLERS,
                 freqs: Sequence[float] = FREQS, *, family=FAMILY, mismatch: float = MISMATCH,
                 n_jobs: int | None = None):
    """The family x mismatch table of each controller on each actuator.

    Parameters
    ----------
    actuators : sequence of {'force', 'valve'}
    controllers : sequence of str
        Built-in names.
    freqs : sequence of float
        Frequencies (Hz).
    family : optional
        See :func:`pneustudy.active.family_sets`.
    mismatch : float
        See :func:`pneustudy.active.mismatch_points`.
    n_jobs : int, optional
        Worker processes.

    Returns
    -------
    pandas.DataFrame
        ``pneustudy.active.FAMILY_COLUMNS``, both actuators.
    """
    import pandas as pd

    m, p = OPERATING_POINT
    out = []
    for act in actuators:
        plant = active.make_plant(act, m, p)
        for c in controllers:
            out.append(active.evaluate_family(plant, c, freqs, family=family, mismatch=mismatch, n_jobs=n_jobs))
    return pd.concat(out, ignore_index=True)


def floor_results(controllers: Sequence[str] = FLOOR_CONTROLLERS, *, family=FAMILY, spectrum: str = "vc-a",
                  measure: float = FLOOR_MEASURE_S, n_jobs: int | None = None):
    """The floor table of each controller (force actuator) on every member.

    Parameters
    ----------
    controllers : sequence of str
        Built-in names.
    family : optional
        See :func:`pneustudy.active.family_sets`.
    spectrum : str
        See :func:`pneustudy.active.spectrum`.
    measure : float
        Measuring record (s).
    n_jobs : int, optional
        Worker processes.

    Returns
    -------
    pandas.DataFrame
        ``pneustudy.active.FLOOR_COLUMNS``, one block per controller.
    """
    import pandas as pd

    plant = active.force_plant(*OPERATING_POINT)
    return pd.concat([active.floor_table(plant, c, spectrum, family=family, measure=measure, n_jobs=n_jobs)
                      for c in controllers], ignore_index=True)


def stiffness_error(plant, scale: float, freq_hz: float = CURVE_HZ) -> float:
    """``|dK / K|`` at ``freq_hz`` when the rubber's ``E`` and ``b`` are both scaled by ``scale``.

    ``K(jw) = k_gas + k_rubber + k_support + n b (jw)^a`` (the model the feed-forward cancels);
    the gas is not scaled.

    Parameters
    ----------
    plant : Plant
        The design plant.
    scale : float
    freq_hz : float
    """
    w = 2 * math.pi * freq_hz
    rub = plant.k_rubber + plant.n * plant.b * (1j * w) ** plant.alpha
    K = plant.k_gas + plant.k_support + rub
    return float(abs((scale - 1) * rub / K))


def ff_mismatch_curve(scales: Sequence[float] = SCALES, freq_hz: float = CURVE_HZ,
                      controllers: Sequence[str] = ("ff", "robust"), *, settle: float = active.FAMILY_SETTLE_S):
    """T at ``freq_hz`` of controllers designed on the nominal member of :data:`FAMILY`, with the rubber's ``E`` and ``b`` scaled.

    Parameters
    ----------
    scales : sequence of float
        Factors on ``rubber.E`` and ``rubber.b`` of the plant that is run (in (0, 2)).
    freq_hz : float
        Frequency (Hz).
    controllers : sequence of str
        Built-in names.
    settle : float
        Least settling time (s), as :func:`pneustudy.active.evaluate_family`.

    Returns
    -------
    pandas.DataFrame
        ``controller, scale, dK_over_K, T_pct, T_passive_pct, predicted_pct`` (``T_passive
        |dK/K|``, the residual of a feed-forward with the nominal stiffness), ``failed``.
    """
    import pandas as pd

    m, p = OPERATING_POINT
    members, nominal = active.family_sets(FAMILY)
    design = active.force_plant(m, p, params=members[nominal])   # the family's design member, as the family table
    s_def, m_def = active.default_times(freq_hz)
    st = max(s_def, settle)
    rows = []
    for sc in scales:
        if not 0 < sc < 2:
            raise ValueError(f"scales: {sc:g} is out of range; allowed (0, 2)")
        pset = design.params.with_values({"rubber.E": design.params.rubber.E * sc,
                                          "rubber.b": design.params.rubber.b * sc}, note=f"E, b x{sc:g}")
        plant = active.force_plant(m, p, params=pset)
        Tp = active.closed_loop(plant, active.make_controller("passive", design), freq_hz, settle=st,
                                duration=st + m_def).T_pct
        err = stiffness_error(design, sc, freq_hz)
        for c in controllers:
            r = active.closed_loop(plant, active.make_controller(c, design), freq_hz, settle=st, duration=st + m_def)
            rows.append(dict(controller=c, scale=float(sc), dK_over_K=err, T_pct=r.T_pct, T_passive_pct=Tp,
                             predicted_pct=Tp * err,
                             failed=bool(r.summary["violations"] or r.summary["failures"])))
    return pd.DataFrame(rows)


def load(name: str):
    """A stored table (see :func:`regenerate`).

    Parameters
    ----------
    name : {'robust_family', 'floor', 'ff_mismatch'}

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    p = data_path(name)
    if not p.exists():
        raise FileNotFoundError(f"{p}: not stored; run 'python -m pneustudy.studies.robust'")
    return pd.read_csv(p, keep_default_na=False, na_values=["nan", "NaN", ""])


def regenerate(names: Sequence[str] = ("robust_family", "floor", "ff_mismatch"), *, n_jobs: int | None = None,
               progress: bool = True) -> dict:
    """Compute the stored tables and write them to ``data/active``.

    Parameters
    ----------
    names : sequence of str
        Which tables.
    n_jobs : int, optional
        Worker processes.
    progress : bool
        Print one line per table.

    Returns
    -------
    dict
        ``{name: DataFrame}``.
    """
    from ..io import atomic_path

    make = {"robust_family": lambda: family_table(n_jobs=n_jobs), "floor": lambda: floor_results(n_jobs=n_jobs),
            "ff_mismatch": ff_mismatch_curve}
    out = {}
    for n in names:
        t0 = time.perf_counter()
        df = make[n]()
        with atomic_path(data_path(n)) as tmp:
            df.to_csv(tmp, index=False, float_format="%.6g")
        out[n] = df
        if progress:
            print(f"{n}: {len(df)} rows in {time.perf_counter() - t0:.0f} s", flush=True)
    return out


def summary(table):
    """Per controller and actuator: the worst point over the family and corners at each frequency.

    Parameters
    ----------
    table : pandas.DataFrame
        The ``robust_family`` table.

    Returns
    -------
    pandas.DataFrame
        ``actuator`` and ``pneustudy.active.WORST_COLUMNS``.
    """
    import pandas as pd

    out = []
    for act, g in table.groupby("actuator", sort=False):
        w = active.worst_case(g)
        w.insert(0, "actuator", act)
        out.append(w)
    return pd.concat(out, ignore_index=True)


def goals(table) -> dict:
    """The issue's goals checked on the ``robust_family`` table for ``robust``.

    Force: T(3 Hz) <= 5 %, T <= 10 % over 1-10 Hz, never above passive + 1 point, no
    failed run; valve: T(3 Hz) <= 10 %, never above passive + 0.5 point. Failed runs count
    as misses.

    Parameters
    ----------
    table : pandas.DataFrame

    Returns
    -------
    dict
        ``{goal: list of (member, mismatch, freq_hz, value) that miss it}``.
    """
    r = table[table["controller"] == "robust"]
    by = {name: g for name, g in r.groupby("actuator")}
    f, v = by.get("force", r.iloc[:0]), by.get("valve", r.iloc[:0])

    def miss(df, cond):
        bad = df[cond(df)]
        return [(a, b, float(c), float(d)) for a, b, c, d in
                zip(bad["member"], bad["mismatch"], bad["freq_hz"], bad["T_payload_pct"])]

    fail = lambda d: d["failed"].astype(bool)  # noqa: E731
    return {
        "force T(3 Hz) <= 5 %": miss(f, lambda d: (d["freq_hz"] == 3.0) & ((d["T_payload_pct"] > 5) | fail(d))),
        "force T <= 10 % over 1-10 Hz": miss(f, lambda d: (d["freq_hz"] <= 10) & ((d["T_payload_pct"] > 10) | fail(d))),
        "force never above passive + 1": miss(f, lambda d: d["above_passive_pt"] > 1),
        "force no failed run": miss(f, fail),
        "valve T(3 Hz) <= 10 %": miss(v, lambda d: (d["freq_hz"] == 3.0) & ((d["T_payload_pct"] > 10) | fail(d))),
        "valve never above passive + 0.5": miss(v, lambda d: d["above_passive_pt"] > 0.5),
        "valve no failed run": miss(v, fail),
    }


def plot_ff_mismatch(curve, ax=None):
    """T(3 Hz) against ``|dK/K|`` for each controller, with the ``T_passive |dK/K|`` line.

    Parameters
    ----------
    curve : pandas.DataFrame
        :func:`ff_mismatch_curve`'s table.
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    from ..plotting._common import axes_or_new

    ax = axes_or_new(ax, (6.4, 3.8))
    for c, g in curve.groupby("controller", sort=False):
        g = g.sort_values("scale")
        ax.plot(100 * g["dK_over_K"], g["T_pct"], "o-" if c == "robust" else "s--", label=c)
    g = curve[curve["controller"] == curve["controller"].iloc[0]].sort_values("dK_over_K")
    ax.plot(100 * g["dK_over_K"], g["predicted_pct"], ":", color="0.4", label=r"$T_{passive}\,|dK/K|$")
    ax.set_xlabel(r"stiffness error $|dK/K|$ at 3 Hz (%)")
    ax.set_ylabel("T(3 Hz) (%)")
    ax.legend()
    ax.grid(alpha=0.3)
    return ax


def plot_floor(table, member: str, ax=None):
    """Band velocities on the floor for one member: floor, passive and each controller, with the VC lines.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`floor_results`' table.
    member : str
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    from ..plotting._common import axes_or_new

    ax = axes_or_new(ax, (6.4, 3.8))
    g = table[table["member"] == member]
    first = g[g["controller"] == g["controller"].iloc[0]]
    ax.loglog(first["band_hz"], first["floor_um_s"], "k-", lw=2, label="floor")
    ax.loglog(first["band_hz"], first["passive_um_s"], "C0-", label="passive (friction)")
    ax.loglog(first["band_hz"], first["passive_linear_um_s"], "C0:", label="passive (no friction)")
    for i, (c, gc) in enumerate(g.groupby("controller", sort=False)):
        ax.loglog(gc["band_hz"], gc["active_um_s"], f"C{i + 1}-", label=f"{c} (friction)")
        ax.loglog(gc["band_hz"], gc["active_linear_um_s"], f"C{i + 1}:", label=f"{c} (no friction)")
    for name, lim in active.vibration_criteria().items():
        ax.axhline(lim * 1e6, color="0.7", lw=0.8)
        ax.text(1.02, lim * 1e6, name, fontsize=7, va="bottom", color="0.4")
    ax.set_xlabel("1/3-octave band centre (Hz)")
    ax.set_ylabel("RMS velocity in the band (um/s)")
    ax.set_title(member)
    ax.legend(fontsize=7, ncol=2)
    return ax


@_study_main("pneustudy.studies.robust", "[--only NAME ...] [--jobs N]")
def main(argv: Sequence[str] | None = None) -> int:
    ap = _study_parser("pneustudy.studies.robust", __doc__)
    ap.add_argument("--only", nargs="*", default=None, help="robust_family, floor and/or ff_mismatch")
    ap.add_argument("--jobs", type=int, default=None, help="worker processes")
    args = ap.parse_args(argv)
    regenerate(args.only or ("robust_family", "floor", "ff_mismatch"), n_jobs=args.jobs)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
