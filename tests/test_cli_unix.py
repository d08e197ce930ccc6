"""The CLI behaves like a Unix tool: stdout, formats from suffixes, links, FIFOs, Ctrl-C, --version."""

from __future__ import annotations

import json
import os
import signal
import stat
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
    elif kind == "device":  # a copy of /dev/null: a regression must not replace the system's
        path = tmp_path / "null"
        try:
            os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        except OSError:
            pytest.skip("mknod needs root")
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
    proc = subprocess.Popen([sys.executable, "-m", "pneustudy.cli", "sweep", "--freq", "1:200:0.5", "--mass", "10:50:2.5",
                             "--pressure", "1.2:2:0.1", "--model", "nonlinear", "--yes", "--out", str(out)],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
                            start_new_session=True, preexec_fn=_foreground())
    time.sleep(5.0)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "pneustudy: interrupted"
    assert "Traceback" not in err, err
    assert list(tmp_path.iterdir()) == []


def _options():
    import argparse

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        for a in p._actions:
            if a.option_strings and not isinstance(a, argparse._HelpAction) and a.dest != "debug":
                yield name, a


def test_help_states_every_default_and_numeric_range():
    """Every option's --help says its default (or that it is required); every numeric option
    states its allowed range, e.g. [1, 100], (0, 1) or >= 1."""
    import re

    for name, a in _options():
        h = (a.help or "").lower()
        if a.nargs != 0:
            assert "default" in h or "required" in h, f"{name} {a.option_strings[0]}: no default in --help"
        if a.type in (int, float):
            assert re.search(r"[\[(]\s*-?[\d.]+(e\d+)?\s*,|>=|<=|power of two", h), \
                f"{name} {a.option_strings[0]}: no allowed range in --help: {a.help!r}"


def test_yes_help_states_the_command_limit(capsys):
    from pneustudy.commands import active

    code, out, err = run(capsys, "active", "--help")
    assert f"more than {active.MAX_FREQS} points" in out


def test_reproduce_trace_files_carry_units(tmp_path, capsys):
    import pandas as pd

    out = tmp_path / "rep"
    assert run(capsys, "reproduce", "--out", str(out), "--quick", "--no-progress")[0] == 0
    traces = sorted(out.glob("*traces*.csv"))
    assert traces
    for f in traces:
        cols = list(pd.read_csv(f, nrows=1).columns)
        assert {"t_s", "vi_m_s", "v0_m_s"} <= set(cols), (f.name, cols)
        assert not {"t", "vi", "v0"} & set(cols)


def test_unknown_controller_option_lists_the_allowed_ones():
    from pneustudy import active

    plant = active.force_plant(mass_kg=10, pressure_bar=1.2)
    with pytest.raises(ValueError, match=r"^foo: unknown option of controller 'mpc'; allowed: .*horizon"):
        active.make_controller("mpc", plant, foo=1)
    with pytest.raises(ValueError, match=r"allowed: .*\bc\b"):
        active.make_controller("skyhook", plant, gain=2)


def test_connector_wider_than_bore_refused_by_api_and_cli(tmp_path, capsys):
    from pneustudy import params

    p = params.load("baseline")
    with pytest.raises(ValueError, match=r"^geometry\.D2: .* below D1"):
        p.with_values({"geometry.D2": 0.9 * p.geometry.D1})
    f = tmp_path / "wide.toml"
    f.write_text(params.to_toml(p).replace("value = 86.0,", "value = 70.0,"))
    code, out, err = run(capsys, "transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40",
                         "--params", str(f))
    assert code == 2 and "geometry.D2" in err and "allowed" in err and err.count("\n") == 1


def _foreground(then=None):
    """A ``preexec_fn`` giving the child a terminal's default SIGINT: a suite started in the
    background of a script (``pytest ... &``) passes SIGINT on ignored, and a Ctrl-C test would
    then wait on a run that never stops; ``then`` runs after it."""

    def pre():
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        if then is not None:
            then()

    return pre


def _cli_process(argv, cwd, preexec_fn=None, **kw):
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    return subprocess.Popen([sys.executable, "-m", "pneustudy.cli", *argv], stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env, cwd=cwd, start_new_session=True,
                            preexec_fn=_foreground(preexec_fn), **kw)


def test_sigterm_during_reproduce_leaves_no_partial_folder(tmp_path):
    """SIGTERM once the folder is being written (its staging folder exists): status 143, one
    line, and neither the output folder nor the staging folder is left."""
    proc = _cli_process(["reproduce", "--quick", "--no-progress", "--out", "rep"], tmp_path)
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".rep.*")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert list(tmp_path.glob(".rep.*")), "reproduce never started writing"
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert err.strip() == "pneustudy: terminated (SIGTERM)"
    assert list(tmp_path.iterdir()) == []


def test_closed_standard_output_one_line(tmp_path):
    """``pneustudy params list >&-``: exit 2, one line, no AttributeError."""
    proc = _cli_process(["params", "list"], tmp_path, preexec_fn=lambda: os.close(1))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    assert err.count("\n") == 1 and "standard output" in err and "AttributeError" not in err


def test_chapter_timeout_is_reported_as_a_timeout(tmp_path):
    # beyond: its design and Sobol cells take tens of seconds, so a 1 s limit fails on any machine
    proc = _cli_process(["chapter", "run", "beyond", "--timeout", "1", "--out", "ch"], tmp_path)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, err
    assert err.count("\n") == 1 and "did not finish within --timeout 1 s" in err, err
    assert "KeyboardInterrupt" not in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("delay", [1.0, 6.0])
def test_ctrl_c_during_chapter_run_exits_130_one_line(tmp_path, delay):
    """Ctrl-C while the kernel starts (1 s) or runs a cell (6 s): 130, one line, no folder.

    Now and then (about 1 run in 6 at 1 s) the process, after printing its line and returning
    130, ends by the signal itself (-2 here), which a shell reports as status 130 as well."""
    proc = _cli_process(["chapter", "run", "model", "--out", "ch"], tmp_path)
    time.sleep(delay)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode in (130, -signal.SIGINT), err
    assert err.strip() == "pneustudy: interrupted", err
    assert list(tmp_path.iterdir()) == []
