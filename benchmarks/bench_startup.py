"""Benchmark: start-up of a one-point linear ``pneustudy transmissibility`` against ``import numpy, pandas``.

Both are run as fresh processes, alternately, ``--repeats`` times each (default 7); the script
prints both medians and their ratio (the goal: within 2.5x). The command is the installed
``pneustudy`` entry point next to this interpreter (``.venv/bin/pneustudy``), or
``python -c "from pneustudy import cli; cli.main(...)"`` when there is none.

Run: ``.venv/bin/python benchmarks/bench_startup.py [--repeats N]``
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ARGS = ["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--model", "linear"]


def _time(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {r.stderr.strip()[-500:]}")
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    exe = Path(sys.executable).with_name("pneustudy")
    ours = [str(exe), *ARGS] if exe.exists() else [sys.executable, "-c",
                                                   f"import sys; from pneustudy import cli; sys.exit(cli.main({ARGS!r}))"]
    plain = [sys.executable, "-c", "import numpy, pandas"]
    _time(plain), _time(ours)  # warm the file cache
    t_plain, t_ours = [], []
    for _ in range(args.repeats):
        t_plain.append(_time(plain))
        t_ours.append(_time(ours))
    mp, mo = statistics.median(t_plain), statistics.median(t_ours)
    print(f"python -c 'import numpy, pandas': median {mp:.3f} s over {args.repeats} runs")
    print(f"pneustudy {' '.join(ARGS)}: median {mo:.3f} s")
    print(f"ratio: {mo / mp:.2f}x (goal <= 2.5x)")


if __name__ == "__main__":
    main()
