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


# --------------------------------------------------------------------------------------------
# third pass (issue 19, item 5): rules of the shared CLI layer, one test per class

def _one_line_2(code, err, *needles):
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in err, err


REPEATED = [
    OK_T + ["--freq", "50"],
    OK_T + ["--mas", "20"],  # an abbreviation of the same option
    OK_T + ["--model", "linear", "--model", "nonlinear"],
    OK_T + ["--set", "baseline", "--set", "flanking"],
    ["params", "show", "--format", "csv", "--format", "json"],
    ["reproduce", "--quick", "--quick"],
    ["design", "--mass", "10", "--band", "5:100", "--band", "5:50"],
    ["sweep", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--eps2", "0.5", "--eps2", "0.6"],
]


@pytest.mark.parametrize("argv", REPEATED, ids=[" ".join(a)[-40:] for a in REPEATED])
def test_an_option_given_twice_is_refused_naming_it(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = cli.main(argv)
    err = capsys.readouterr().err
    twice = next(a for a in reversed(argv) if a.startswith("--") and (argv.count(a) > 1 or a == "--mas"))
    _one_line_2(code, err, "given more than once", "--mass" if twice == "--mas" else twice)
    assert list(tmp_path.iterdir()) == []


def test_debug_may_come_before_and_after_the_command(capsys):
    assert cli.main(["--debug", "params", "--debug", "list"]) == 0


def _inputs(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text(params.to_toml(params.load("baseline")), encoding="utf-8")
    (tmp_path / "link.toml").symlink_to(p)
    os.link(p, tmp_path / "hard.toml")
    return p


@pytest.mark.parametrize("out", ["p.toml", "./p.toml", "link.toml", "hard.toml", "{abs}"])
def test_out_naming_the_params_input_is_refused(out, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p = _inputs(tmp_path)
    before = p.read_bytes()
    out = out.format(abs=str(p))
    for argv in (["params", "show", "--params", "p.toml"], OK_T + ["--params", "p.toml"],
                 OK_T + ["--set", "./p.toml"], ["table2", "--params", "p.toml"]):
        code = cli.main(argv + ["--out", out])
        _one_line_2(code, capsys.readouterr().err, "--out", "input")
        assert p.read_bytes() == before


def test_out_naming_the_ranges_or_constraints_input_is_refused(tmp_path, capsys, monkeypatch):
    from pneustudy import design, sensitivity

    monkeypatch.chdir(tmp_path)
    r, c = tmp_path / "r.toml", tmp_path / "c.toml"
    r.write_bytes(sensitivity.RANGES_FILE.read_bytes())
    c.write_bytes(design.CONSTRAINTS_FILE.read_bytes())
    code = cli.main(["sensitivity", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--samples", "4",
                     "--model", "linear", "--ranges", "r.toml", "--out", "r.toml"])
    _one_line_2(code, capsys.readouterr().err, "--out", "--ranges")
    code = cli.main(["design", "--mass", "10", "--constraints", "c.toml", "--out", "c.toml"])
    _one_line_2(code, capsys.readouterr().err, "--out", "--constraints")
    assert r.read_bytes() == sensitivity.RANGES_FILE.read_bytes()
    assert c.read_bytes() == design.CONSTRAINTS_FILE.read_bytes()


def test_no_output_inside_the_data_folder(tmp_path, capsys):
    stored = params.PARAMS_DIR / "baseline.toml"
    before = stored.read_bytes()
    code = cli.main(OK_T + ["--set", "baseline", "--out", str(stored), "--format", "csv"])
    _one_line_2(code, capsys.readouterr().err, "--out", "data folder")
    code = cli.main(["reproduce", "--quick", "--out", str(params.DATA_DIR / "new-folder")])
    _one_line_2(code, capsys.readouterr().err, "--out", "data folder")
    assert stored.read_bytes() == before and not (params.DATA_DIR / "new-folder").exists()


def test_folder_output_holding_an_input_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "index.csv").write_text("earlier reproduce\n")  # an earlier output
    p = tmp_path / "old" / "p.toml"
    p.write_text(params.to_toml(params.load("baseline")), encoding="utf-8")
    for argv in (["reproduce", "--quick"], ["chapter", "run", "model"],
                 ["export", "--controller", "mpc", "--mass", "10", "--pressure", "1.2"]):
        code = cli.main(argv + ["--params", "old/p.toml", "--out", "old"])
        _one_line_2(code, capsys.readouterr().err, "--out", "--params")
    assert sorted(x.name for x in (tmp_path / "old").iterdir()) == ["index.csv", "p.toml"]


def test_folder_output_is_not_standard_output(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for argv in (["reproduce", "--quick"], ["chapter", "run", "model"],
                 ["export", "--controller", "mpc", "--mass", "10", "--pressure", "1.2"]):
        _one_line_2(cli.main(argv + ["--out", "-"]), capsys.readouterr().err, "--out", "standard output")
    assert list(tmp_path.iterdir()) == []


def test_export_refuses_a_foreign_folder_and_replaces_an_earlier_export(tmp_path, capsys):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "README.md").write_text("my notes\n")
    (foreign / "notes.txt").write_text("keep\n")
    argv = ["export", "--controller", "mpc", "--mass", "10", "--pressure", "1.2", "--horizon", "5"]
    _one_line_2(cli.main(argv + ["--out", str(foreign)]), capsys.readouterr().err, "--out", "not empty")
    assert sorted(x.name for x in foreign.iterdir()) == ["README.md", "notes.txt"]
    assert (foreign / "README.md").read_text() == "my notes\n"
    out = tmp_path / "ex"
    assert cli.main(argv + ["--out", str(out)]) == 0
    first = sorted(x.name for x in out.iterdir())
    assert ".pneustudy-output" in first and "pneustudy_mpc.c" in first
    (out / ".pneustudy-output").unlink()  # an export written before folders carried the marker
    assert cli.main(argv + ["--out", str(out)]) == 0, capsys.readouterr().err
    assert sorted(x.name for x in out.iterdir()) == first
    assert [x.name for x in tmp_path.iterdir() if x.name.startswith(".")] == []


SEEDS = [("4294967296", "out of range"), ("1e23", "not an integer"), ("-1", "out of range"),
         ("2.0", "not an integer"), ("0x10", "not an integer"), ("1_0", "not an integer"),
         ("\u0663", "not an integer"), ("9" * 5000, "out of range")]


@pytest.mark.parametrize("value, what", SEEDS, ids=[s[:12] for s, _ in SEEDS])
@pytest.mark.parametrize("command", ["active", "sensitivity"])
def test_seed_is_an_integer_in_0_2_32(command, value, what, capsys):
    argv = {"active": ["active", "--controller", "passive", "--mass", "10", "--pressure", "1.2", "--freq", "40"],
            "sensitivity": ["sensitivity", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--samples", "4",
                            "--model", "linear"]}[command]
    code = cli.main(argv + ["--seed", value])
    err = capsys.readouterr().err
    _one_line_2(code, err, "--seed", what, "[0, 2**32)")
    assert err.startswith("pneustudy: error: --seed:") and len(err) < 200


def test_seed_accepts_the_largest_value(capsys):
    from pneustudy.commands._common import seed

    assert seed("4294967295") == 2**32 - 1 and seed("0") == 0


@pytest.mark.parametrize("opt, value, needle", [
    ("--starts", "1e2", "[1, 100]"), ("--starts", "0", "[1, 100]"), ("--stroke", "ten", "(0, inf) mm"),
    ("--stroke", "1_0", "(0, inf) mm")])
def test_numeric_options_state_their_range(opt, value, needle, capsys):
    code = cli.main(["design", "--mass", "10", opt, value])
    _one_line_2(code, capsys.readouterr().err, opt, needle)


@pytest.mark.parametrize("extra", [["--workers", "4"], ["--executor", "serial", "--workers", "2"],
                                   ["--scheduler", "tcp://127.0.0.1:9", "--workers", "2"]])
def test_workers_without_a_pool_is_refused(extra, capsys):
    code = cli.main(["sensitivity", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--samples", "4",
                     "--model", "linear", *extra])
    err = capsys.readouterr().err
    _one_line_2(code, err, "--workers", "--executor" if "--scheduler" not in extra else "--scheduler")


@pytest.mark.parametrize("argv, opt", [(["chapter", "list", "--timeout", "5"], "--timeout"),
                                       (["chapter", "open", "model", "--timeout", "5"], "--timeout"),
                                       (["table2", "--candidates", "--set", "baseline"], "--set"),
                                       (["active", "--controller", "nmpc", "--mass", "10", "--pressure", "1.2",
                                         "--freq", "40", "--horizon", "100000"], "--horizon"),
                                       (["export", "--controller", "rti", "--mass", "10", "--pressure", "1.2",
                                         "--out", "x", "--horizon", "401"], "--horizon")])
def test_ignored_or_unbounded_options_refused(argv, opt, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _one_line_2(cli.main(argv), capsys.readouterr().err, opt)
    assert list(tmp_path.iterdir()) == []


def test_params_field_with_an_unknown_key_names_it(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(_edit('L1 = { value = 23.0,', 'L1 = { value = 23.0, typo = 1,'))
    with pytest.raises(ValueError, match=r"^parameter 'geometry\.L1': unknown key 'typo'; allowed: value, unit"):
        params.load(f)


def _constraints(tmp_path, old, new):
    from pneustudy import design

    text = design.CONSTRAINTS_FILE.read_text(encoding="utf-8")
    assert old in text
    f = tmp_path / "c.toml"
    f.write_text(text.replace(old, new, 1), encoding="utf-8")
    return f


@pytest.mark.parametrize("old, new, needle", [
    ('clearance = { value = 2.0, unit = "mm"', 'clearance = { value = 2.0, unit = "kg"',
     r"^constraints\.clearance: unit 'kg' is not a unit of m"),
    ('pressure_max = { value = 3.0, unit = "bar"', 'pressure_max = { value = 3.0, unit = "mm"',
     r"^constraints\.pressure_max: unit 'mm' is not a unit of Pa"),
    ('stroke = { value = 5.0, unit = "mm"', 'stroke = { value = 5.0, unit = "mm", typo = 1',
     r"^constraints\.stroke: unknown key 'typo'"),
    ('[constraints]', '[constraint]', r"^constraints: unknown table \[constraint\]"),
])
def test_constraints_file_checked_field_by_field(old, new, needle, tmp_path, capsys):
    from pneustudy import design

    f = _constraints(tmp_path, old, new)
    with pytest.raises(ValueError, match=needle):
        design.load_constraints(f)
    code = cli.main(["design", "--mass", "10", "--constraints", str(f)])
    err = capsys.readouterr().err
    _one_line_2(code, err, "constraints")


def test_a_parameter_set_given_as_constraints_is_refused(tmp_path):
    from pneustudy import design

    with pytest.raises(ValueError, match=r"unknown table \["):
        design.load_constraints(params.PARAMS_DIR / "baseline.toml")


def test_ranges_entry_with_an_unknown_key_names_it(tmp_path):
    from pneustudy import sensitivity

    text = sensitivity.RANGES_FILE.read_text(encoding="utf-8")
    f = tmp_path / "r.toml"
    f.write_text(text.replace('scale = "linear",', 'scale = "linear", typo = 2,', 1), encoding="utf-8")
    with pytest.raises(ValueError, match=r"^ranges\.[\w.]+: unknown key 'typo'"):
        sensitivity.load_ranges(f)


def test_standard_output_closed_or_read_only(tmp_path, capsys, monkeypatch):
    """Python sets sys.stdout to None when descriptor 1 is closed at start (``>&-``)."""
    import sys

    monkeypatch.setattr(sys, "stdout", None)
    code = cli.main(OK_T)
    _one_line_2(code, capsys.readouterr().err, "standard output", "closed")
    code = cli.main(OK_T + ["--out", str(tmp_path / "t.csv")])  # nothing goes to stdout: fine
    assert code == 0 and (tmp_path / "t.csv").exists()
    ro = tmp_path / "ro.txt"
    ro.write_text("")
    with open(ro, "r") as fh:
        monkeypatch.setattr(sys, "stdout", fh)
        code = cli.main(["params", "list"])
    _one_line_2(code, capsys.readouterr().err, "standard output", "reading only")


def test_messages_never_go_to_standard_output_when_stderr_is_closed(capsys, monkeypatch):
    import sys

    monkeypatch.setattr(sys, "stderr", None)
    code = cli.main(_swap(OK_T, "--mass", "-1"))
    assert code == 2
    assert capsys.readouterr().out == ""
