"""Bad input across the CLI and the parameter loader (issue 6, item 1).

Each case must give exit status 2, exactly one line on stderr that names the offending option
or field, no traceback, and leave ``--out`` untouched: not created when it did not exist, not
truncated when it did.
"""

from __future__ import annotations

import os
import stat

import pytest

from pneustudy import cli, params

OK_T = ["transmissibility", "--mass", "10", "--pressure", "1.2", "--freq", "40"]
OK_S = ["sweep", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--model", "linear"]


def _swap(argv, option, value):
    out = list(argv)
    out[out.index(option) + 1] = value
    return out


CASES: list[tuple[list[str], str]] = [
    # transmissibility: mass, pressure, frequency, units, ranges
    (_swap(OK_T, "--mass", "-1"), "--mass"),
    (_swap(OK_T, "--mass", "0"), "--mass"),
    (_swap(OK_T, "--mass", "nan"), "--mass"),
    (_swap(OK_T, "--mass", "inf"), "--mass"),
    (_swap(OK_T, "--mass", "ten"), "--mass"),
    (_swap(OK_T, "--mass", "5000"), "--mass"),
    (_swap(OK_T, "--pressure", "0.9"), "--pressure"),
    (_swap(OK_T, "--pressure", "1.0"), "--pressure"),
    (_swap(OK_T, "--pressure", "-2"), "--pressure"),
    (_swap(OK_T, "--pressure", "nan"), "--pressure"),
    (_swap(OK_T, "--pressure", "100"), "--pressure"),
    (_swap(OK_T, "--freq", "0"), "--freq"),
    (_swap(OK_T, "--freq", "-5"), "--freq"),
    (_swap(OK_T, "--freq", "nan"), "--freq"),
    (_swap(OK_T, "--freq", "100:1:1"), "--freq"),
    (_swap(OK_T, "--freq", "1:10:0"), "--freq"),
    (_swap(OK_T, "--freq", "1:10:-1"), "--freq"),
    (_swap(OK_T, "--freq", "1:10"), "--freq"),
    (_swap(OK_T, "--freq", "1:2:3:4"), "--freq"),
    (_swap(OK_T, "--freq", ""), "--freq"),
    (_swap(OK_T, "--freq", "3,,7"), "--freq"),
    (_swap(OK_T, "--freq", "abc"), "--freq"),
    (_swap(OK_T, "--freq", "1:1000000:0.001"), "--freq"),
    (_swap(OK_T, "--freq", "1:100000:1"), "grid"),
    (OK_T + ["--freq-unit", "furlong"], "--freq-unit"),
    (OK_T + ["--freq-unit", "hz"], "--freq-unit"),
    (OK_T + ["--model", "quantum"], "--model"),
    (OK_T + ["--format", "xml"], "--format"),
    (OK_T + ["--set", "no-such-set"], "set"),
    (OK_T + ["--params", "/nonexistent/x.toml"], "params"),
    (OK_T + ["--set", "baseline", "--params", "x.toml"], "--params"),
    (["transmissibility", "--pressure", "1.2", "--freq", "40"], "--mass"),
    (["transmissibility", "--mass", "10", "--freq", "40"], "--pressure"),
    (["transmissibility", "--mass", "10", "--pressure", "1.2"], "--freq"),
    (OK_T + ["--bogus"], "--bogus"),
    # sweep
    (_swap(OK_S, "--mass", "50:10:10"), "--mass"),
    (_swap(OK_S, "--mass", "10:50:0"), "--mass"),
    (_swap(OK_S, "--pressure", "2:1.2:0.2"), "--pressure"),
    (_swap(OK_S, "--pressure", "0.5:2:0.5"), "--pressure"),
    (_swap(OK_S, "--freq", "0:100:10"), "--freq"),
    (OK_S + ["--eps2", "1.5"], "--eps2"),
    (OK_S + ["--eps2", "0"], "--eps2"),
    (OK_S + ["--eps2", "0.8:0.2:0.1"], "--eps2"),
    (["sweep", "--mass", "10:50:1", "--pressure", "1.2:2:0.1", "--freq", "1:100:1", "--model", "nonlinear"], "grid"),
    (_swap(OK_S, "--model", "nonlinear") + ["--format", "yaml"], "--format"),
    # params
    (["params", "show", "--set", "nope"], "set"),
    (["params", "frobnicate"], "action"),
    (["params"], "action"),
    # table2
    (["table2", "--set", "nope"], "set"),
    (["table2", "--format", "pdf"], "--format"),
    # top level
    (["frobnicate"], "frobnicate"),
]


@pytest.mark.parametrize("argv, needle", CASES, ids=[" ".join(a)[:60] for a, _ in CASES])
def test_cli_bad_input(argv, needle, tmp_path, capsys):
    out = tmp_path / "out.csv"
    code = cli.main(argv + ["--out", str(out)] if argv and argv[0] != "frobnicate" else argv)
    _, err = capsys.readouterr()
    assert code == 2, err
    assert err.count("\n") == 1, err
    assert needle in err and "Traceback" not in err
    assert not out.exists(), "a failed command created its output file"
    assert [p.name for p in tmp_path.iterdir()] == []


@pytest.mark.parametrize("argv, needle", CASES[:12], ids=[" ".join(a)[:60] for a, _ in CASES[:12]])
def test_cli_bad_input_keeps_existing_out(argv, needle, tmp_path, capsys):
    out = tmp_path / "out.csv"
    out.write_text("previous result\n")
    assert cli.main(argv + ["--out", str(out)]) == 2
    assert out.read_text() == "previous result\n"


def test_unwritable_out(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        if os.access(ro, os.W_OK):  # running as root: permissions do not bind
            target = tmp_path / "missing-dir" / "x.csv"
        else:
            target = ro / "x.csv"
        assert cli.main(OK_T + ["--out", str(target)]) == 2
        assert "--out" in capsys.readouterr().err
        assert not target.exists()
    finally:
        ro.chmod(stat.S_IRWXU)
    assert cli.main(OK_T + ["--out", str(tmp_path)]) == 2  # a directory


TOML_CASES = [
    ("[geometry\nL1 = 3", "malformed TOML"),
    ("", "missing"),
    ("x = 1", "unknown"),
    ("[colour]\n", "unknown"),
    ("{baseline}", "malformed TOML"),
]


def _edit(replace_from: str, replace_to: str) -> str:
    text = params.to_toml(params.load("baseline"))
    assert replace_from in text
    return text.replace(replace_from, replace_to, 1)


TOML_EDITS = [
    ('payload = { value = 10.0, unit = "kg"', 'payload = { value = -10.0, unit = "kg"', "rig.payload"),
    ('pressure_abs = { value = 1.2, unit = "bar"', 'pressure_abs = { value = 0.8, unit = "bar"', "gas.pressure_abs"),
    ('alpha = { value = ', 'alpha = { value = 2.5, old = ', "rubber.alpha"),
    ('L1 = { value = 23.0, unit = "mm"', 'L1 = { value = 23.0, unit = "parsec"', "geometry.L1"),
    ('L1 = { value = 23.0, unit = "mm"', 'L1 = { value = 23.0, unit = "kg"', "geometry.L1"),
    ('L1 = { value = 23.0', 'L1 = { value = "23"', "geometry.L1"),
    ('provenance = "paper", note = "Table 1" }', 'provenance = "folklore", note = "Table 1" }', "provenance"),
    ('eps2 = { value = 0.5', 'eps2 = { value = 1.2', "geometry.eps2"),
    ('[rig]', '[rig]\ncolour = { value = 1, unit = "-", provenance = "assumed", note = "" }', "rig.colour"),
    ('friction = { value = 0.005', 'friction = { value = nan', "rig.friction"),
]


@pytest.mark.parametrize("text, needle", TOML_CASES)
def test_loader_rejects_malformed(text, needle, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ValueError, match=needle):
        params.load(f)


@pytest.mark.parametrize("old, new, needle", TOML_EDITS)
def test_loader_rejects_bad_values(old, new, needle, tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(_edit(old, new))
    with pytest.raises(ValueError, match=needle.replace(".", r"\.")):
        params.load(f)
    out = tmp_path / "o.csv"
    assert cli.main(OK_T + ["--params", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and not out.exists()


def test_at_least_fifty_bad_inputs():
    assert len(CASES) + len(TOML_CASES) + len(TOML_EDITS) >= 50
