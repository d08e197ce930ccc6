"""Test-session set-up: figures are drawn headless (Agg), whatever the caller's environment.

``PNEUSTUDY_TEST_CPU=FILE`` records the CPU time of every test (set-up, call and tear-down, this
process's user+system time plus that of its finished children) and its wall time, a JSON line per test
appended to a file per xdist worker (``FILE.gw0``, ``FILE.gw1``, ...; ``FILE`` without workers);
``benchmarks/bench_suite.py --summarise FILE.*`` sums them.
"""

import json
import os
import resource
import time

os.environ["MPLBACKEND"] = "Agg"  # before any test imports matplotlib.pyplot

import matplotlib  # noqa: E402

matplotlib.use("Agg", force=True)

import pytest  # noqa: E402

#: Tests that take more than about 20 s on a quiet two-core machine (measured with --durations):
#: marked ``slow`` here, in one place, so ``pytest -m 'not slow'`` gives a quick loop; make test
#: runs them all. A name that no longer matches any test is reported (tests/test_portability.py).
SLOW_TESTS = (
    "test_crosscheck.py::test_active_plant_under_passive_control_equals_the_simulator",
    "test_selection.py::test_the_adopted_sets_candidate_refits_to_its_stored_row",
    "test_fuzz_cli.py::test_cli_fuzz",
    "test_sensitivity.py::test_dask_worker_that_dies_is_retried_and_result_unchanged",
    "test_sensitivity.py::test_dask_two_worker_local_cluster_equals_serial",
    "test_sensitivity.py::test_process_pool_equals_serial",
    "test_reproduce.py::test_reproduce_quick_writes_every_indexed_file",
    "test_cli_unix.py::test_reproduce_trace_files_carry_units",
    "test_table2.py::test_inconsistency_low_frequency_bound",
    "test_active_controllers.py::test_nmpc_40hz_few_fallbacks_no_violations",
    "test_active_export.py::test_compiled_export_matches_python",
    "test_active_controllers.py::test_hinf_unverified_shift_rejected",
)


def pytest_collection_modifyitems(config, items):
    """Mark the tests of :data:`SLOW_TESTS` ``slow``: by file, by file and function name (every
    parameter), or by file, function and parameter id."""
    for item in items:
        keys = (item.path.name, f"{item.path.name}::{item.originalname}", f"{item.path.name}::{item.name}")
        if any(k in SLOW_TESTS for k in keys):
            item.add_marker(pytest.mark.slow)



_CPU_FILE = os.environ.get("PNEUSTUDY_TEST_CPU")


def _cpu_now() -> float:
    """This process's CPU seconds plus those of its waited-for children (user + system)."""
    child = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + child.ru_utime + child.ru_stime


if _CPU_FILE:

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(item, nextitem):
        """Time one test's set-up, call and tear-down (CPU and wall) for ``PNEUSTUDY_TEST_CPU``:
        one JSON line per test, appended as it ends (a run cut short keeps what it measured)."""
        cpu0, wall0 = _cpu_now(), time.perf_counter()
        yield
        worker = os.environ.get("PYTEST_XDIST_WORKER")
        rec = {"test": item.nodeid, "cpu_s": round(_cpu_now() - cpu0, 3),
               "wall_s": round(time.perf_counter() - wall0, 3), "slow": item.get_closest_marker("slow") is not None}
        with open(f"{_CPU_FILE}.{worker}" if worker else _CPU_FILE, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(rec) + "\n")
