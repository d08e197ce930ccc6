"""A property-based fuzzer of the whole CLI (hypothesis).

Commands and their options are read from the parser that ``pneustudy`` builds
(:func:`pneustudy.cli.build_parser`), so a command added to :data:`pneustudy.cli.COMMANDS`
is fuzzed without touching this file. Each example draws a command, a random subset of its
options with values of every kind (numbers of every size and sign, NaN, inf, unicode digits,
empty and very long strings, value specs with odd separators, paths of every kind, TOML
parameter files with random bad fields) and runs it in-process in a scratch folder, with a
timer that interrupts it as Ctrl-C would (SIGINT) after a random delay. For every example:

- the exit status is 0, 1, 2, 130 or 143;
- a non-zero status prints exactly one line on stderr, and never a traceback;
- no file in the scratch folder is created, removed or changed unless the status is 0;
- an input file (``--params``, ``--ranges``, ``--constraints``, a file given to ``--set``) is
  never changed, whatever the status, also when ``--out`` names it, a symbolic link to it or
  a hard link of it (some examples draw exactly that);
- an option given twice (some examples repeat one) gives status 2;
- the simulated stop is Ctrl-C (KeyboardInterrupt, status 130) or SIGTERM sent to the process
  (status 143, ``pneustudy: terminated (SIGTERM)``);
- with standard output closed (``sys.stdout`` None, as ``>&-`` leaves it) only a tabular
  command writing to ``--out FILE`` (or ``--help``) succeeds; with standard error closed no
  message goes to standard output.

``PNEUSTUDY_FUZZ_EXAMPLES`` sets the number of examples (300 in ``make test``, more in
``make fuzz``); a failure prints the blob that replays it (``@reproduce_failure``).
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import os
import signal
import stat
import sys
import threading
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pneustudy import cli, params

N_EXAMPLES = int(os.environ.get("PNEUSTUDY_FUZZ_EXAMPLES", "300"))
LONG = N_EXAMPLES > 300
#: Longest delay before the simulated Ctrl-C (s); every example is bounded by it.
MAX_DELAY = float(os.environ.get("PNEUSTUDY_FUZZ_MAX_DELAY", "4.0" if LONG else "1.5"))

#: Survey mode (``PNEUSTUDY_FUZZ_SURVEY=FILE``): record every failing example as a JSON line
#: in FILE instead of stopping at the first (used to catalogue defects).
SURVEY = os.environ.get("PNEUSTUDY_FUZZ_SURVEY")

PARSER = cli.build_parser()


def _commands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in PARSER._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


COMMANDS = _commands()


# --------------------------------------------------------------------------------------------
# values

def _num_text(x: float) -> str:
    return repr(x) if isinstance(x, float) else str(x)


numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(_num_text),
    st.floats(min_value=-1e6, max_value=1e6).map(lambda x: f"{x:g}"),
    st.integers(min_value=-10**30, max_value=10**30).map(str),
    st.sampled_from(["0", "-0", "1e308", "1e-308", "1e400", "-1e400", "nan", "NaN", "inf", "-inf",
                     "Infinity", "0x10", "1_000", "+5", "٣", "١٢", "１０", "²", "½", "1e", ".", "-"]),
    st.text(alphabet=st.characters(categories=["Nd"]), min_size=1, max_size=4),
)
odd_text = st.one_of(
    st.just(""), st.just(" "), st.just("\t"), st.just("-"), st.just("--"),
    st.just("9" * 5000), st.just("a" * 300), st.just("x" * 100 + "\u00e9" * 50),
    st.text(max_size=20),
)
specs = st.builds(
    lambda parts, sep: sep.join(parts),
    st.lists(numbers, min_size=1, max_size=4),
    st.sampled_from([",", ":", ";", " ", "..", ",,", "::", "_", "\t", ", ", ":-", "/", "|"]),
)

#: Values that let a command proceed, so that the fuzzer reaches past the first check.
GOOD = {
    "--mass": ["10", "30", "10,50", "10:50:20", "0.5", "999"],
    "--pressure": ["1.2", "2", "1.2,2", "1.2:2:0.4", "19.9"],
    "--freq": ["40", "3,7,10", "10:100:45", "0.1", "200"],
    "--eps2": ["0.5", "0.3,0.6", "0.2:0.8:0.3"],
    "--horizon": ["10", "1", "50"],
    "--seed": ["0", "7"],
    "--f-max": ["100", "20"],
    "--mdot-max": ["3", "1"],
    "--timeout": ["5", "600"],
}


def _option_values(action: argparse.Action) -> st.SearchStrategy[str]:
    opt = max(action.option_strings, key=len) if action.option_strings else action.dest
    kinds = [numbers, odd_text, specs]
    if action.choices:
        kinds.insert(0, st.sampled_from(sorted(map(str, action.choices))))
        kinds.insert(0, st.sampled_from(sorted(map(str, action.choices))))
    if opt in GOOD:  # mostly valid, so that the other options' checks and the outputs are reached
        kinds = [st.sampled_from(GOOD[opt])] * 6 + kinds
    if opt in ("--out", "--params") or action.metavar in ("FILE", "DIR"):
        kinds = [PATHS] * 6 + kinds
    if opt == "--set":
        kinds = [st.sampled_from(params.available() + ["nope", "../params/baseline", "baseline.toml"])] * 3 + kinds
    return st.one_of(kinds)


# --------------------------------------------------------------------------------------------
# paths: made in the scratch folder of each example (names; the files are made by _make)

# no path outside the scratch folder: a regression that replaced a device would replace the
# system's /dev/null (the old code did exactly that); "device" is a copy of it made with mknod
PATH_KINDS = ["link-to-good.toml", "hard-good.toml",
              "new.csv", "new.json", "new.txt", "new", "-", "existing.csv", "existing.json", "dir", "fifo",
              "device", "socket", "link-to-existing.csv", "dangling-link.csv", "link-to-dir", "missing/dir/x.csv",
              "x" * 300 + ".csv", "y" * 5000, "", "good.toml", "bad.toml", "malformed.toml", "latin1.toml",
              "empty.toml", "fifo.toml", "dir.toml", "reproduced-old", "\u00e9t\u00e9.csv", "new.CSV",
              "existing.csv/inner", "./"]
PATHS = st.sampled_from(PATH_KINDS)

FIELDS = [f"{s}.{n}" for s in params.SPECS for n in params.SPECS[s]]
toml_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr).map(lambda s: {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(s, s)),
    st.integers(min_value=-10**6, max_value=10**6).map(str),
    st.sampled_from(['"ten"', "true", "[1, 2]", "{ }", '""', "1e400", "-0.0", "0"]),
)
bad_toml = st.lists(st.tuples(st.sampled_from(FIELDS), toml_values,
                              st.sampled_from(["keep", "mm", "bar", "furlong", "", "kg", "N/m", "%"])),
                    min_size=1, max_size=3)


def _write_bad_toml(path: Path, edits) -> None:
    """The baseline set with each ``(field, value, unit)`` of ``edits`` replaced."""
    lines = params.to_toml(params.load("baseline")).splitlines()
    section = ""
    for i, line in enumerate(lines):
        if line.startswith("["):
            section = line.strip("[]")
            continue
        name = line.split(" = ", 1)[0]
        for key, value, unit in edits:
            if key == f"{section}.{name}":
                u = "" if unit == "keep" else f'unit = "{unit}", ' if unit else ""
                keep_unit = line.split("unit = ", 1)[1].split(",", 1)[0] if unit == "keep" else None
                unit_part = f"unit = {keep_unit}, " if keep_unit else u
                lines[i] = f'{name} = {{ value = {value}, {unit_part}provenance = "assumed", note = "fuzz" }}'
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _make(root: Path, edits) -> None:
    """Create the files the path kinds refer to, inside the scratch folder ``root``."""
    (root / "existing.csv").write_text("a,b\n1,2\n")
    (root / "existing.json").write_text("[]\n")
    (root / "dir").mkdir()
    (root / "dir" / "inside.txt").write_text("keep\n")
    os.mkfifo(root / "fifo")
    os.mkfifo(root / "fifo.toml")
    with contextlib.suppress(OSError):  # a character device like /dev/null (root only)
        os.mknod(root / "device", 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    with contextlib.suppress(OSError):
        import socket

        s = socket.socket(socket.AF_UNIX)
        s.bind(str(root / "socket"))
        s.close()
    (root / "link-to-existing.csv").symlink_to(root / "existing.csv")
    (root / "dangling-link.csv").symlink_to(root / "nowhere" / "x.csv")
    (root / "link-to-dir").symlink_to(root / "dir")
    (root / "good.toml").write_text(params.to_toml(params.load("baseline")), encoding="utf-8")
    (root / "link-to-good.toml").symlink_to(root / "good.toml")
    os.link(root / "good.toml", root / "hard-good.toml")
    _write_bad_toml(root / "bad.toml", edits)
    (root / "malformed.toml").write_text("[geometry\nL1 = = 3\n")
    (root / "latin1.toml").write_bytes("# caf\xe9\n".encode("latin-1"))
    (root / "empty.toml").write_text("")
    (root / "dir.toml").mkdir()
    (root / "reproduced-old").mkdir()
    (root / "reproduced-old" / "index.csv").write_text("old\n")


def _snapshot(root: Path) -> dict[str, tuple]:
    """Every entry under ``root`` (not following links) with its kind and content digest."""
    snap = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            st_ = p.lstat()
            if stat.S_ISREG(st_.st_mode):
                snap[str(p.relative_to(root))] = ("file", hashlib.sha1(p.read_bytes()).hexdigest())
            elif stat.S_ISLNK(st_.st_mode):
                snap[str(p.relative_to(root))] = ("link", os.readlink(p))
            else:
                snap[str(p.relative_to(root))] = (stat.S_IFMT(st_.st_mode), None)
    return snap


# --------------------------------------------------------------------------------------------
# argv

def _valid_values(action: argparse.Action) -> st.SearchStrategy[str]:
    """Values a user would type for ``action``: its choices, known good values, path kinds."""
    opt = max(action.option_strings, key=len) if action.option_strings else action.dest
    if opt in GOOD:
        return st.sampled_from(GOOD[opt])
    if action.choices:
        return st.sampled_from(sorted(map(str, action.choices)))
    if opt == "--set":
        return st.sampled_from(params.available())
    if opt == "--out" and action.metavar == "DIR":
        return st.sampled_from(["outdir", "reproduced-old", "dir", "missing/dir/x", "./"])
    if opt in ("--out", "--params") or action.metavar in ("FILE", "DIR"):
        return PATHS
    if action.type in (int, float):
        return st.sampled_from(["1", "2", "10", "0.5"])
    return _option_values(action)


@st.composite
def argvs(draw):
    """A command with a random subset of its options. Half the examples use values a user
    would type (so that the commands succeed and their outputs are checked), half anything."""
    name = draw(st.sampled_from(sorted(COMMANDS)))
    sub = COMMANDS[name]
    plausible = draw(st.booleans())
    values = _valid_values if plausible else _option_values
    argv = [name]
    for action in sub._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if not action.option_strings:  # positional
            if plausible or draw(st.integers(0, 9)) > 0:
                argv.append(draw(values(action)))
            continue
        if action.dest in ("debug", "yes") and plausible:
            continue
        if action.dest in ("debug", "recompute"):  # --recompute reruns every candidate fit (about 30 min)
            continue
        if action.dest in ("adopt", "record_outcome"):  # write data/params (tests/test_table2_cli.py, in a copy)
            continue
        if action.required:
            use = plausible or draw(st.integers(0, 9)) < 9
        else:
            use = draw(st.integers(0, 9)) < (2 if plausible else 3)
        if not use:
            continue
        opt = draw(st.sampled_from(action.option_strings))
        if action.nargs == 0:
            argv.append(opt)
        else:
            argv += [opt, draw(values(action))]
    outs = [a for a in sub._actions if "--out" in a.option_strings]
    ins = [a for a in sub._actions if a.option_strings and a.metavar == "FILE" and "--out" not in a.option_strings]
    if outs and ins and draw(st.integers(0, 7)) == 0:  # an input as the output
        inp = draw(st.sampled_from(ins)).option_strings[0]
        argv = _without(_without(argv, inp), "--out")
        argv += [inp, "good.toml", "--out",
                 draw(st.sampled_from(["good.toml", "./good.toml", "link-to-good.toml", "hard-good.toml"]))]
    opts = [i for i, a in enumerate(argv) if a.startswith("--") and a not in ("--debug", "--help")]
    if opts and draw(st.integers(0, 9)) == 0:  # an option given twice
        i = draw(st.sampled_from(opts))
        takes = i + 1 < len(argv) and not argv[i + 1].startswith("--")
        argv += argv[i:i + 2] if takes else [argv[i]]
    if not plausible and draw(st.integers(0, 19)) == 0:  # an unknown option or a stray word
        argv.insert(draw(st.integers(1, len(argv))), draw(st.sampled_from(["--bogus", "extra", "--out", "-x"])))
    if draw(st.integers(0, 49)) == 0:
        argv.insert(0, draw(st.sampled_from(["--help", "--version", "-h"])))
    return argv


def _without(argv: list[str], opt: str) -> list[str]:
    """``argv`` without ``opt`` and its value."""
    out, skip = [], False
    for i, a in enumerate(argv):
        if skip:
            skip = False
            continue
        if a == opt:
            skip = i + 1 < len(argv) and not argv[i + 1].startswith("--")
            continue
        out.append(a)
    return out


def _term(signum, frame):
    """The test's SIGTERM handler outside ``cli.main`` (the default would end pytest)."""
    raise cli.Terminated(signum)


class _Interrupt:
    """After ``delay`` s: raise KeyboardInterrupt in the main thread, as Ctrl-C would, or send
    SIGTERM to this process (``sig="TERM"``), as ``kill`` would."""

    def __init__(self, delay: float, sig: str = "INT"):
        self.delay, self.sig, self.armed = delay, sig, False

    def _fire(self, signum, frame):
        if self.armed:
            if self.sig == "TERM":
                os.kill(os.getpid(), signal.SIGTERM)
                return
            raise KeyboardInterrupt

    def __enter__(self):
        self.old = signal.signal(signal.SIGALRM, self._fire)
        self.old_term = signal.signal(signal.SIGTERM, _term)
        self.armed = True
        signal.setitimer(signal.ITIMER_REAL, self.delay)
        return self

    def __exit__(self, *exc):
        self.armed = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, self.old)
        signal.signal(signal.SIGTERM, self.old_term)
        return False


def run_in_process(argv: list[str], streams: str = "open") -> tuple[int, str, str]:
    """``cli.main(argv)`` with stdout/stderr captured; SystemExit becomes its status.
    ``streams="stdout-closed"`` / ``"stderr-closed"`` sets that stream to None, as Python does
    when its descriptor is closed at start."""
    out, err = io.StringIO(), io.StringIO()
    o = None if streams == "stdout-closed" else out
    e = None if streams == "stderr-closed" else err
    with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
        try:
            rc = cli.main(argv)
        except SystemExit as exc:  # argparse's --help (a defect if it escapes main; counted)
            rc = exc.code if isinstance(exc.code, int) else 1
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def warm():
    """Import every module of the toolbox and the libraries its commands import lazily, once,
    so that a simulated Ctrl-C never lands in a first import (a half-imported module would
    break every later example in this process, which a real process never sees)."""
    import importlib
    import pkgutil

    import pneustudy
    from pneustudy import simulate

    for mod in ["scipy.signal", "scipy.linalg", "scipy.optimize", "scipy.integrate", "scipy.special",
                "scipy.stats", "control", "casadi", "matplotlib.pyplot", "pandas", "nbclient", "nbformat",
                "jupytext", "yaml", "tqdm"]:
        with contextlib.suppress(ImportError):
            importlib.import_module(mod)
    for info in pkgutil.walk_packages(pneustudy.__path__, "pneustudy."):
        with contextlib.suppress(Exception):
            importlib.import_module(info.name)
    simulate.warm_up()
    return True


@pytest.mark.timeout(0)
@settings(max_examples=N_EXAMPLES, deadline=None, database=None, derandomize=not LONG,
          suppress_health_check=list(HealthCheck), print_blob=True)
@given(argv=argvs(), delay=st.one_of(st.just(None), st.floats(0.01, MAX_DELAY)), edits=bad_toml,
       sig=st.sampled_from(["INT", "INT", "TERM"]),
       streams=st.sampled_from(["open"] * 8 + ["stdout-closed", "stderr-closed"]))
def test_cli_fuzz(warm, tmp_path_factory, argv, delay, edits, sig, streams):
    root = tmp_path_factory.mktemp("fuzz")
    _ROOT[:] = [root]
    _make(root, edits)
    before = _snapshot(root)
    cwd = os.getcwd()
    os.chdir(root)
    try:
        with _Interrupt(delay if delay is not None else MAX_DELAY, sig):
            rc, out, err = run_in_process(argv, streams)
    except cli.Terminated:  # SIGTERM outside cli.main's handling
        rc, out, err = 143, "", "pneustudy: terminated (SIGTERM)\n"
    except KeyboardInterrupt:  # the interrupt fired outside cli.main's handling
        rc, out, err = 130, "", "pneustudy: interrupted\n"
    finally:
        os.chdir(cwd)
        # the kernel of an interrupted `chapter run` and stray children must not outlive it
    after = _snapshot(root)
    found = problems(argv, rc, out, err, before, after, streams=streams, root=root)
    if SURVEY:
        _survey(argv, delay, rc, err, found)
        return
    shown = " ".join(a if len(a) < 60 else a[:57] + "..." for a in argv)
    assert not found, f"{shown}: status {rc}: {'; '.join(found)}; stderr {err[-300:]!r}"


#: Messages of OS errors that a path given by the user causes: bad input (2), never 1.
PATH_ERRORS = ("File name too long", "Is a directory", "No such file", "Not a directory", "Permission denied",
               "IsADirectoryError", "FileNotFoundError", "NotADirectoryError")


def _out_value(argv: list[str]) -> str | None:
    """The last ``--out`` value of ``argv`` (the one argparse keeps)."""
    vals = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--out"]
    return vals[-1] if vals else None


#: Options whose value is an input file of the command.
INPUT_OPTIONS = ("--params", "--ranges", "--constraints", "--set")


def _input_files(argv, root) -> list[str]:
    """The scratch files (relative names) that ``argv`` reads as inputs, links followed."""
    names = []
    for i, a in enumerate(argv[:-1]):
        if a in INPUT_OPTIONS and root is not None:
            v = argv[i + 1]
            if a == "--set" and not (v.endswith(".toml") or "/" in v):
                continue
            try:
                real = Path(os.path.realpath(root / v))
                names.append(str(real.relative_to(Path(os.path.realpath(root)))))
            except (ValueError, OSError):
                continue
    return names


def _twice(argv) -> str | None:
    """An option (not --debug) that ``argv`` gives twice after the command name, if any."""
    if any(a in ("--help", "-h", "--version") for a in argv):
        return None
    seen = set()
    for a in argv[1:]:
        if a.startswith("--") and a != "--debug":
            if a in seen:
                return a
            seen.add(a)
    return None


def problems(argv, rc, out, err, before, after, streams="open", root=None) -> list[str]:
    """Every property an example breaks (empty: it passed)."""
    found = []
    if rc not in (0, 1, 2, 130, 143):
        found.append(f"exit status {rc}")
    if "Traceback" in err or "Traceback" in out:
        found.append("traceback on stderr")
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    for name in _input_files(argv, root):  # an input never changes, whatever the status
        if name in before and before[name] != after.get(name):
            found.append(f"input file {name[:40]} changed")
        if name == "good.toml" and before.get("hard-good.toml") != after.get("hard-good.toml"):
            found.append("input file good.toml changed through its hard link")
    twice = _twice(argv)
    if twice and rc not in (2, 130, 143):
        found.append(f"{twice} given twice gave status {rc}")
    if rc == 143 and streams != "stderr-closed" and err.strip() != "pneustudy: terminated (SIGTERM)":
        found.append(f"SIGTERM: stderr {err.strip()[:80]!r}")
    if streams == "stderr-closed":
        if any(m in out for m in ("pneustudy: error", "pneustudy: failed", "pneustudy: interrupted",
                                  "pneustudy: terminated", "pneustudy: warning")):
            found.append("a message went to standard output (stderr closed)")
    if streams == "stdout-closed" and rc == 0 and not any(a in ("--help", "-h", "--version") for a in argv):
        target = _out_value(argv)
        cmd = COMMANDS.get(argv[0]) if argv else None
        tabular = cmd is not None and any(a.option_strings == ["--format"] for a in cmd._actions)
        if not (tabular and target not in (None, "-")):
            found.append("status 0 with standard output closed and the result meant for it")
    if rc != 0:
        n = len(err.strip("\n").splitlines())
        if n != 1 and streams != "stderr-closed":
            found.append(f"{n} lines on stderr")
        if changed:
            found.append("files changed: " + ", ".join(c[:40] for c in changed[:3]))
    if rc == 1 and any(m in err for m in PATH_ERRORS):
        found.append("a bad path gave status 1, not 2")
    if rc == 0:
        target = _out_value(argv)
        if target == "-" and "-" in after and "-" not in before:
            found.append("--out - created a file named '-'")
        for name, kind in before.items():  # links stay links; FIFOs and devices are never replaced
            if kind[0] == "link" and after.get(name, ("gone",))[0] != "link":
                found.append(f"symbolic link {name} replaced")
            if kind[0] not in ("file", "link") and after.get(name, ("gone",))[0] != kind[0]:
                found.append(f"non-regular {name} replaced")
        if target and target.lower().endswith(".csv") and "--format" not in argv and changed:
            text = _read(target)
            if text and "," not in text.splitlines()[0]:
                found.append(f"--out {target[:40]} without --format is not CSV")
        if "--freq-unit" in argv and "kHz" in argv and "freq_hz" in out:
            import re

            if any(float(x) > 1e5 for x in re.findall(r"^\s*([0-9.e+]+)", out, re.M)):
                found.append("a frequency above 100 kHz was accepted")
    return found


_ROOT: list[Path] = []


def _read(name):
    if not _ROOT:
        return None
    p = _ROOT[-1] / name
    try:
        return Path(os.path.realpath(p)).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None


def _survey(argv, delay, rc, err, problems) -> None:
    import json

    with open(SURVEY, "a", encoding="utf-8") as fh:
        fh.write(json.dumps({"argv": [a[:80] for a in argv], "delay": delay, "rc": rc, "problems": problems,
                             "err": err[-400:]}) + "\n")
