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
    for k in ("rubber.E*rubber.thickness", "rubber.alpha", "rubber.b", "gas.polytropic_index", "rig.friction",
              "rubber.h0"):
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
    from pneustudy import params

    rs, _ = sensitivity.resolve(sensitivity.load_ranges(), params.load("flanking"), strict=False)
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
    assert lines[0] == ",".join(sensitivity.COLUMNS)
    from pneustudy import params

    base = params.load(params.DEFAULT_SET)
    applied, _ = sensitivity.resolve(sensitivity.load_ranges(), base, strict=False)
    assert len(lines) == 1 + len(applied)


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


# ---- the ranges follow the set ---------------------------------------------------------------

def test_default_file_leaves_out_the_parts_a_set_lacks():
    """flanking has no mount (rig.mount_stiffness = 0): its mount ranges are left out and said
    so; two_mass_phys has one and keeps them; the frictionless paper set drops friction."""
    from pneustudy import params

    rs = sensitivity.load_ranges()
    kept, left = sensitivity.resolve(rs, params.load("flanking"), strict=False)
    keys = [r.key for r in kept]
    assert "rig.mount_stiffness" not in keys and "rig.mount_damping_ratio" not in keys
    assert any(s.startswith("rig.mount_stiffness") for s in left)
    kept2, left2 = sensitivity.resolve(rs, params.load("two_mass_phys"), strict=False)
    assert {"rig.mount_stiffness", "rig.mount_damping_ratio"} <= {r.key for r in kept2} and not left2
    kept3, _ = sensitivity.resolve(rs, params.load("paper"), strict=False)
    assert "rig.friction" not in {r.key for r in kept3}
    res = sensitivity.sobol([40.0], 10, 1.2, n=4, model="linear", progress=False)
    assert set(res.indices["parameter"]) == set(keys)


def test_user_range_for_an_absent_part_is_refused(tmp_path, capsys):
    f = tmp_path / "r.toml"
    f.write_text('[ranges]\n"rig.mount_stiffness" = { lo = 6e4, hi = 5e5, unit = "N/m", note = "x" }\n')
    with pytest.raises(ValueError, match="no compliant payload mount"):
        sensitivity.sobol([40.0], 10, 1.2, n=4, ranges=f, model="linear", progress=False)
    out = tmp_path / "s.csv"
    code = cli.main(["sensitivity", "--freq", "40", "--mass", "10", "--pressure", "1.2", "--samples", "4",
                     "--set", "flanking", "--ranges", str(f), "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "rig.mount_stiffness" in err and "Traceback" not in err
    assert not out.exists()


def test_product_range_is_sampled_as_the_product():
    """Only E x thickness enters the model: a set with thickness x 3 and E / 3 gives the same T at
    every sample (the product is sampled, E = P / thickness), and the samples span the factors
    of the set's product."""
    from pneustudy import params

    a = params.load("flanking")
    t = a.rubber.thickness
    b = a.with_values({"rubber.thickness": 3 * t, "rubber.E": a.rubber.E / 3})
    ra = sensitivity.sobol([3.0, 40.0], 10, 1.2, n=8, params=a, model="linear", progress=False)
    rb = sensitivity.sobol([3.0, 40.0], 10, 1.2, n=8, params=b, model="linear", progress=False)
    assert np.allclose(ra.T_pct, rb.T_pct, rtol=1e-10)
    j = [r.key for r in ra.ranges].index("rubber.E*rubber.thickness")
    P0 = a.rubber.E * a.rubber.thickness
    assert ra.ranges[j].lo == pytest.approx(0.5 * P0) and ra.ranges[j].hi == pytest.approx(2.0 * P0)
    assert np.all((ra.X[:, j] >= 0.5 * P0 * (1 - 1e-12)) & (ra.X[:, j] <= 2.0 * P0 * (1 + 1e-12)))


@pytest.mark.parametrize("entry, needle", [
    ('"rubber.E*rubber.thickness" = { lo = 0.5, hi = 2.0, unit = "-", note = "x" }', "relative = true"),
    ('"rubber.E*rubber.frob" = { lo = 0.5, hi = 2.0, relative = true, note = "x" }', "rubber.frob"),
    ('"rubber.b" = { lo = 0.5, hi = 2.0, unit = "N*s^a/m", relative = true, note = "x" }', "unit"),
    ('"rubber.b" = { lo = 0.0, hi = 2.0, relative = true, note = "x" }', "factors > 0"),
])
def test_bad_relative_or_product_ranges_are_refused(tmp_path, entry, needle):
    f = tmp_path / "r.toml"
    f.write_text("[ranges]\n" + entry + "\n")
    with pytest.raises(ValueError, match=needle):
        sensitivity.load_ranges(f)


def test_censor_clips_end_stops_at_the_largest_defined_T():
    T = np.array([10.0, np.nan, 30.0, 20.0, np.nan])
    st = np.array([0, 2, 1, 0, 2])
    Y, cap = sensitivity.censor(T, st)
    assert cap == 30.0 and np.array_equal(Y, [10.0, 30.0, 30.0, 20.0, 30.0])
    Y, cap = sensitivity.censor(np.full(3, np.nan), np.full(3, 2))
    assert np.isnan(cap) and np.all(np.isnan(Y))


def test_end_stops_are_flagged_and_counted_not_dropped():
    """At 3 Hz some samples of the default ranges reach the end stop on the default set: the
    frequency is analysed (finite indices), the end-stop runs are NaN in T_pct, counted in
    n_endstop, and enter the estimator at T_cap; ST_endstop ranks what drives them."""
    res = sensitivity.sobol([3.0], 10, 1.2, n=8, progress=False)
    st = res.status[:, 0]
    n_end = int((st == 2).sum())
    assert n_end > 0
    assert np.array_equal(np.isnan(res.T_pct[:, 0]), st == 2)
    df = res.indices
    assert (df["n_endstop"] == n_end).all() and (df["n_unsettled"] == int((st == 1).sum())).all()
    assert np.isfinite(df[["S1", "ST"]].to_numpy()).all() and np.isfinite(df["ST_endstop"]).all()
    assert res.T_cap[0] == pytest.approx(np.nanmax(res.T_pct[:, 0]))
    fl = res.flagged()
    assert int(fl["n_endstop"].iloc[0]) == n_end and int(fl["n_runs"].iloc[0]) == len(st)


def test_cli_family_runs_each_member(capsys, tmp_path):
    code = cli.main(["sensitivity", "--freq", "40", "--mass", "10", "--pressure", "1.2", "--samples", "4",
                     "--model", "linear", "--family", "flanking,two_mass_phys", "--format", "csv"])
    out, err = capsys.readouterr()
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == "member," + ",".join(sensitivity.COLUMNS)
    members = [ln.split(",")[0] for ln in lines[1:]]
    assert set(members) == {"flanking", "two_mass_phys"}
    mount = [ln for ln in lines[1:] if ",rig.mount_stiffness," in ln]
    assert mount and all(ln.startswith("two_mass_phys,") for ln in mount)
    o = tmp_path / "s.csv"
    assert cli.main(["sensitivity", "--freq", "40", "--mass", "10", "--pressure", "1.2", "--samples", "4",
                     "--family", "flanking,nonesuch", "--out", str(o)]) == 2
    _, err = capsys.readouterr()
    assert "nonesuch" in err and err.count("\n") == 1 and not o.exists()


def test_decay_is_the_default_and_judges_every_sample_as_the_simulator_does():
    """settle='decay' (the default) runs an unsettled sample again until the rig's slowest mode
    has decayed: on the default set at 40 Hz, where most samples are lightly damped and still
    ring after the auto-extension, no sample stays unsettled, a sample's T equals
    simulate.simulate's, and settle='flag' keeps a different (transient) T for the flagged ones."""
    from pneustudy import params, simulate

    base = params.load().operating_point(mass_kg=10, pressure_bar=1.2)
    rs, _ = sensitivity.resolve(sensitivity.load_ranges(), base, strict=False)
    X = sensitivity.sample(rs, 4)
    Tf, Sf = sensitivity.evaluate(base, rs, X, [40.0], progress=False, settle="flag")
    Td, Sd = sensitivity.evaluate(base, rs, X, [40.0], progress=False)
    assert (Sf[:, 0] == 1).any()          # the design has flagged runs: the comparison means something
    assert not (Sd[:, 0] == 1).any()
    assert np.array_equal(Sf[:, 0] == 2, Sd[:, 0] == 2)
    i = int(np.flatnonzero(Sf[:, 0] == 1)[0])
    keys = [r.field for r in rs]
    V = np.column_stack([r.field_values(X[:, j], base) for j, r in enumerate(rs)])
    pt = base.with_values(dict(zip(keys, map(float, V[i]))), note="sample")
    assert Td[i, 0] == pytest.approx(simulate.simulate(pt, 40.0, timeseries=False).summary["T_pct"], rel=1e-9)
    with pytest.raises(ValueError, match="settle"):
        sensitivity.evaluate(base, rs, X, [10.0], progress=False, settle="never")
