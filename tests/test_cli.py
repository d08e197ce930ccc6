"""CLI: params and transmissibility commands, error handling, atomic output."""

import json
import os

import pytest

from pneustudy import cli


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_params_show_lists_every_field(capsys):
    code, out, err = run(capsys, "params", "show", "--set", "baseline")
    assert code == 0
    for key in ("geometry.L1", "rubber.alpha", "rig.friction"):
        assert key in out
    assert "calibrated" in out and "paper" in out and "assumed" in out


@pytest.mark.parametrize("argv, needle", [
    (["params", "show", "--set", "nope"], "set"),
    (["transmissibility", "--mass", "-1", "--pressure", "1.2", "--freq", "40"], "--mass"),
    (["transmissibility", "--mass", "10", "--pressure", "0.9", "--freq", "40"], "--pressure"),
    (["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "0"], "--freq"),
    (["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "100:1:1"], "--freq"),
    (["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "1:10:0"], "--freq"),
    (["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--freq-unit", "furlong"], "--freq-unit"),
    (["transmissibility", "--mass", "nan", "--pressure", "1.2", "--freq", "40"], "--mass"),
    (["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "1:1000000:0.001"], "--freq"),
    (["frobnicate"], "frobnicate"),
])
def test_bad_input_exit_2_one_line(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_out_file_atomic_and_deterministic(tmp_path, capsys):
    out = tmp_path / "t.csv"
    args = ["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "3,7,10,40,100", "--format", "csv", "--out", str(out)]
    assert cli.main(args) == 0
    first = out.read_bytes()
    assert first.decode().splitlines()[0] == "freq_hz,mass_kg,pressure_bar,model,T_pct"
    assert cli.main(args) == 0
    assert out.read_bytes() == first
    assert [p.name for p in tmp_path.iterdir()] == ["t.csv"]


def test_bad_input_leaves_existing_out_untouched(tmp_path, capsys):
    out = tmp_path / "t.json"
    out.write_text("keep")
    code = cli.main(["transmissibility", "--mass", "10", "--pressure", "0.2", "--freq", "40", "--out", str(out)])
    assert code == 2 and out.read_text() == "keep"
    missing = tmp_path / "nodir" / "x.csv"
    assert cli.main(["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--out", str(missing)]) == 2
    assert not missing.parent.exists()


def test_json_output(capsys):
    code, out, err = run(capsys, "transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--format", "json")
    assert code == 0
    rows = json.loads(out)
    assert rows[0]["model"] == "linear" and 0 < rows[0]["T_pct"] < 100


@pytest.mark.parametrize("fmt", ["csv", "json"])
def test_nonlinear_sweep_is_byte_identical_twice(tmp_path, fmt, capsys):
    args = ["sweep", "--freq", "7,40", "--mass", "10,50", "--pressure", "1.2", "--model", "nonlinear", "--format", fmt]
    a, b = tmp_path / f"a.{fmt}", tmp_path / f"b.{fmt}"
    assert cli.main(args + ["--out", str(a)]) == 0
    assert cli.main(args + ["--out", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes() and len(a.read_bytes()) > 100


@pytest.mark.parametrize("command", [None] + cli.COMMANDS)
def test_help_of_every_command(command, capsys):
    argv = ["--help"] if command is None else [command, "--help"]
    assert cli.main(argv) == 0  # main returns the status; --help never escapes as SystemExit
    out = capsys.readouterr().out
    assert "usage: pneustudy" in out
    if command in ("transmissibility", "sweep", "active"):
        assert "ABSOLUTE" in out  # --help says whether pressure is gauge or absolute


def test_atomic_write_keeps_normal_permissions(tmp_path):
    from pneustudy import io

    out = io.write_atomic(tmp_path / "x.txt", "hello\n")
    umask = os.umask(0)
    os.umask(umask)
    assert (out.stat().st_mode & 0o777) == (0o666 & ~umask)
    assert out.read_text() == "hello\n" and [p.name for p in tmp_path.iterdir()] == ["x.txt"]
    with pytest.raises(TypeError):
        io.write_atomic(tmp_path / "y.txt", 42)
    assert [p.name for p in tmp_path.iterdir()] == ["x.txt"]  # the failed write left nothing behind
