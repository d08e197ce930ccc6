"""Benchmark: the same Sobol analysis (nonlinear simulator) serial, on a process pool and on dask.

Default: 1024 base samples over the parameters of ``data/sensitivity/ranges.toml`` (8: 10240
points) at 3, 10, 20, 40 and 100 Hz, 10 kg / 1.2 bar on the adopted set: 51 200 nonlinear runs
per executor. Prints the three times side by side, the runs per second, the speed-up of each
parallel executor over the serial baseline measured in the same run, and the largest
difference of the indices between executors (0: every run is deterministic). Start-up (the
cluster, loading the compiled kernel in each worker) is timed separately from the compute.

Run: ``.venv/bin/python benchmarks/bench_sensitivity.py [--samples N] [--workers K] [--freq SPEC]
[--repeats R] [--skip serial,process,dask]``; ``--samples 128`` for a quick look.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from pneustudy import sensitivity, simulate


def timed(kind, args, freqs):
    t0 = time.perf_counter()
    with sensitivity.executor(kind, args.workers) as ex:
        if ex is not None:   # start-up: workers import pneustudy and load the compiled kernel
            list(ex.map(_warm, range(args.workers)))
        t_start = time.perf_counter() - t0
        times, res = [], None
        for _ in range(args.repeats):
            t1 = time.perf_counter()
            res = sensitivity.sobol(freqs, args.mass, args.pressure, args.samples, executor=ex, progress=True,
                                    allow_large=True)
            times.append(time.perf_counter() - t1)
    return res, statistics.median(times), t_start


def _warm(_):
    return simulate.warm_up()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1024)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--freq", default="3,10,20,40,100")
    ap.add_argument("--mass", type=float, default=10.0)
    ap.add_argument("--pressure", type=float, default=1.2)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--skip", default="", help="comma-separated executors to skip")
    args = ap.parse_args()
    freqs = [float(x) for x in args.freq.split(",")]
    simulate.warm_up()
    k = len(sensitivity.load_ranges())
    runs = args.samples * (k + 2) * len(freqs)
    print(f"Sobol: {args.samples} base samples x ({k} parameters + 2) x {len(freqs)} frequencies = {runs} "
          f"nonlinear runs; {args.workers} workers; median of {args.repeats}")
    skip = {s for s in args.skip.split(",") if s}
    out = {}
    for kind in ("serial", "process", "dask"):
        if kind in skip:
            continue
        res, t, t_start = timed(kind, args, freqs)
        out[kind] = (res, t, t_start)
        print(f"  {kind:8s} compute {t:8.2f} s  ({runs / t:7.0f} runs/s)   start-up {t_start:6.2f} s", flush=True)
    if "serial" in out:
        t0 = out["serial"][1]
        for kind in ("process", "dask"):
            if kind in out:
                print(f"  speed-up {kind} / serial: {t0 / out[kind][1]:.2f}x")
    kinds = list(out)
    for kind in kinds[1:]:
        d = np.nanmax(np.abs(out[kind][0].indices[["S1", "ST"]].to_numpy()
                             - out[kinds[0]][0].indices[["S1", "ST"]].to_numpy()))
        print(f"  largest |index difference| {kind} vs {kinds[0]}: {d:.3g}")
    best = min(v[1] for v in out.values())
    full = best * 1024 / args.samples
    print(f"  goal: the 1024-sample analysis in <= 60 s; best executor here {best:.1f} s"
          + ("" if args.samples == 1024 else f", {full:.0f} s scaled to 1024 samples")
          + f" ({'met' if full <= 60 else 'not met'}; timings on a shared machine are under load)")


if __name__ == "__main__":
    main()
