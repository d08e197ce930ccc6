"""Run the numerically sensitive tests and chapters under every OpenBLAS kernel this CPU can run.

numpy, scipy and slycot ship OpenBLAS built with DYNAMIC_ARCH: the kernel is chosen from the CPU at
start-up, and the chosen kernel changes round-off, hence which solver flags its answer as inaccurate
and the last digits of every design. ``OPENBLAS_CORETYPE`` forces a kernel; this script forces each
one the CPU supports in turn (Prescott, Sandybridge, Haswell, Zen, SkylakeX as the flags allow),
checks with threadpoolctl that the kernel asked for is the kernel that runs, and runs

- the full form (``make portability``): the active-control designs, Kalman, LQR, H-infinity, MPC,
  NMPC/RTI, code export, the stored tables and the fits, plus the ``active`` and ``own_controller``
  chapters executed as notebooks;
- the short form (``--short``, run by ``make test``): the Riccati tests and one LQR/MPC design test
  per actuator (the cases that failed on Haswell and Zen kernels before the residual-checked solver).

Any failure fails the run (exit 1). Usage: ``python tools/portability.py [--short] [--kernels K,K]``.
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

ROOT = Path(__file__).resolve().parent.parent

#: Kernel -> the CPU flags it needs (from /proc/cpuinfo).
KERNELS = {
    "Prescott": ("sse3",),
    "Nehalem": ("sse4_2",),
    "Sandybridge": ("avx",),
    "Haswell": ("avx2", "fma"),
    "Zen": ("avx2", "fma"),
    "SkylakeX": ("avx512f", "avx512bw", "avx512vl", "avx512dq"),
}
#: What OpenBLAS reports for a requested kernel. The wheels' DYNAMIC_ARCH list has no separate
#: Prescott or Zen kernels: Prescott runs the Katmai (generic SSE) kernel and Zen the Haswell one,
#: so a CPU that takes Zen (an AMD EPYC) computes what a Haswell does.
REPORTED = {"Prescott": ("Prescott", "Katmai"), "Zen": ("Zen", "Haswell")}
#: /proc/cpuinfo spells sse3 as pni.
_FLAG_ALIASES = {"sse3": "pni"}

FULL_TESTS = [
    "tests/test_riccati.py", "tests/test_active_controllers.py", "tests/test_active_export.py",
    "tests/test_active_tables.py", "tests/test_active_plants.py", "tests/test_active_ff.py",
    "tests/test_active_rti.py", "tests/test_active_assess.py", "tests/test_calibrate.py",
    "tests/test_uncertainty.py", "tests/test_linear.py",
    # a refit compared with the stored candidate (found under Sandybridge by a fresh clone's make test)
    "tests/test_selection.py::test_screen_keeps_loo_lofo_and_marks_them_stale",
]
SHORT_TESTS = [
    "tests/test_riccati.py",
    "tests/test_active_controllers.py::test_closed_loop_poles_stable",
    "tests/test_active_tables.py::test_recomputed_sample_matches",
]
CHAPTERS = ["active", "own_controller"]


def cpu_flags() -> set[str]:
    """The CPU flags of the first processor in /proc/cpuinfo (empty set when unreadable)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


def supported_kernels(flags: set[str] | None = None) -> list[str]:
    """The kernels of :data:`KERNELS` whose instructions the CPU has."""
    flags = cpu_flags() if flags is None else flags
    return [k for k, need in KERNELS.items() if all(_FLAG_ALIASES.get(f, f) in flags or f in flags for f in need)]


def kernel_env(kernel: str) -> dict[str, str]:
    """The environment that forces ``kernel`` (OPENBLAS_L2_SIZE left as the machine sets it)."""
    env = dict(os.environ)
    env["OPENBLAS_CORETYPE"] = kernel
    env["MPLBACKEND"] = "Agg"
    return env


def running_kernel(kernel: str) -> str:
    """The OpenBLAS core type numpy reports under ``OPENBLAS_CORETYPE=kernel`` (threadpoolctl)."""
    code = ("import json, numpy, threadpoolctl; "
            "print(json.dumps(sorted({i.get('architecture', '?') for i in threadpoolctl.threadpool_info() "
            "if i.get('internal_api') == 'openblas'})))")
    out = subprocess.run([sys.executable, "-c", code], env=kernel_env(kernel), capture_output=True,
                         text=True, check=True)
    return ",".join(json.loads(out.stdout))


def run(cmd: list[str], kernel: str, *, headless: bool = True) -> bool:
    """Run ``cmd`` under ``kernel``; ``headless=False`` unsets MPLBACKEND (a chapter's kernel needs inline)."""
    env = kernel_env(kernel)
    if not headless:
        env.pop("MPLBACKEND", None)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env)
    print(f"[portability] {kernel}: {' '.join(Path(c).name for c in cmd[:6])} ... exit {proc.returncode} "
          f"in {time.perf_counter() - t0:.0f} s", flush=True)
    return proc.returncode == 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--short", action="store_true", help="the short form run by make test")
    ap.add_argument("--kernels", help="comma list (default: every kernel the CPU supports)")
    args = ap.parse_args(argv)
    kernels = supported_kernels()
    if args.kernels:
        asked = [k.strip() for k in args.kernels.split(",") if k.strip()]
        unknown = [k for k in asked if k not in KERNELS]
        if unknown:
            print(f"portability: --kernels: unknown {', '.join(unknown)} (one of {', '.join(KERNELS)})",
                  file=sys.stderr)
            return 2
        kernels = [k for k in asked if k in kernels] or kernels
    if not kernels:
        print("portability: no OpenBLAS kernel of the list is supported by this CPU", file=sys.stderr)
        return 1
    print(f"[portability] kernels this CPU runs: {', '.join(kernels)}", flush=True)
    failed = []
    done: dict[str, str] = {}
    for k in kernels:
        got = running_kernel(k)
        print(f"[portability] OPENBLAS_CORETYPE={k}: OpenBLAS reports {got}", flush=True)
        if got.lower() not in [n.lower() for n in REPORTED.get(k, (k,))]:
            failed.append(f"{k}: OpenBLAS runs {got}")
            continue
        if got in done:
            print(f"[portability] {k} runs the {got} kernel, already tested as {done[got]}", flush=True)
            continue
        done[got] = k
        tests = SHORT_TESTS if args.short else FULL_TESTS
        if not run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "addopts=",
                    *tests], k):
            failed.append(f"{k}: tests")
        if not args.short:
            for ch in CHAPTERS:
                with tempfile.TemporaryDirectory() as tmp:
                    cli = str(Path(sys.executable).with_name("pneustudy"))
                    if not run([cli, "chapter", "run", ch, "--out", tmp], k, headless=False):
                        failed.append(f"{k}: chapter {ch}")
    if failed:
        print("[portability] FAILED: " + "; ".join(failed), file=sys.stderr)
        return 1
    print(f"[portability] passed under {', '.join(f'{k} ({v})' for v, k in done.items())}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
