"""NMPC and RTI step time with each prediction model: the design plant vs the exact rig step.

``model="design"`` is the reduced design plant (RK4, 3-state Oustaloup, no friction) on a
Kalman estimate; ``model="rig"`` is the compiled plant step as a casadi expression
(:mod:`pneustudy.casadi_rig`, equal to the plant to 1e-9) on the plant's own state. For each
actuator, each controller and each model the script runs a short closed loop (10 kg / 1.2
bar, 10 Hz, horizon 12, no noise) and prints the median and 95th percentile of the wall time
per 1 kHz control step, the build time of the problem, and the ratio rig/design.

Run: ``.venv/bin/python benchmarks/bench_nmpc_models.py [--duration S] [force|valve ...]``
(about a minute for 0.05 s: the rig NMPC takes ~0.15 s a step).
"""

from __future__ import annotations

import argparse
import time
import warnings

from pneustudy import active


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("actuators", nargs="*", help="force and/or valve (default both)")
    ap.add_argument("--duration", type=float, default=0.05, help="closed-loop time per run (s), default 0.05")
    ap.add_argument("--horizon", type=int, default=12, help="samples, default 12")
    args = ap.parse_args()
    bad = [a for a in args.actuators if a not in ("force", "valve")]
    if bad:
        ap.error(f"actuators: {bad[0]!r} is not allowed; allowed force, valve")
    warnings.simplefilter("ignore")
    print("ms per 1 kHz control step (wall), 10 kg / 1.2 bar, 10 Hz, "
          f"horizon {args.horizon}, {args.duration:g} s closed loop")
    for act in args.actuators or ["force", "valve"]:
        plant = active.make_plant(act, 10.0, 1.2)
        for name in ("nmpc", "rti"):
            med = {}
            for model in ("design", "rig"):
                t0 = time.perf_counter()
                ctl = active.make_controller(name, plant, model=model, horizon=args.horizon)
                build = time.perf_counter() - t0
                res = active.closed_loop(plant, ctl, active.Sine(10.0), settle=args.duration / 2,
                                         duration=args.duration, noise=False)
                s = res.summary
                if model == "rig":
                    build += ctl._rig["build_s"]
                med[model] = s["solve_ms_median"]
                print(f"{act:5s} {name:4s} model={model:6s} median {s['solve_ms_median']:8.2f}  "
                      f"p95 {s['solve_ms_p95']:8.2f}  build {build:5.2f} s  failures {s['failures']}  "
                      f"T {s['T_pct']:.2f} %", flush=True)
            print(f"{act:5s} {name:4s} rig/design median step: {med['rig'] / med['design']:.0f}x", flush=True)


if __name__ == "__main__":
    main()
