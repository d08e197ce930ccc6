"""Write every figure (PNG + SVG) and table (CSV) of the study into one folder, with an index.

:func:`reproduce` runs simulations 1-3 and the experiments, draws Fig 9-15 and the Table 2
parity plot with :mod:`pneustudy.plotting`, and writes them with the data behind each figure
and Tables 1-2 as CSV. ``index.csv`` and ``index.md`` map every file to the paper's numbering
(``Fig 9a``, ``Table 2``, ...). Every file is written atomically (temporary file in the
folder, then rename), so an interrupted run leaves complete files or none.

``quick=True`` is the fast mode for tests: the linear model only, three eps2 values, the
frequency scan in 5 Hz steps, Fig 11 at 5, 20 and 500 Hz only, no cell values in Fig 13,
72 dpi PNGs. It writes the same files.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pandas as pd

from .. import paperdata
from ..io import write_atomic
from ..params import ParameterSet
from . import experiments as _exp
from . import simulations as _sim

__all__ = ["check_out_dir", "reproduce", "INDEX_COLUMNS", "TRACE_COLUMNS"]

#: Trace columns renamed in the CSV files so that each carries its unit, like ``vi_peak_m_s``.
TRACE_COLUMNS = {"t": "t_s", "vi": "vi_m_s", "v0": "v0_m_s"}

#: Columns of ``index.csv``.
INDEX_COLUMNS = ["paper_ref", "file", "kind", "description"]


def check_out_dir(out: str | os.PathLike) -> Path:
    """Validate (and if needed create) the output folder before any work is done.

    Parameters
    ----------
    out : path
        Folder to write into. It may exist (it must be a writable folder) or not (its parent
        must exist and be writable; it is then created).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        Naming ``--out`` and what is wrong.
    """
    if out is None or str(out).strip() == "":
        raise ValueError("--out: empty path; give a folder")
    path = Path(out)
    if path.exists():
        if not path.is_dir():
            raise ValueError(f"--out: {str(path)!r} exists and is not a folder; give a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise ValueError(f"--out: folder {str(path)!r} is not writable")
        return path
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"--out: parent folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"--out: parent folder {str(parent)!r} is not writable")
    path.mkdir()
    return path


@dataclass
class _Ctx:
    """What the writers share: the output folder, the studies, settings."""

    out: Path
    params: ParameterSet
    quick: bool
    dpi: int
    studies: dict[str, Any]
    rows: list[dict[str, str]]

    def csv(self, name: str, df: pd.DataFrame, ref: str, description: str) -> None:
        df = df.rename(columns=TRACE_COLUMNS)
        write_atomic(self.out / name, df.to_csv(index=False, float_format="%.6g", lineterminator="\n"))
        self.rows.append({"paper_ref": ref, "file": name, "kind": "table (CSV)", "description": description})

    def fig(self, stem: str, fig: Any, ref: str, description: str) -> None:
        import matplotlib.pyplot as plt

        from .. import plotting

        try:
            for ext in ("png", "svg"):
                plotting.save_figure(fig, self.out / f"{stem}.{ext}", dpi=self.dpi)
                self.rows.append({"paper_ref": ref, "file": f"{stem}.{ext}", "kind": f"figure ({ext.upper()})",
                                  "description": description})
        finally:
            plt.close(fig)


def _study(ctx: _Ctx, name: str) -> Any:
    if name not in ctx.studies:
        models = ["linear"] if ctx.quick else None
        if name == "sim1":
            eps2 = (0.3, 0.5, 0.7) if ctx.quick else _sim.EPS2_GRID
            ctx.studies[name] = _sim.sim1(ctx.params, models=models, eps2=eps2)
        elif name == "sim2":
            scan = np.arange(1.0, 101.0, 5.0) if ctx.quick else None
            traces = (5.0, 20.0, 500.0) if ctx.quick else None
            ctx.studies[name] = _sim.sim2(ctx.params, models=models, scan_freq_hz=scan, trace_freq_hz=traces)
        elif name == "sim3":
            ctx.studies[name] = _sim.sim3(ctx.params, model="linear" if ctx.quick else None)
        elif name == "experiments":
            ctx.studies[name] = _exp.experiments(ctx.params, models=models)
        else:  # pragma: no cover - programming error
            raise KeyError(name)
    return ctx.studies[name]


def _table1(ctx: _Ctx) -> None:
    t1 = paperdata.table1().copy()
    ours = []
    for key, unit in zip(t1["key"], t1["unit"]):
        si = ctx.params.get(f"geometry.{key}")
        ours.append(si * 1e3 if unit == "mm" else si)
    t1["ours"] = ours
    t1["difference"] = t1["ours"] - t1["value"]
    ctx.csv("table1.csv", t1[["key", "symbol", "description", "value", "ours", "difference", "unit", "source"]],
            "Table 1", f"Table 1 geometry: the paper's value beside parameter set {ctx.params.name!r}")


def _comparison_csv(ctx: _Ctx, s: Any, n: int) -> None:
    """``simN_vs_paper.csv``: the comparison of simulation ``n`` (study ``s``)."""
    ctx.csv(f"sim{n}_vs_paper.csv", s.comparison, f"Section 5.1, simulation {n}",
            f"the paper's quoted numbers for simulation {n} beside ours")


def _fig9_10(ctx: _Ctx) -> None:
    from .. import plotting

    s = _study(ctx, "sim1")
    ctx.fig("fig09a_velocity_eps2", plotting.fig9_traces(s["traces"]), "Fig 9a",
            "Simulation 1: source and platform velocity for each eps2 (30 kg, 20 Hz, 1.6 bar)")
    ctx.csv("fig09a_traces.csv", s["traces"], "Fig 9a", "data of Fig 9a: t_s, vi_m_s, v0_m_s per eps2")
    ctx.fig("fig10_eps2", plotting.fig10_vs_eps2(s["summary"]), "Fig 9b, Fig 10",
            "Simulation 1: peak platform velocity and T against eps2")
    ctx.csv("fig10_eps2.csv", s["summary"], "Fig 9b, Fig 10", "data of Fig 10: one row per eps2 and model")
    _comparison_csv(ctx, s, 1)


def _fig11_12(ctx: _Ctx) -> None:
    from .. import plotting

    s = _study(ctx, "sim2")
    ctx.fig("fig11_frequency_traces", plotting.fig11_traces(s["traces"]), "Fig 11a-f",
            "Simulation 2: source and platform velocity at 5, 10, 20, 50, 100, 500 Hz (last 5 periods)")
    ctx.csv("fig11_traces.csv", s["traces"], "Fig 11a-f", "data of Fig 11: t_s, vi_m_s, v0_m_s per frequency and model")
    scan = s["scan"]
    cross = {m: _sim.crossing_from_scan(d["freq_hz"], d["T_pct"]) for m, d in scan.groupby("model")}
    paper = {"crossing_hz": paperdata.quoted("sim2.effective_above"),
             "t20_pct": float(paperdata.quoted_row("sim2.t_20hz")["value"]),
             "v_plateau_m_s": paperdata.quoted("sim2.stable_velocity")}
    ctx.fig("fig12_frequency_scan", plotting.fig12_frequency(scan, crossings=cross, paper=paper), "Fig 12a-b",
            "Simulation 2: peak platform velocity and T against frequency, nonlinear and linear")
    ctx.csv("fig12_scan.csv", scan, "Fig 12a-b", "data of Fig 12: one row per frequency and model")
    _comparison_csv(ctx, s, 2)


def _fig13(ctx: _Ctx) -> None:
    from .. import plotting

    s = _study(ctx, "sim3")
    t100 = float(paperdata.quoted_row("sim3.t_100hz")["value"])
    fig = plotting.fig13_grid(s["grid"], marks=s["marks"], t100_pct=t100, annotate="none" if ctx.quick else "quoted")
    ctx.fig("fig13_grid", fig, "Fig 13a-b",
            "Simulation 3: peak platform velocity and T over frequency x payload x pressure (125 runs)")
    ctx.csv("fig13_grid.csv", s["grid"], "Fig 13a-b", "data of Fig 13: the 125 runs")
    _comparison_csv(ctx, s, 3)


def _fig14_15(ctx: _Ctx) -> None:
    from .. import plotting

    s = _study(ctx, "experiments")
    for f, num in ((40.0, 14), (100.0, 15)):
        ctx.fig(f"fig{num}_experiment_{f:g}hz",
                plotting.fig_experiment_traces(s["traces"], f, window_s=5.0 / f, paper=s["paper"]),
                f"Fig {num}a-b", f"Experiments at {f:g} Hz: simulated source and platform velocity, "
                "10 and 50 kg at 1.2 and 2 bar; dotted: the paper's peak platform velocities")
        ctx.csv(f"fig{num}_traces.csv", s["traces"][np.isclose(s["traces"]["freq_hz"], f)], f"Fig {num}a-b",
                f"data of Fig {num}: t_s, vi_m_s, v0_m_s per case")
    ctx.csv("fig14_15_peaks.csv", s["peaks"], "Fig 14-15, Section 5.2",
            "peak source/platform velocities and T of the eight cases, the paper's beside ours")


def _table2(ctx: _Ctx) -> None:
    from .. import plotting

    t2 = _exp.table2(ctx.params.name if ctx.params.name in _params_names() else ctx.params)
    note = "Table 2 regenerated by pneustudy.studies.table2 (linear model of the parameter set)"
    ctx.csv("table2.csv", t2, "Table 2", note)
    ctx.fig("table2_parity", plotting.parity(t2), "Table 2", "parity plot of Table 2: ours against the paper's")


def _params_names() -> list[str]:
    from .. import params

    return params.available()


#: The writers in the paper's order: (what, function).
WRITERS: list[tuple[str, Callable[[_Ctx], None]]] = [
    ("Table 1", _table1),
    ("Fig 9-10", _fig9_10),
    ("Fig 11-12", _fig11_12),
    ("Fig 13", _fig13),
    ("Fig 14-15", _fig14_15),
    ("Table 2", _table2),
]


def reproduce(out: str | os.PathLike, params: str | ParameterSet | None = None, *, quick: bool = False,
              progress: bool | None = None) -> pd.DataFrame:
    """Write every figure and table of the study into ``out``; return the index.

    Parameters
    ----------
    out : path
        Output folder (created if absent; see :func:`check_out_dir`).
    params : str or ParameterSet, optional
        Parameter set (default :data:`pneustudy.studies.simulations.DEFAULT_SET`).
    quick : bool
        Fast mode (see the module docstring): the same files, less in them.
    progress : bool, optional
        Show a ``tqdm`` bar on stderr; default only when stderr is a terminal.

    Returns
    -------
    DataFrame
        :data:`INDEX_COLUMNS`, one row per file written (``index.csv`` and ``index.md``
        themselves excluded); also written as ``index.csv`` and ``index.md``.
    """
    path = check_out_dir(out)
    p = _sim.load_params(params)
    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)())
    ctx = _Ctx(out=path, params=p, quick=bool(quick), dpi=72 if quick else 120, studies={}, rows=[])
    from tqdm import tqdm

    import matplotlib

    with matplotlib.rc_context({"svg.hashsalt": "pneustudy", "svg.fonttype": "none"}):
        bar = tqdm(WRITERS, desc="reproduce", unit="part", disable=not progress, file=sys.stderr, leave=False)
        for name, writer in bar:
            bar.set_postfix_str(name)
            writer(ctx)
    index = pd.DataFrame(ctx.rows, columns=INDEX_COLUMNS)
    write_atomic(path / "index.csv", index.to_csv(index=False, lineterminator="\n"))
    write_atomic(path / "index.md", _index_md(index, p, quick))
    return index


def _index_md(index: pd.DataFrame, p: ParameterSet, quick: bool) -> str:
    lines = ["# pneustudy: reproduced figures and tables", "",
             "Sun et al., *Materials* 2022, 15, 1121. Parameter set: "
             f"`{p.name}`" + (" (quick mode: linear model only, fewer eps2 values and trace frequencies, 5 Hz scan steps)" if quick else "") + ".", "",
             "| paper | file | kind | description |", "|---|---|---|---|"]
    for _, r in index.iterrows():
        lines.append(f"| {r['paper_ref']} | [{r['file']}]({r['file']}) | {r['kind']} | {r['description']} |")
    return "\n".join(lines) + "\n"
