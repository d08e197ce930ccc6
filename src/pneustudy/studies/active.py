"""Active-control comparison tables: every controller on both actuators, stored in data/active.

The chapter "Towards the active spring" shows every built-in controller at 1-100 Hz on both
actuators. The optimisation-based ones (MPC, NMPC, RTI, the OCP bound) take minutes, so the
table is computed once and kept in ``data/active/comparison.csv``, with the timing of each
control step; regenerate it with::

    python -m pneustudy.studies.active            # writes data/active/comparison.csv

A unit test recomputes a sample of its rows and compares them (the runs are deterministic:
fixed noise seed); ``comparison.sha256`` records the parameter file it was computed from
(:func:`is_current`), and the chapter recomputes the table when that file has changed.
Timings are wall clock on the machine that generated the file.

The comparison runs on :data:`CONTROL_SET`, the toolbox's default set
(:data:`pneustudy.params.DEFAULT_SET`, the paper's own one-mass model). Every built-in controller
is designed from the plant it is given, so the same call with ``params=`` gives the table on any
set (minutes); the chapter shows the designs on every member of the family ``experiment``
(:mod:`pneustudy.studies.robust`), of which the default set is one.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Sequence

import numpy as np

from .. import active, actuators, params
from ._common import study_main as _study_main, study_parser as _study_parser

#: Parameter set of the stored comparison table: the default set (module doc).
CONTROL_SET = params.DEFAULT_SET
#: Controllers compared on the force actuator and on the valve (``hinf`` is force-only).
FORCE_CONTROLLERS = ("passive", "skyhook", "pid", "lqr", "hinf", "ff", "mpc", "nmpc", "rti", "ocp")
VALVE_CONTROLLERS = ("passive", "skyhook", "pid", "lqr", "ff", "mpc", "nmpc", "rti", "ocp")
#: The comparison's controllers by the actuator's family (``pneustudy.actuators.Actuator.family``).
CONTROLLERS_BY_FAMILY = {"force": FORCE_CONTROLLERS, "valve": VALVE_CONTROLLERS}
#: Frequencies of the comparison (Hz).
FREQS = (1.0, 3.0, 7.0, 10.0, 20.0, 40.0, 100.0)
#: Operating point of the comparison: payload (kg), absolute pressure (bar).
OPERATING_POINT = (10.0, 1.2)
#: Columns of the stored table.
TABLE_COLUMNS = ["actuator", "controller", "freq_hz", "T_pct", "peak_force_n", "peak_stroke_mm",
                 "peak_flow_g_s", "p_min_bar", "saturated_pct", "failures", "violations",
                 "step_ms_median", "step_ms_p99", "status"]


def data_path() -> Path:
    """Path of the stored comparison table (``data/active/comparison.csv``)."""
    return Path(params.DATA_DIR) / "active" / "comparison.csv"


def params_fingerprint(name: str = CONTROL_SET) -> str:
    """SHA-256 of the parameter-set file the stored table was computed from.

    Parameters
    ----------
    name : str
        Parameter set name (default :data:`CONTROL_SET`).
    """
    import hashlib

    return hashlib.sha256((Path(params.PARAMS_DIR) / f"{name}.toml").read_bytes()).hexdigest()


def is_current(path: str | Path | None = None) -> bool:
    """Whether the stored table was computed from the current :data:`CONTROL_SET` parameter file.

    Parameters
    ----------
    path : str or Path, optional
        The table (default :func:`data_path`); its fingerprint is in the ``.sha256`` beside it.
    """
    p = Path(path) if path is not None else data_path()
    fp = p.with_suffix(".sha256")
    return p.exists() and fp.exists() and fp.read_text().strip() == params_fingerprint()


def comparison(actuator: str, controllers: Sequence[str] | None = None, freqs: Sequence[float] = FREQS,
               *, mass_kg: float = OPERATING_POINT[0], pressure_bar: float = OPERATING_POINT[1],
               params=None, seed: int = 0, progress: bool = False):
    """Every controller designed at the operating point, evaluated at every frequency.

    Parameters
    ----------
    actuator : {'force', 'valve'}
    controllers : sequence of str, optional
        Built-in names; default ``FORCE_CONTROLLERS`` or ``VALVE_CONTROLLERS``.
    freqs : sequence of float
        Frequencies (Hz).
    mass_kg, pressure_bar : float
        Operating point (kg, bar absolute).
    params : ParameterSet or str, optional
        Parameter set of the plant (default :data:`CONTROL_SET`).
    seed : int
        Sensor-noise seed.
    progress : bool
        Print one line per controller.

    Returns
    -------
    pandas.DataFrame
        ``TABLE_COLUMNS``, one row per controller and frequency; ``step_ms_*`` is the time of
        the whole controller call per 1 ms sample (median, 99th percentile). Every point gives
        a row: one that reaches an end stop or does not settle has ``T_pct`` NaN and says so in
        ``status`` (:func:`pneustudy.active.scan_row`).
    """
    import pandas as pd

    if controllers is None:
        controllers = CONTROLLERS_BY_FAMILY[actuators.get(actuator).family]
    plant = active.make_plant(actuator, mass_kg, pressure_bar, params=CONTROL_SET if params is None else params)
    rows = []
    for name in controllers:
        t0 = time.perf_counter()
        timed = active.Timed(active.make_controller(name, plant))
        for f in freqs:
            s = active.scan_row(plant, timed, float(f), seed=seed)   # an end stop is a row, not an abort
            st = np.asarray(timed.wall) * 1e3 if len(timed.wall) else np.full(1, np.nan)
            s.update(step_ms_median=float(np.median(st)), step_ms_p99=float(np.percentile(st, 99)))
            rows.append(s)
        if progress:
            print(f"{actuator:5s} {name:8s} {time.perf_counter() - t0:6.1f} s", flush=True)
    return pd.DataFrame(rows)[TABLE_COLUMNS]


def both(*, params=None, progress: bool = False):
    """:func:`comparison` of both actuators in one table.

    Parameters
    ----------
    params : ParameterSet or str, optional
        Parameter set (default :data:`CONTROL_SET`).
    progress : bool
        Print one line per controller.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    return pd.concat([comparison("force", params=params, progress=progress),
                      comparison("valve", params=params, progress=progress)], ignore_index=True)


def regenerate(path: str | Path | None = None, *, progress: bool = True):
    """Compute both actuators' tables and write them to ``path`` (default :func:`data_path`).

    Parameters
    ----------
    path : str or Path, optional
    progress : bool

    Returns
    -------
    pandas.DataFrame
    """

    from ..io import atomic_path

    df = both(progress=progress)
    out = Path(path) if path is not None else data_path()
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        df.to_csv(tmp, index=False, float_format="%.6g")
    with atomic_path(out.with_suffix(".sha256")) as tmp:
        tmp.write_text(params_fingerprint() + "\n")
    return df


def load_comparison(path: str | Path | None = None):
    """The stored comparison table (see :func:`regenerate`).

    Parameters
    ----------
    path : str or Path, optional
        Default :func:`data_path`.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    p = Path(path) if path is not None else data_path()
    if not p.exists():
        raise FileNotFoundError(f"{p}: no stored comparison; run 'python -m pneustudy.studies.active'")
    return pd.read_csv(p)


@_study_main("pneustudy.studies.active", "[--out FILE]")
def main(argv: Sequence[str] | None = None) -> int:
    ap = _study_parser("pneustudy.studies.active", __doc__)
    ap.add_argument("--out", default=None, help="output CSV (default data/active/comparison.csv)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    df = regenerate(args.out)
    print(f"{len(df)} rows in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())


def plot_comparison(table, ax=None):
    """Transmissibility of every controller against frequency, one panel per actuator.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`comparison` rows (both actuators or one).
    ax : sequence of matplotlib Axes, optional
        One per actuator in the table.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    groups = list(table.groupby("actuator", sort=False))
    if ax is None:
        fig, ax = plt.subplots(1, len(groups), figsize=(min(5.5 * len(groups), 8.0), 4.5), sharey=True, squeeze=False)
        ax = ax[0]
    fig = ax[0].figure
    titles = {"force": "100 N force actuator", "valve": "±3 g/s valve"}
    for a, (act, g0) in zip(ax, groups):
        for name, g in g0.groupby("controller", sort=False):
            style = {"passive": dict(ls="--", color="k"), "ocp": dict(ls=":", color="grey")}.get(name, {})
            a.loglog(g.freq_hz, g.T_pct, marker="o", ms=3, label=name, lw=2.5 if name == "ff" else 1.2, **style)
        a.axhline(100, color="k", lw=0.5)
        a.set_xlabel("excitation frequency (Hz)")
        a.set_title(titles.get(act, act))
        a.grid(True, which="both", alpha=0.3)
    ax[0].set_ylabel("transmissibility T (%)")
    ax[-1].legend(ncol=2, fontsize=8)
    return fig


def plot_grid(grid, freqs=(1.0, 3.0), *, title: str = "ff designed at 10 kg / 1.2 bar", vmax: float | None = None):
    """Heat maps of T over payload x pressure, one panel per frequency.

    Parameters
    ----------
    grid : pandas.DataFrame
        :func:`pneustudy.active.robustness` rows.
    freqs : sequence of float
        Frequencies (Hz) to show.
    title : str
        Start of each panel's title.
    vmax : float, optional
        Top of the colour scale (%); default the largest T shown.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, len(freqs), figsize=(min(5 * len(freqs), 8.0), 3.6), sharey=True, squeeze=False)
    ax = ax[0]
    vmax = float(grid[grid.freq_hz.isin(freqs)].T_pct.max()) if vmax is None else vmax
    for a, f in zip(ax, freqs):
        g = grid[grid.freq_hz == f].pivot(index="mass_kg", columns="pressure_bar", values="T_pct")
        im = a.imshow(g.values, origin="lower", cmap="viridis", vmin=0, vmax=vmax, aspect="auto")
        a.set_xticks(range(g.shape[1]), [f"{v:.1f}" for v in g.columns])
        a.set_yticks(range(g.shape[0]), [f"{v:g}" for v in g.index])
        for (i, j), v in np.ndenumerate(g.values):
            a.text(j, i, f"{v:.2f}", ha="center", va="center", color="w", fontsize=8)
        a.set_xlabel("chamber pressure (bar, absolute)")
        a.set_title(f"{title}: T at {f:g} Hz (%)", fontsize=10)
    ax[0].set_ylabel("payload (kg)")
    fig.colorbar(im, ax=list(ax), label="T (%)")
    return fig


def worse_than_passive(table, margin: float = 0.5) -> dict:
    """Controllers (other than ``ocp``) more than ``margin`` points above passive at some frequency.

    A point without a T (an end stop, a run that did not settle: ``status`` not ``'ok'``)
    counts as worse than passive, whose run there gave one.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`comparison` rows.
    margin : float
        Allowance (percentage points of T).

    Returns
    -------
    dict
        ``{actuator: sorted list of controller names}``.
    """
    out = {}
    for act, g in table.groupby("actuator", sort=False):
        pas = g[g.controller == "passive"].set_index("freq_hz").T_pct
        failed = g.status != "ok" if "status" in g else g.T_pct.isna()
        bad = g[(g.T_pct > g.freq_hz.map(pas) + margin) | failed]
        out[act] = sorted(set(bad.controller) - {"ocp", "passive"})
    return out


def failed_runs(table):
    """The points of a comparison that gave no T, with their status.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`comparison` rows.

    Returns
    -------
    pandas.DataFrame
        ``actuator, controller, freq_hz, status`` of every row whose ``status`` is not ``'ok'``
        (empty when every run gave a T).
    """
    cols = ["actuator", "controller", "freq_hz", "status"]
    if "status" not in table:
        return table.iloc[0:0].reindex(columns=cols)
    return table.loc[table.status != "ok", cols].reset_index(drop=True)
