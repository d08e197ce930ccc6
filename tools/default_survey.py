"""Which parameter set can be the default: every command on every candidate, on the paper's grid.

    PYTHONPATH=src python tools/default_survey.py                # the table (minutes; see below)
    PYTHONPATH=src python tools/default_survey.py --sets paper   # one set
    PYTHONPATH=src python tools/default_survey.py --format csv   # machine-readable

For each candidate set (``paper``, ``flanking`` (the family member ``flanking``), ``two_mass_phys``,
``baseline`` by default) the
survey runs the ``pneustudy`` commands in-process (``pneustudy.cli.main``, exactly as the console
script does) on a coarse version of the paper's grid: payload 10, 30, 50 kg x absolute pressure
1.2, 1.6, 2.0 bar x 1-200 Hz (1, 2, 3, 5, 7, 10, 20, 40, 70, 100, 200). It counts, per set and
command, the points that

* are **flagged**: a row whose ``status`` is not ``ok`` (end stop, not settled), an ``active``
  row with ``failed`` true (a stroke or force limit reached), a ``sensitivity`` frequency with
  end-stop or unsettled runs (``n_endstop``, ``n_unsettled``), a ``design`` payload whose
  constraints fail, or a command refused with exit status 2 and its one-line message;
* fail **unflagged**: an exception, an exit status other than 0 and 2, a row with status ``ok``
  and an empty, NaN or negative T; for ``design`` an optimum worse than the paper's spring on
  the band where both meet the constraints (the optimiser returned a design it was meant to
  improve on) or a nonlinear check
  that is NaN or differs from the linear optimum by more than 25 %.

The commands and what keeps the survey cheap:

* ``transmissibility``: linear and nonlinear, protocols ``steady`` and ``paper``, each of the
  9 payload/pressure points with the 11 frequencies (the nonlinear simulator is compiled by
  numba, so the whole grid costs seconds);
* ``sweep``: the whole grid in one call, nonlinear steady, nonlinear paper and linear;
* ``active``: ``--controller passive`` and ``lqr`` (force actuator, the model-based controller
  designed on the set's linearisation), on the grid's diagonal and two off-corners
  (10/1.2, 10/2.0, 30/1.6, 50/1.2, 50/2.0 kg/bar) with the 11 frequencies: the closed loop is
  the costly command, so the other four payload/pressure points are left out;
* ``sensitivity``: 4 Sobol base samples at 30 kg, 1.6 bar and 10 and 40 Hz, the nonlinear
  simulator (a small sample: the indices are not converged, only the runs are counted);
* ``design``: one run, payloads 10, 30, 50 kg, one IPOPT start, checked by the nonlinear
  simulator.

Cost: about 35-40 s of CPU per set for ``paper``, ``two_mass_phys`` and ``baseline``; the
lightly damped ``flanking`` rig settles for minutes of simulated time per closed-loop point, so
its ``active`` rows take most of the survey (``--sets`` leaves it out). The ``seconds`` column is
wall time.

The last column, ``claims``, is the number of the paper's Fig 9-13 simulation claims the set
holds (:func:`pneustudy.studies.claims.paper_claims`), since the reproduction chapters show the
default set's curve beside those claims.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

SETS = ("paper", "flanking", "two_mass_phys", "baseline")
MASSES = (10, 30, 50)
PRESSURES = (1.2, 1.6, 2.0)
FREQS = "1,2,3,5,7,10,20,40,70,100,200"
ACTIVE_POINTS = ((10, 1.2), (10, 2.0), (30, 1.6), (50, 1.2), (50, 2.0))
DESIGN_MISMATCH = 0.25



def run(argv: list[str]) -> tuple[int, pd.DataFrame | None, str]:
    """Run ``pneustudy ARGV --format csv --out TMP`` in-process: exit status, table, stderr."""
    from pneustudy import cli

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.csv"
        err = io.StringIO()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                rc = cli.main([*argv, "--format", "csv", "--out", str(out)])
        except BaseException as exc:  # noqa: BLE001 - an escaped exception is what we count
            return -1, None, f"{type(exc).__name__}: {exc}"
        frame = pd.read_csv(out) if rc == 0 and out.exists() and out.stat().st_size else None
    return rc, frame, err.getvalue().strip()


def _finite_nonneg(x) -> bool:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return False
    return math.isfinite(v) and v >= 0


def judge_rows(frame: pd.DataFrame) -> tuple[int, int, int]:
    """(points, flagged, unflagged) of a transmissibility / sweep / active table."""
    n = len(frame)
    status = frame["status"].astype(str) if "status" in frame else pd.Series(["ok"] * n)
    failed = frame["failed"].astype(str).str.lower().eq("true") if "failed" in frame \
        else pd.Series([False] * n)
    ok = status.eq("ok").to_numpy() & ~failed.to_numpy()
    flagged = int((~ok).sum())
    bad_t = ~frame["T_pct"].map(_finite_nonneg).to_numpy()
    unflagged = int((status.eq("ok").to_numpy() & bad_t).sum())
    return n, flagged, unflagged


def judge_sensitivity(frame: pd.DataFrame) -> tuple[int, int, int, str]:
    per_f = frame.groupby("freq_hz").first()
    n = len(per_f)
    bad_runs = per_f["n_endstop"] + per_f["n_unsettled"]
    flagged = int((bad_runs > 0).sum())
    clean = per_f.index[bad_runs == 0]
    s = frame[frame["freq_hz"].isin(clean)]
    vals = s[["S1", "ST"]].apply(pd.to_numeric, errors="coerce")
    unflagged = int(s.loc[~np.isfinite(vals).all(axis=1), "freq_hz"].nunique())
    note = "; ".join(f"{f:g} Hz: {int(r)}/{int(per_f.loc[f, 'n_runs'])} runs flagged"
                     for f, r in bad_runs.items() if r > 0)
    return n, flagged, unflagged, note


def judge_design(frame: pd.DataFrame) -> tuple[int, int, int, str]:
    n = len(frame)
    ok = frame["constraints_ok"].astype(str).str.lower().eq("true")
    flagged = int((~ok).sum())
    paper_ok = frame["paper_feasible"].astype(str).str.lower().eq("true")
    # worse than the paper's spring where both meet the constraints: a design it was meant to improve on
    worse = ok & paper_ok & (frame["band_T_opt_pct"] > frame["band_T_paper_pct"])
    nl = frame["band_T_opt_nonlinear_pct"]
    nl_bad = ~nl.map(_finite_nonneg) | ((nl / frame["band_T_opt_pct"] - 1).abs() > DESIGN_MISMATCH)
    unflagged = int((worse | nl_bad).sum())
    notes = []
    for i, r in frame.iterrows():
        tag = "" if ok[i] else " constraints not met"
        if worse[i]:
            tag += " worse than the paper's spring"
        if not _finite_nonneg(r["band_T_opt_nonlinear_pct"]) or \
                abs(r["band_T_opt_nonlinear_pct"] / r["band_T_opt_pct"] - 1) > DESIGN_MISMATCH:
            tag += " nonlinear check off"
        if tag:
            notes.append(f"{r['mass_kg']:g} kg:{tag}")
    return n, flagged, unflagged, "; ".join(notes)


def survey_set(name: str, log) -> list[dict]:
    rows: list[dict] = []

    def add(command, n, flagged, unflagged, note, seconds):
        rows.append({"set": name, "command": command, "points": n, "flagged": flagged,
                     "unflagged": unflagged, "seconds": round(seconds, 1), "note": note})
        log(f"  {name:14s} {command:34s} {n:4d} points, {flagged} flagged, {unflagged} unflagged"
            f" ({seconds:.1f} s) {note}")

    def tally(command, calls, judge=judge_rows):
        t0 = time.perf_counter()
        n = flagged = unflagged = 0
        notes: list[str] = []
        for argv, label in calls:
            rc, frame, err = run(argv)
            if rc == 0 and frame is not None:
                res = judge(frame)
                n += res[0]
                flagged += res[1]
                unflagged += res[2]
                if len(res) > 3 and res[3]:
                    notes.append(res[3])
            elif rc == 2:
                flagged += 1
                n += 1
                notes.append(f"{label}: exit 2 ({err.splitlines()[-1] if err else ''})")
            else:
                unflagged += 1
                n += 1
                notes.append(f"{label}: exit {rc} ({err.splitlines()[-1] if err else ''})")
        add(command, n, flagged, unflagged, "; ".join(notes), time.perf_counter() - t0)

    points = [(m, p) for m in MASSES for p in PRESSURES]
    for model in ("linear", "nonlinear"):
        for proto in ("steady", "paper"):
            tally(f"transmissibility {model} {proto}",
                  [(["transmissibility", "--set", name, "--model", model, "--protocol", proto,
                     "--mass", str(m), "--pressure", str(p), "--freq", FREQS], f"{m}/{p}")
                   for m, p in points])
    grid = ["--mass", ",".join(map(str, MASSES)), "--pressure", ",".join(map(str, PRESSURES)),
            "--freq", FREQS]
    for model, proto in (("nonlinear", "steady"), ("nonlinear", "paper"), ("linear", "steady")):
        tally(f"sweep {model} {proto}",
              [(["sweep", "--set", name, "--model", model, "--protocol", proto, *grid], "grid")])
    for ctrl in ("passive", "lqr"):
        tally(f"active {ctrl} (5 points)",
              [(["active", "--set", name, "--controller", ctrl, "--mass", str(m),
                 "--pressure", str(p), "--freq", FREQS], f"{m}/{p}") for m, p in ACTIVE_POINTS])
    tally("sensitivity N=4, 30/1.6, 10,40 Hz",
          [(["sensitivity", "--set", name, "--mass", "30", "--pressure", "1.6", "--freq", "10,40",
             "--samples", "4"], "30/1.6")], judge_sensitivity)
    tally("design 10,30,50 kg, 1 start",
          [(["design", "--set", name, "--mass", "10,30,50", "--starts", "1"], "design")],
          judge_design)
    return rows


def claims_held(name: str) -> str:
    from pneustudy.studies.claims import paper_claims
    try:
        c = paper_claims(name)
    except Exception as exc:  # noqa: BLE001
        return f"error: {type(exc).__name__}"
    return f"{int(c['holds'].sum())}/{len(c)}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", default=",".join(SETS), help="comma-separated set names")
    ap.add_argument("--format", choices=("table", "csv"), default="table")
    ap.add_argument("--no-claims", action="store_true", help="skip the Fig 9-13 claims column")
    args = ap.parse_args(argv)
    log = (lambda s: print(s, file=sys.stderr, flush=True))
    t0, c0 = time.perf_counter(), time.process_time()
    rows: list[dict] = []
    summary: list[dict] = []
    for name in args.sets.split(","):
        r = survey_set(name, log)
        rows += r
        s = {"set": name, "points": sum(x["points"] for x in r),
             "flagged": sum(x["flagged"] for x in r), "unflagged": sum(x["unflagged"] for x in r),
             "unflagged_commands": ", ".join(x["command"] for x in r if x["unflagged"])}
        if not args.no_claims:
            s["claims"] = claims_held(name)
        summary.append(s)
    detail = pd.DataFrame(rows)
    total = pd.DataFrame(summary)
    if args.format == "csv":
        detail.to_csv(sys.stdout, index=False)
        print()
        total.to_csv(sys.stdout, index=False)
    else:
        with pd.option_context("display.width", 200, "display.max_colwidth", 90,
                               "display.max_rows", 500):
            print(detail.drop(columns="note").to_string(index=False))
            print()
            print(total.to_string(index=False))
            notes = detail[detail["note"] != ""]
            if len(notes):
                print()
                for _, r in notes.iterrows():
                    print(f"{r['set']} / {r['command']}: {r['note']}")
    log(f"survey: {time.perf_counter() - t0:.0f} s wall, {time.process_time() - c0:.0f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
