"""Benchmark: plain full-memory numpy reference vs pneustudy's compiled sweep.

Grids: Simulation 3 (f = 20..100 step 20 Hz x payload 10..50 step 10 kg x pressure 1.2..2.0
step 0.2 bar: 125 runs, 1 s each, longer where a run has not settled) and Fig 12's scan
(1..100 Hz, 30 kg, 1.6 bar: 100 runs, at least 20 periods each). Prints both times, the
speed-up ratio and the largest relative difference in T. The fast sweep is timed as the
median of several repeats (after one warm-up that loads the numba cache); the reference,
which takes tens of seconds, once.

Run: ``.venv/bin/python benchmarks/bench_simulate.py [--repeats N] [--skip-fig12-reference]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from pneustudy import params, simulate


def fast(freqs, masses, pressures, base, repeats):
    times = []
    df = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        df = simulate.sweep(freqs, masses, pressures, params=base, progress=False)
        times.append(time.perf_counter() - t0)
    return df, statistics.median(times), min(times)


def reference(df, base):
    t0 = time.perf_counter()
    T = []
    for row in df.itertuples():
        q = base.operating_point(mass_kg=row.mass_kg, pressure_bar=row.pressure_bar)
        s = simulate.simulate(q, row.freq_hz, method="reference", timeseries=False).summary
        T.append(s["T_pct"])
        assert s["duration_s"] == row.duration_s, "reference and fast chose different durations"
    return np.array(T), time.perf_counter() - t0


def report(name, df, t_med, t_min, T_ref, t_ref):
    print(f"{name}: {len(df)} runs, {int(df.settled.sum())} settled, "
          f"{df.duration_s.sum():.1f} s simulated")
    print(f"  pneustudy sweep (numba, 2 threads): median {t_med:.4f} s, best {t_min:.4f} s")
    if T_ref is not None:
        rel = np.abs(df["T_pct"].to_numpy() / T_ref - 1)
        print(f"  plain reference (numpy, full memory, 1 run at a time): {t_ref:.2f} s")
        print(f"  speed-up: {t_ref / t_med:.0f}x (median)")
        print(f"  largest |T_fast / T_ref - 1|: {100 * rel.max():.4f} % "
              f"(run {df.iloc[int(rel.argmax())][['freq_hz', 'mass_kg', 'pressure_bar']].tolist()})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--skip-fig12-reference", action="store_true")
    args = ap.parse_args()
    base = params.load("baseline")
    print(f"warm-up (load or compile the kernel): {simulate.warm_up():.2f} s")

    f3, m3, p3 = np.arange(20, 101, 20.0), np.arange(10, 51, 10.0), np.round(np.arange(1.2, 2.01, 0.2), 6)
    df3, med3, min3 = fast(f3, m3, p3, base, args.repeats)
    T3, t3 = reference(df3, base)
    report("Simulation 3 grid", df3, med3, min3, T3, t3)

    df12, med12, min12 = fast(np.arange(1, 101, 1.0), [30.0], [1.6], base, args.repeats)
    if args.skip_fig12_reference:
        report("Fig 12 scan", df12, med12, min12, None, None)
    else:
        T12, t12 = reference(df12, base)
        report("Fig 12 scan", df12, med12, min12, T12, t12)


if __name__ == "__main__":
    main()
