"""Benchmark: the Sobol analysis (nonlinear simulator) against a plain serial loop of ``simulate.simulate``.

Default: 1024 base samples over the ranges of ``data/sensitivity/ranges.toml`` that apply to the
default set (8 on ``flanking``: 10240 points) at 3, 10, 20, 40 and 100 Hz, 10 kg / 1.2 bar:
51 200 nonlinear runs per executor. In one run it measures

* the plain loop: ``simulate.simulate(point, f, timeseries=False)`` one run after the other, on
  ``--loop-points`` points spread evenly over the same design, at every frequency (the simulator as a
  user calls it, with its own last resort for unsettled runs), in runs per second;
* the analysis, ``sensitivity.sobol``, serial, on a process pool and on dask (``--workers``
  processes each), in runs per second; the median of ``--repeats``;

and prints the runs per second side by side (and per CPU-second for the serial ones, which
moves less with the machine's load), each executor's speed-up over the plain loop and
over the serial analysis, dask's time over the process pool's, the counts of flagged runs and
the largest difference of the indices between executors (0: every run is deterministic).
Start-up (the cluster, loading the compiled kernel in each worker) is timed apart from the
compute. ``--settle decay`` runs the analysis with the simulator's last resort too (what the
analysis did before unsettled runs were flagged), for a before/after on the same design.

Run: ``.venv/bin/python benchmarks/bench_sensitivity.py [--samples N] [--workers K] [--freq SPEC]
[--repeats R] [--skip serial,process,dask] [--loop-points M] [--set NAME] [--settle flag|decay]``;
``--samples 128`` for a quick look. Timings on a shared machine move with its load: compare the
ratios measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from pneustudy import params, sensitivity, simulate


def timed(kind, args, freqs):
    """(result, median compute seconds, start-up seconds) of the analysis on one executor."""
    t0 = time.perf_counter()
    with sensitivity.executor(kind, args.workers) as ex:
        if ex is not None:   # start-up: workers import pneustudy and load the compiled kernel
            list(ex.map(_warm, range(args.workers)))
        t_start = time.perf_counter() - t0
        times, cpus, res = [], [], None
        for _ in range(args.repeats):
            t1, c1 = time.perf_counter(), time.process_time()
            res = sensitivity.sobol(freqs, args.mass, args.pressure, args.samples, params=args.set, executor=ex,
                                    progress=True, allow_large=True, settle=args.settle)
            times.append(time.perf_counter() - t1)
            cpus.append(time.process_time() - c1)
    return res, statistics.median(times), t_start, statistics.median(cpus)


def plain_loop(args, freqs) -> tuple[float, int, float]:
    """Wall seconds, runs and CPU seconds of a serial loop of ``simulate.simulate`` over points spread over the design."""
    base = params.load(args.set).operating_point(mass_kg=args.mass, pressure_bar=args.pressure)
    rs, _ = sensitivity.resolve(sensitivity.load_ranges(), base, strict=False)
    X = sensitivity.sample(rs, args.samples, allow_large=True)
    X = X[np.unique(np.linspace(0, len(X) - 1, min(args.loop_points, len(X))).astype(int))]   # spread over the design
    pts = [base.with_values({r.field: float(r.field_values(np.array([x]), base)[0]) for r, x in zip(rs, row)})
           for row in X]
    runs = 0
    t0, c0 = time.perf_counter(), time.process_time()
    for p in pts:
        for f in freqs:
            try:
                simulate.simulate(p, f, timeseries=False)
            except Exception:   # an end stop: the loop counts the run, as the analysis does
                pass
            runs += 1
    return time.perf_counter() - t0, runs, time.process_time() - c0


def _warm(_):
    return simulate.warm_up()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1024)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--freq", default="3,10,20,40,100")
    ap.add_argument("--mass", type=float, default=10.0)
    ap.add_argument("--pressure", type=float, default=1.2)
    ap.add_argument("--set", default=params.DEFAULT_SET)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--loop-points", type=int, default=32, help="points of the plain simulate loop")
    ap.add_argument("--settle", default="decay", choices=["flag", "decay"])
    ap.add_argument("--skip", default="", help="comma-separated executors to skip (serial, process, dask, loop)")
    args = ap.parse_args()
    freqs = [float(x) for x in args.freq.split(",")]
    simulate.warm_up()
    base = params.load(args.set).operating_point(mass_kg=args.mass, pressure_bar=args.pressure)
    k = len(sensitivity.resolve(sensitivity.load_ranges(), base, strict=False)[0])
    runs = args.samples * (k + 2) * len(freqs)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"Sobol on {args.set!r}: {args.samples} base samples x ({k} parameters + 2) x {len(freqs)} frequencies = "
          f"{runs} nonlinear runs; {args.workers} workers; settle={args.settle}; median of {args.repeats}; "
          f"load average {load:.1f} on {os.cpu_count()} cores")
    skip = {s for s in args.skip.split(",") if s}
    rate_loop = cpu_loop = None
    if "loop" not in skip:
        t, n, c = plain_loop(args, freqs)
        rate_loop, cpu_loop = n / t, n / c
        print(f"  plain loop of simulate.simulate: {n} runs in {t:.2f} s ({rate_loop:7.1f} runs/s, serial; "
              f"{cpu_loop:.1f} runs per CPU-second)", flush=True)
    out = {}
    for kind in ("serial", "process", "dask"):
        if kind in skip:
            continue
        res, t, t_start, cpu = timed(kind, args, freqs)
        out[kind] = (res, t, t_start)
        line = f"  {kind:8s} compute {t:8.2f} s  ({runs / t:7.1f} runs/s)   start-up {t_start:6.2f} s"
        if rate_loop:
            line += f"   x{runs / t / rate_loop:.2f} the plain loop"
        if kind == "serial":
            line += f"   ({runs / cpu:.1f} runs per CPU-second" + (f", x{runs / cpu / cpu_loop:.2f} the loop's)"
                                                                 if cpu_loop else ")")
        print(line, flush=True)
    if "serial" in out:
        t0 = out["serial"][1]
        for kind in ("process", "dask"):
            if kind in out:
                print(f"  speed-up {kind} / serial: {t0 / out[kind][1]:.2f}x")
    if "process" in out and "dask" in out:
        print(f"  dask time / process-pool time: {out['dask'][1] / out['process'][1]:.2f} (goal <= 1.3)")
    kinds = list(out)
    if kinds:
        fl = out[kinds[0]][0].flagged()
        print("  flagged runs per frequency (end stop / unsettled of " + f"{int(fl.n_runs.iloc[0])}): "
              + ", ".join(f"{r.freq_hz:g} Hz {r.n_endstop}/{r.n_unsettled}" for r in fl.itertuples()))
    for kind in kinds[1:]:
        d = np.nanmax(np.abs(out[kind][0].indices[["S1", "ST"]].to_numpy()
                             - out[kinds[0]][0].indices[["S1", "ST"]].to_numpy()))
        print(f"  largest |index difference| {kind} vs {kinds[0]}: {d:.3g}")
    if out:
        best = min(v[1] for v in out.values())
        full = best * 1024 / args.samples
        print(f"  goal: the 1024-sample analysis in <= 60 s; best executor here {best:.1f} s"
              + ("" if args.samples == 1024 else f", {full:.0f} s scaled to 1024 samples")
              + f" ({'met' if full <= 60 else 'not met'} at load average {load:.1f})")


if __name__ == "__main__":
    main()
