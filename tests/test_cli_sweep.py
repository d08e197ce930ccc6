"""CLI: ``pneustudy sweep`` and ``pneustudy transmissibility --model nonlinear``."""

import io

import pandas as pd
import pytest

from pneustudy import cli, simulate


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_sweep_csv_columns_and_timing(capsys):
    code, out, err = run(capsys, "sweep", "--freq", "20,100", "--mass", "10,50", "--pressure", "1.2",
                         "--format", "csv", "--timing")
    assert code == 0
    df = pd.read_csv(io.StringIO(out))
    assert list(df.columns) == simulate.SWEEP_COLUMNS
    assert len(df) == 4 and (df.model == "nonlinear").all()
    last = err.strip().splitlines()[-1]
    assert last.startswith("sweep: 4 runs in ") and last.endswith(" s")


def test_sweep_linear_and_eps2(capsys):
    code, out, _ = run(capsys, "sweep", "--freq", "40", "--mass", "10", "--pressure", "1.2",
                       "--eps2", "0.4,0.5", "--model", "linear", "--format", "json")
    assert code == 0 and '"eps2": 0.4' in out and '"model": "linear"' in out


def test_transmissibility_nonlinear_close_to_linear(capsys):
    args = ["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40,100", "--format", "csv"]
    code, out_nl, _ = run(capsys, *args, "--model", "nonlinear")
    assert code == 0
    code, out_l, _ = run(capsys, *args)
    nl, lin = pd.read_csv(io.StringIO(out_nl)), pd.read_csv(io.StringIO(out_l))
    assert list(nl.columns) == list(lin.columns) + ["status"] and (nl.status == "ok").all()
    assert (abs(nl.T_pct / lin.T_pct - 1) < 0.02).all()


@pytest.mark.parametrize("argv, needle", [
    (["sweep", "--freq", "", "--mass", "10", "--pressure", "1.2"], "--freq"),
    (["sweep", "--freq", "40", "--mass", "-1", "--pressure", "1.2"], "--mass"),
    (["sweep", "--freq", "40", "--mass", "10", "--pressure", "0.5"], "--pressure"),
    (["sweep", "--freq", "40", "--mass", "10", "--pressure", "1.2", "--eps2", "1.5"], "--eps2"),
    (["sweep", "--freq", "40", "--mass", "10", "--pressure", "1.2", "--model", "magic"], "--model"),
])
def test_bad_input_exit_2_and_no_out_file(tmp_path, capsys, argv, needle):
    out = tmp_path / "o.csv"
    code, _, err = run(capsys, *argv, "--out", str(out))
    assert code == 2
    assert err.count("\n") == 1 and needle in err
    assert not out.exists()


def test_out_written_atomically(tmp_path, capsys):
    out = tmp_path / "grid.csv"
    code, stdout, _ = run(capsys, "sweep", "--freq", "40", "--mass", "10", "--pressure", "1.2,2",
                          "--format", "csv", "--out", str(out))
    assert code == 0 and stdout == ""
    assert len(pd.read_csv(out)) == 2
    assert [p.name for p in tmp_path.iterdir()] == ["grid.csv"]
