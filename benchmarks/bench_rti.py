"""Real-time iteration vs the full NMPC at 3, 10 and 40 Hz (10 kg / 1.2 bar, 1 kHz loop).

For each actuator both controllers run the default closed-loop evaluation (noise, one-sample
delay) at each frequency (:func:`pneustudy.active.timing_table`), and the script prints, per
control step, the median and 99th percentile of the wall time (what ``pneustudy active
--timing`` reports) and of the CPU time of the controller's thread (what a dedicated
real-time core would see; on a shared machine the wall-clock tail is preemption), T of both
and the ratios. The targets of the real-time iteration: median <= 1 ms and p99 <= 2 ms per
step, T(3 Hz) within 25 % of the NMPC's.

Run: ``.venv/bin/python benchmarks/bench_rti.py [force|valve ...]`` (minutes: the NMPC is slow).
For the wall-clock tail of a real-time loop, give the RTI alone real-time priority, as a
real-time target would: ``chrt -f 10 pneustudy active --controller rti --freq 3,10,40 --mass 10
--pressure 1.2 --timing`` (measured on the shared 2-core machine at load 8: p99 0.51-0.61 ms;
at normal priority 9 ms, the scheduler's preemption).
"""

from __future__ import annotations

import sys
import warnings

import pandas as pd

from pneustudy import active


def main(actuators) -> None:
    warnings.simplefilter("ignore")
    pd.set_option("display.width", 200)
    print("per control step (ms) at 1 kHz, 10 kg / 1.2 bar; wall and thread-CPU time")
    for act in actuators:
        plant = active.make_plant(act, 10.0, 1.2)
        df = active.timing_table(plant, ["nmpc", "rti"], [3.0, 10.0, 40.0])
        print(df.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
        for f, g in df.groupby("freq_hz"):
            n, r = g.set_index("controller").loc["nmpc"], g.set_index("controller").loc["rti"]
            print(f"{act} {f:g} Hz: nmpc/rti median step {n.wall_ms_median / r.wall_ms_median:.1f}x (wall), "
                  f"{n.cpu_ms_median / r.cpu_ms_median:.1f}x (cpu); T(rti)/T(nmpc) = {r.T_pct / n.T_pct:.3f}")
        sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1:] or ["force", "valve"])
