"""The CLI behaves like a Unix tool: stdout, formats from suffixes, links, FIFOs, Ctrl-C, --version."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pneustudy import cli, io

T = ["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "7,40"]


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_out_dash_is_stdout(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *T, "--out", "-", "--format", "csv")
    assert code == 0 and out.startswith("freq_hz,mass_kg") and not (tmp_path / "-").exists()


@pytest.mark.parametrize("name, first", [("t.csv", "freq_hz,mass_kg,"), ("t.JSON", "["), ("t.txt", " freq_hz")])
def test_format_follows_the_suffix(tmp_path, capsys, name, first):
    out = tmp_path / name
    assert run(capsys, *T, "--out", str(out))[0] == 0
    text = out.read_text()
    assert text.startswith(first)
    if name.endswith(".csv"):
        import pandas as pd

        assert list(pd.read_csv(out).columns) == ["freq_hz", "mass_kg", "pressure_bar", "model", "T_pct"]
    if name.lower().endswith(".json"):
        assert len(json.loads(text)) == 2


def test_explicit_format_wins_over_suffix(tmp_path, capsys):
    out = tmp_path / "t.csv"
    assert run(capsys, *T, "--out", str(out), "--format", "json")[0] == 0
    assert out.read_text().startswith("[")


def test_out_through_symlink_replaces_target_keeps_link(tmp_path, capsys):
    target = tmp_path / "real.csv"
    target.write_text("old\n")
    os.chmod(target, 0o640)
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    assert run(capsys, *T, "--out", str(link))[0] == 0
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text().startswith("freq_hz,")
    assert (target.stat().st_mode & 0o777) == 0o640  # a replaced file keeps its mode
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.csv", "real.csv"]


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_non_regular_out_refused(tmp_path, capsys, kind):
    if kind == "fifo":
        path = tmp_path / "f"
        os.mkfifo(path)
    elif kind == "device":
        path = Path("/dev/null")
    else:
        path = tmp_path
    before = path.stat()
    code, out, err = run(capsys, *T, "--out", str(path))
    assert code == 2 and err.count("\n") == 1 and "--out" in err
    after = path.stat()
    assert (before.st_mode, before.st_ino) == (after.st_mode, after.st_ino)


def test_too_long_names_exit_2_one_line(tmp_path, capsys):
    for bad in [str(tmp_path / ("x" * 300 + ".csv")), "y/" * 3000 + "z.csv"]:
        code, out, err = run(capsys, *T, "--out", bad)
        assert code == 2 and err.count("\n") == 1 and "too long" in err
        code, out, err = run(capsys, "params", "show", "--params", bad)
        assert code == 2 and err.count("\n") == 1 and "--params" in err and len(err) < 300


def test_params_folder_and_fifo_said_so(tmp_path, capsys):
    code, out, err = run(capsys, "params", "show", "--params", str(tmp_path))
    assert code == 2 and "--params" in err and "folder" in err
    os.mkfifo(tmp_path / "p.toml")
    code, out, err = run(capsys, "params", "show", "--params", str(tmp_path / "p.toml"))
    assert code == 2 and "not a regular file" in err


def test_params_without_toml_suffix_is_a_file(tmp_path, capsys):
    from pneustudy import params

    f = tmp_path / "myset.txt"
    f.write_text(params.to_toml(params.load("baseline")))
    code, out, err = run(capsys, "params", "show", "--params", str(f))
    assert code == 0, err


def test_ignored_option_refused(capsys):
    code, out, err = run(capsys, "params", "list", "--set", "baseline")
    assert code == 2 and "--set" in err


def test_frequency_limit_applies_after_the_unit(capsys):
    code, out, err = run(capsys, "transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "200",
                         "--freq-unit", "kHz")
    assert code == 2 and "--freq" in err and "kHz" in err
    assert run(capsys, "transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "0.2",
               "--freq-unit", "kHz")[0] == 0


def test_bad_values_echoed_to_80_characters(capsys):
    long = "9" * 50 + "x" * 5000
    for argv in ([*T[:-1], long], ["transmissibility", "--mass", long, "--pressure", "1.2", "--freq", "40"],
                 [*T, "--format", long], ["params", "show", "--set", long]):
        code, out, err = run(capsys, *argv)
        assert code == 2 and err.count("\n") == 1
        assert max(len(w) for w in err.split()) <= 90, err


def test_api_names_become_option_names(capsys):
    code, out, err = run(capsys, "active", "--controller", "mpc", "--mass", "10", "--pressure", "1.2",
                         "--freq", "3", "--horizon", "100000")
    assert code == 2 and err.startswith("pneustudy: error: --horizon"), err


def test_version(capsys):
    from pneustudy import __version__

    code, out, err = run(capsys, "--version")
    assert code == 0 and out.strip() == f"pneustudy {__version__}"


def test_reproduce_interrupted_keeps_previous_contents(tmp_path, capsys, monkeypatch):
    from pneustudy.studies import reproduce as rep

    out = tmp_path / "rep"
    out.mkdir()
    (out / "index.csv").write_text("previous\n")

    def half(folder, *a, **k):
        (Path(folder) / "fig09a.png").write_bytes(b"x")
        raise KeyboardInterrupt

    monkeypatch.setattr(rep, "reproduce", half)
    code, o, err = run(capsys, "reproduce", "--out", str(out), "--quick")
    assert code == 130 and err.strip() == "pneustudy: interrupted"
    assert sorted(p.name for p in out.iterdir()) == ["index.csv"] and (out / "index.csv").read_text() == "previous\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_reproduce_refuses_a_foreign_folder(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    code, o, err = run(capsys, "reproduce", "--out", str(tmp_path), "--quick")
    assert code == 2 and "not empty" in err and (tmp_path / "notes.txt").read_text() == "mine"


def test_ctrl_c_exits_130_without_partial_output(tmp_path):
    """A real SIGINT to a running nonlinear sweep: status 130, one line, no file, no traceback."""
    out = tmp_path / "s.csv"
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    proc = subprocess.Popen([sys.executable, "-m", "pneustudy.cli", "sweep", "--freq", "1:200:1", "--mass", "10:50:10",
                             "--pressure", "1.2:2:0.2", "--model", "nonlinear", "--out", str(out)],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
                            start_new_session=True)
    time.sleep(5.0)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "pneustudy: interrupted"
    assert "Traceback" not in err, err
    assert list(tmp_path.iterdir()) == []
