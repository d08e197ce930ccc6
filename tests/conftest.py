"""Test-session set-up: figures are drawn headless (Agg), whatever the caller's environment."""

import os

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
    """Mark the tests of :data:`SLOW_TESTS` (by file and function name) ``slow``."""
    for item in items:
        key = f"{item.path.name}::{item.originalname}"
        if key in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
