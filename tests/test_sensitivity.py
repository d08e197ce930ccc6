"""pneustudy.sensitivity: ranges file, Sobol indices, serial == process == dask (incl. a dying worker), CLI."""

import os
import time

import numpy as np
import pytest

from pneustudy import cli, sensitivity


def test_default_ranges_have_notes_and_valid_bounds():
    rs = sensitivity.load_ranges()
    assert len(rs) >= 7
    keys = [r.key for r in rs]
    for k in ("rubber.E", "rubber.alpha", "rubber.b", "gas.polytropic_index", "rig.friction", "rubber.h0"):
        assert k in keys
    assert all(r.lo < r.hi and r.note for r in rs)


@pytest.mark.parametrize("entry, needle", [
    ('"rubber.b" = { lo = 700.0, hi = 100.0, unit = "N*s^a/m", note = "x" }', "lo = 700.0 is not below"),
    ('"rubber.frob" = { lo = 1, hi = 2, note = "x" }', "rubber.frob"),
    ('"rubber.alpha" = { lo = 0.5, hi = 2.5, unit = "-", note = "x" }', "rubber.alpha"),
    ('"rubber.alpha" = { lo = 0.5, hi = 1.5, unit = "-" }', "note"),
    ('"rubber.h0" = { lo = 10, hi = 20, unit = "furlong", note = "x" }', "unit"),
])
def test_bad_ranges_are_refused(tmp_path, entry, needle):
    f = tmp_path / "r.toml"
    f.write_text("[ranges]\n" + entry + "\n")
    with pytest.raises(ValueError, match=needle.replace("*", r"\*").replace("^", r"\^")):
        sensitivity.load_ranges(f)


def test_samples_must_be_a_power_of_two():
    rs = sensitivity.load_ranges()
    for n in (0, 3, 100, 1.5):
        with pytest.raises(ValueError, match="power of two"):
            sensitivity.sample(rs, n)
    with pytest.raises(ValueError, match="--yes"):
        sensitivity.sample(rs, 2048)
    X = sensitivity.sample(rs, 8)
    assert X.shape == (8 * (len(rs) + 2), len(rs))
    for j, r in enumerate(rs):
        assert np.all((X[:, j] >= r.lo) & (X[:, j] <= r.hi))


def test_linear_model_parameters_without_effect_have_zero_indices():
    """In the linear model neither friction nor h0 (< L2) enter T: their S1 and ST are 0 exactly,
    and the total indices of the others carry the variance."""
    res = sensitivity.sobol([3.0, 40.0], 10, 1.2, n=64, model="linear", progress=False)
    df = res.indices
    for key in ("rig.friction", "rubber.h0"):
        sub = df[df["parameter"] == key]
        assert np.allclose(sub[["S1", "ST"]].to_numpy(), 0.0, atol=1e-12)
    for f in (3.0, 40.0):
        sub = df[df["freq_hz"] == f]
        assert sub["ST"].sum() > 0.8
    assert list(df.columns) == sensitivity.COLUMNS


@pytest.fixture(scope="module")
def serial_small():
    return sensitivity.sobol([7.0, 40.0], 10, 1.2, n=8, progress=False)


def test_nonlinear_sobol_is_deterministic(serial_small):
    again = sensitivity.sobol([7.0, 40.0], 10, 1.2, n=8, progress=False)
    assert np.array_equal(again.T_pct, serial_small.T_pct)
    assert again.indices.equals(serial_small.indices)


def test_process_pool_equals_serial(serial_small):
    with sensitivity.executor("process", 2) as ex:
        res = sensitivity.sobol([7.0, 40.0], 10, 1.2, n=8, progress=False, executor=ex)
    assert np.array_equal(res.T_pct, serial_small.T_pct)


def test_dask_two_worker_local_cluster_equals_serial(serial_small):
    with sensitivity.executor("dask", 2) as ex:
        res = sensitivity.sobol([7.0, 40.0], 10, 1.2, n=8, progress=False, executor=ex)
    assert np.array_equal(res.T_pct, serial_small.T_pct)
    assert res.indices.equals(serial_small.indices)


def _die_once(marker, fn, *args):
    """Kill this worker process the first time any task runs (the marker file records it)."""
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return fn(*args)
    os.close(fd)
    os._exit(1)


class _DieOnceExecutor:
    def __init__(self, inner, marker):
        self.inner, self.marker = inner, marker

    def submit(self, fn, *args):
        return self.inner.submit(_die_once, self.marker, fn, *args)


def test_dask_worker_that_dies_is_retried_and_result_unchanged(tmp_path, serial_small):
    marker = str(tmp_path / "died")
    with sensitivity.executor("dask", 2) as ex:
        res = sensitivity.sobol([7.0, 40.0], 10, 1.2, n=8, progress=False, executor=_DieOnceExecutor(ex, marker))
    assert os.path.exists(marker)          # a worker did die
    assert np.array_equal(res.T_pct, serial_small.T_pct)


def test_cli_sensitivity_columns(capsys):
    code = cli.main(["sensitivity", "--freq", "40", "--mass", "10", "--pressure", "1.2", "--samples", "4",
                     "--model", "linear", "--format", "csv"])
    out, err = capsys.readouterr()
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == "freq_hz,parameter,S1,S1_conf,ST,ST_conf"
    assert len(lines) == 1 + len(sensitivity.load_ranges())


@pytest.mark.parametrize("argv, code, needle", [
    (["--samples", "100"], 2, "power of two"),
    (["--samples", "2048"], 2, "--yes"),
    (["--samples", "8", "--scheduler", "nonsense"], 2, "scheduler"),
    (["--samples", "8", "--executor", "process", "--scheduler", "tcp://127.0.0.1:8786"], 2, "--scheduler"),
    (["--samples", "8", "--workers", "0"], 2, "--workers"),
    (["--samples", "8", "--freq", "0"], 2, "--freq"),
])
def test_cli_sensitivity_bad_input(tmp_path, capsys, argv, code, needle):
    out = tmp_path / "s.csv"
    base = ["sensitivity", "--mass", "10", "--pressure", "1.2"]
    if "--freq" not in argv:
        base += ["--freq", "40"]
    assert cli.main(base + argv + ["--out", str(out)]) == code
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err
    assert not out.exists()


def test_cli_bad_ranges_file(tmp_path, capsys):
    f = tmp_path / "r.toml"
    f.write_text('[ranges]\n"rig.friction" = { lo = 0.01, hi = 0.002, unit = "-", note = "x" }\n')
    out = tmp_path / "s.csv"
    code = cli.main(["sensitivity", "--freq", "40", "--mass", "10", "--pressure", "1.2", "--samples", "8",
                     "--ranges", str(f), "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 2 and "rig.friction" in err and err.count("\n") == 1 and not out.exists()


def test_cli_unreachable_scheduler_exit_1_within_10_s(tmp_path, capsys):
    out = tmp_path / "s.csv"
    t0 = time.perf_counter()
    code = cli.main(["sensitivity", "--freq", "40", "--mass", "10", "--pressure", "1.2", "--samples", "8",
                     "--scheduler", "tcp://127.0.0.1:9", "--out", str(out)])
    elapsed = time.perf_counter() - t0
    _, err = capsys.readouterr()
    assert code == 1 and "scheduler" in err and err.count("\n") == 1
    assert elapsed < 10.0
    assert not out.exists()
