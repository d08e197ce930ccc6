"""One reader for every user-given TOML file (pneustudy._files.read_toml) and one unit check
(pneustudy.units.check_unit): the same refusals for a parameter set and for Sobol ranges."""

from __future__ import annotations

import os
import signal
import stat

import pytest

from pneustudy import _files, cli, params, sensitivity, units


@pytest.fixture(autouse=True)
def _no_hang():
    """A read that blocks (a FIFO with no writer) fails the test after 10 s instead of hanging it."""
    def _fail(signum, frame):
        raise AssertionError("blocked for 10 s (read a FIFO?)")
    old = signal.signal(signal.SIGALRM, _fail)
    signal.alarm(10)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _kinds(tmp_path):
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    latin = tmp_path / "latin.toml"
    latin.write_bytes("[ranges]\n# caf\xe9\n".encode("latin-1"))
    bad = tmp_path / "bad.toml"
    bad.write_text("[ranges\nx = ")
    return {"folder": (folder, "is a folder"), "fifo": (fifo, "is not a regular file"),
            "missing": (tmp_path / "nope.toml", "does not exist"), "latin": (latin, "is not UTF-8 text"),
            "malformed": (bad, "malformed TOML in bad.toml"), "long": (tmp_path / ("x" * 300 + ".toml"), "too long"),
            "empty": ("", "empty file name")}


@pytest.mark.parametrize("kind", ["folder", "fifo", "missing", "latin", "malformed", "long", "empty"])
def test_every_loader_refuses_the_same_way(tmp_path, kind):
    """A FIFO used to block sensitivity.load_ranges and design.load_constraints forever (they read
    the file without looking)."""
    path, message = _kinds(tmp_path)[kind]
    from pneustudy import design

    for load, option in ((params.load_file, "params"), (sensitivity.load_ranges, "ranges"),
                         (design.load_constraints, "constraints")):
        with pytest.raises(ValueError) as err:
            load(str(path))
        text = str(err.value)
        assert text.startswith(f"{option}: ") and (message in text or kind == "long"), text
        assert "\n" not in text


def test_read_toml_returns_the_document(tmp_path):
    f = tmp_path / "x.toml"
    f.write_text("[a]\nb = 1\n")
    data, p = _files.read_toml(f, "x")
    assert data == {"a": {"b": 1}} and p == f


def test_cli_ranges_fifo_is_exit_2_at_once(tmp_path, capsys):
    fifo = tmp_path / "r.toml"
    os.mkfifo(fifo)
    code = cli.main(["sensitivity", "--mass", "10", "--pressure", "1.2", "--freq", "40", "--samples", "4",
                     "--ranges", str(fifo)])
    out, err = capsys.readouterr()
    assert code == 2 and err.startswith("pneustudy: error: --ranges: ") and "not a regular file" in err
    assert err.count("\n") == 1 and out == "" and stat.S_ISFIFO(os.stat(fifo).st_mode)


@pytest.mark.parametrize("unit, message", [
    ("mm", None), ("furlong", r"^w: unknown unit 'furlong'; expected a unit of m$"),
    (["mm"], r"^w: unknown unit \['mm'\]; expected a unit of m$"), (3, r"^w: unknown unit 3; expected"),
    ("bar", r"^w: unit 'bar' is not a unit of m$"),
])
def test_check_unit(unit, message):
    if message is None:
        assert units.check_unit(unit, "m", "w") == unit
    else:
        with pytest.raises(ValueError, match=message):
            units.check_unit(unit, "m", "w")


def test_a_parameter_file_with_a_list_as_unit_names_the_field(tmp_path):
    text = params.to_toml(params.load("baseline"))
    f = tmp_path / "u.toml"
    f.write_text(text.replace('unit = "mm"', 'unit = ["mm"]', 1))
    with pytest.raises(ValueError, match=r"^parameter 'geometry\.\w+': unknown unit \['mm'\]"):
        params.load_file(f)


def test_cli_constraints_fifo_is_exit_2_at_once(tmp_path, capsys):
    fifo = tmp_path / "c.toml"
    os.mkfifo(fifo)
    code = cli.main(["design", "--mass", "10", "--constraints", str(fifo), "--no-check"])
    out, err = capsys.readouterr()
    assert code == 2 and err.startswith("pneustudy: error: --constraints: ") and "not a regular file" in err
    assert err.count("\n") == 1 and out == ""
