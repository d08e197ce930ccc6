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

#: Tests marked ``slow``, in this one place: each takes more than about 5 s of CPU on its own
#: (``benchmarks/bench_suite.py`` measures every test's CPU time), so that ``make unit``
#: (``pytest -m 'not slow'``) is a quick loop; ``make test`` runs them all. A key is a file, a
#: file and a function (every parameter) or a file, a function and a parameter id; a key that no
#: longer names a test fails tests/test_portability.py.
SLOW_TESTS = (
    # the chapters rerun with a second set (minutes)
    "test_second_set.py",
    # the active plant against the simulator, per set, each settled past its slowest mode
    "test_crosscheck.py::test_active_plant_under_passive_control_equals_the_simulator",
    "test_scan_status.py::test_evaluate_passive_equals_the_simulator[flanking]",
    # Table 2 fits and refits
    "test_selection.py::test_the_flanking_sets_candidate_refits_to_its_stored_row",
    "test_selection.py::test_a_refit_reproduces_the_stored_row",
    "test_selection.py::test_sdof_under_the_paper_protocol_reaches_the_low_rows",
    "test_selection.py::test_screen_keeps_loo_lofo_and_marks_them_stale",
    "test_selection.py::test_refit_of_the_paper_reading_reproduces_paper_toml",
    "test_table2.py::test_inconsistency_low_frequency_bound",
    "test_table2.py::test_two_mass_wide_fits_all_rows_but_is_implausible",
    # design optimisations
    "test_design.py::test_family_worst_member",
    "test_design.py::test_infeasible_names_the_constraint_and_amount",
    "test_design.py::test_no_damper_no_design_meets_the_peak",
    "test_design.py::test_the_paper_is_kept_when_nothing_beats_it",
    "test_design.py::test_cli_design_columns",
    # closed loops with MPC, NMPC, RTI, H-infinity and the feed-forward
    "test_active_controllers.py::test_nmpc_40hz_few_fallbacks_no_violations",
    "test_active_controllers.py::test_hinf_unverified_shift_rejected",
    "test_active_controllers.py::test_hinf_adopted_beats_skyhook_at_3hz",
    "test_active_controllers.py::test_hinf_poles_stable_force",
    "test_active_controllers.py::test_adopted_valve_mpc_T3",
    "test_active_controllers.py::test_valve_lqr_10s_no_limit_violations",
    "test_active_export.py::test_compiled_export_matches_python",
    "test_active_ff.py::test_force_ff_robust_full_grid",
    "test_active_ff.py::test_force_ff_meets_targets",
    "test_active_family.py::test_evaluate_family_rows_and_passive_reference",
    "test_active_ff.py::test_mpc_longer_horizon_does_not_hurt",
    "test_active_ff.py::test_valve_ff_never_loses_to_passive",
    "test_active_rti.py::test_rti_T3_within_25pct_of_nmpc",
    "test_active_rti.py::test_timing_table_columns_and_order",
    "test_active_assess.py::test_score_ranks_against_the_builtins",
    "test_active_cli.py::test_output_byte_identical_without_timing[rti]",
    "test_active_cli.py::test_timing_columns",
    "test_active_cli.py::test_columns_json",
    # whole commands and chapters in a child process
    "test_fuzz_cli.py::test_cli_fuzz",
    "test_reproduce.py::test_reproduce_quick_writes_every_indexed_file",
    "test_cli_unix.py::test_reproduce_trace_files_carry_units",
    "test_cli_unix.py::test_ctrl_c_during_chapter_run_exits_130_one_line",
    "test_chapter.py::test_rerun_sim3_with_baseline_has_figures_and_states_the_set",
    "test_check_book.py::test_browser_on_mutated_pages",
    # parallel executors (process pools, a dask cluster)
    "test_sensitivity.py::test_dask_worker_that_dies_is_retried_and_result_unchanged",
    "test_sensitivity.py::test_dask_two_worker_local_cluster_equals_serial",
    "test_sensitivity.py::test_process_pool_equals_serial",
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
