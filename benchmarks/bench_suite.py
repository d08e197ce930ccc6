"""Benchmark: wall and CPU time of the unit suite, per test, as ``make unit`` runs it.

Runs ``pytest -n WORKERS -m MARKS`` (default: the fast suite, ``-m 'not slow'`` on two workers)
with ``PNEUSTUDY_TEST_CPU`` set, so that tests/conftest.py records every test's CPU time (this
process's and its children's, user + system) and wall time, a JSON line per test in a file per
worker; then prints
the suite's wall time, the CPU of the fast and the slow tests, each worker's share and the
heaviest tests. The wall time means something only on a quiet machine (nothing else running);
the CPU times hold under load too. The goal: the fast suite within 200 s on two cores.

Run: ``.venv/bin/python benchmarks/bench_suite.py [--marks EXPR] [--workers N] [--top N] [TESTS...]``;
``--all`` runs every test (slow ones too); ``--summarise FILE...`` only sums files written
before (``PNEUSTUDY_TEST_CPU=FILE pytest ...`` writes ``FILE.gw0``, ``FILE.gw1``, ...).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load(files: list[str]) -> dict[str, dict]:
    """Test id -> ``{"cpu_s", "wall_s", "slow", "worker"}`` from the per-worker files (JSON lines)."""
    out: dict[str, dict] = {}
    for f in files:
        suffix = Path(f).suffix.lstrip(".")
        worker = suffix if suffix.startswith("gw") else "main"
        for line in Path(f).read_text(encoding="utf-8").splitlines():
            if line.strip():
                rec = json.loads(line)
                out[rec.pop("test")] = dict(rec, worker=worker)
    return out


def summary(times: dict[str, dict], top: int = 25) -> str:
    """The totals (fast, slow, per worker) and the ``top`` heaviest tests by CPU, as text."""
    fast = sum(r["cpu_s"] for r in times.values() if not r["slow"])
    slow = sum(r["cpu_s"] for r in times.values() if r["slow"])
    lines = [f"{len(times)} tests: CPU {fast + slow:.1f} s = fast {fast:.1f} s + slow {slow:.1f} s"]
    workers = sorted({r["worker"] for r in times.values()})
    for w in workers:
        mine = [r for r in times.values() if r["worker"] == w]
        lines.append(f"  worker {w}: {len(mine)} tests, CPU {sum(r['cpu_s'] for r in mine):.1f} s, "
                     f"wall in tests {sum(r['wall_s'] for r in mine):.1f} s")
    lines.append(f"heaviest {top} by CPU (s):")
    for test, r in sorted(times.items(), key=lambda kv: -kv[1]["cpu_s"])[:top]:
        lines.append(f"  {r['cpu_s']:8.1f} {r['wall_s']:8.1f} wall {'slow' if r['slow'] else '    '}  {test}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--marks", default="not slow", help="pytest -m expression (default: 'not slow')")
    ap.add_argument("--all", action="store_true", help="every test, the slow ones too")
    ap.add_argument("--workers", type=int, default=2, help="pytest-xdist workers (default 2)")
    ap.add_argument("--top", type=int, default=25, help="heaviest tests listed (default 25)")
    ap.add_argument("--summarise", nargs="+", metavar="FILE", help="only sum these per-worker files")
    ap.add_argument("tests", nargs="*", help="test files or ids to run (default: the whole suite, tests/)")
    args = ap.parse_args(argv)
    if args.summarise:
        print(summary(load(args.summarise), args.top))
        return 0
    with tempfile.TemporaryDirectory(prefix="bench-suite-") as tmp:
        base = str(Path(tmp) / "cpu.json")
        env = dict(os.environ, PNEUSTUDY_TEST_CPU=base, MPLBACKEND="Agg")
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
        cmd += ["-n", str(args.workers)] if args.workers > 0 else []
        cmd += [] if args.all else ["-m", args.marks]
        cmd += args.tests
        t0 = time.perf_counter()
        rc = subprocess.run(cmd, cwd=ROOT, env=env).returncode
        wall = time.perf_counter() - t0
        files = sorted(str(p) for p in Path(tmp).glob("cpu.json*"))
        print(f"\n{' '.join(cmd[1:])}: wall {wall:.1f} s, exit status {rc}")
        if files:
            print(summary(load(files), args.top))
    return rc


if __name__ == "__main__":
    sys.exit(main())
