"""Command-line interface: ``pneustudy <command> ...``.

Each command lives in :mod:`pneustudy.commands` as a module with ``NAME``, ``HELP``,
``add_arguments(parser)`` (declared with the shared option groups of
``pneustudy.commands._common.arguments``) and ``run(args)``. ``run`` returns a :class:`pandas.DataFrame`
(printed or written in ``--format table|csv|json``, atomically to ``--out``), a string, or
``None``. This module does the shared work: parsing, error handling, output.

Exit status: 0 success, 2 bad input (one line on stderr naming the option and the allowed
range), 1 runtime failure (e.g. a solver that did not converge), 130 interrupted (Ctrl-C),
143 terminated (SIGTERM; 129 for SIGHUP). ``--debug`` shows the traceback.

Rules every command follows, checked here before any work: an option is given at most once
(``_once``); an output (``--out``) is never one of the command's inputs nor inside the
study's data folder (``pneustudy.commands._common.check_outputs``); standard output is
open when the result goes there (:func:`pneustudy.io.check_stdout`). Messages go to standard
error only (never to standard output, even when standard error is closed). SIGTERM and SIGHUP
end the command as Ctrl-C does: temporary files and folders are removed, an output is
written whole or not at all.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import re
import signal
import sys
import warnings
from typing import Sequence

from .io import Terminated, note_stop

#: Command modules, in the order ``--help`` lists them.
COMMANDS = [
    "params",
    "transmissibility",
    "sweep",
    "table2",
    "reproduce",
    "active",
    "floor",
    "chapter",
    "design",
    "export",
    "sensitivity",
]


class UsageError(ValueError):
    """Bad command-line input (exit status 2)."""


def _say(text: str) -> None:
    """Write one line to standard error; nothing when standard error is closed (a message never
    goes to standard output, where ``print(file=None)`` would put it)."""
    err = sys.stderr
    if err is None:
        return
    try:
        err.write(text + "\n")
        err.flush()
    except (OSError, ValueError):  # closed or unwritable stderr: nowhere to say it
        pass


#: Action classes whose option may legitimately be given more than once.
_REPEATABLE = (argparse._AppendAction, argparse._AppendConstAction, argparse._CountAction,
               argparse._ExtendAction, argparse._HelpAction, argparse._VersionAction)


class _OnceMixin:
    """Refuse a second occurrence of the option (argparse would silently keep the last one) and
    record every option given in ``namespace._given`` (their ``dest``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        given = set(getattr(namespace, "_given", set()))
        if self.dest in given:
            shown = max(self.option_strings, key=len)
            parser.error(f"{shown}: given more than once; give it once")
        super().__call__(parser, namespace, values, option_string)
        given.add(self.dest)
        namespace._given = given


_ONCE_CLASSES: dict[type, type] = {}


def _once(parser: argparse.ArgumentParser) -> None:
    """Make every option of ``parser`` refuse a second occurrence (see :class:`_OnceMixin`)."""
    for action in parser._actions:
        if not action.option_strings or isinstance(action, _REPEATABLE) or isinstance(action, _OnceMixin):
            continue
        if action.dest == "debug":  # before and after the command name alike: harmless twice
            continue
        cls = type(action)
        if cls not in _ONCE_CLASSES:
            _ONCE_CLASSES[cls] = type(f"_Once{cls.__name__}", (_OnceMixin, cls), {})
        action.__class__ = _ONCE_CLASSES[cls]


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        # a value that starts with a minus and a number is a value, not an option: argparse
        # knows only -3 and -0.5, so --mass -1,20 / -1e3 / -1:5:1 / -inf read "expected one
        # argument" instead of the range error
        self._negative_number_matcher = re.compile(r"^-(?:\d|\.\d|inf\b|nan\b)", re.IGNORECASE)

    def error(self, message: str) -> None:  # one line, exit 2
        # "argument --seed: ..." -> "--seed: ...", as every other message names the option
        raise UsageError(re.sub(r"^argument (-[^:\s]+(?:/-[^:\s]+)*): ", r"\1: ", message))


#: API argument names that commands pass through, and the CLI option a user typed for each.
API_NAMES = {
    "mass_kg": "--mass", "payload": "--mass", "pressure_bar": "--pressure", "freq_hz": "--freq",
    "frequency_hz": "--freq", "freqs": "--freq", "f_max": "--f-max", "mdot_max": "--mdot-max",
    "params": "--params", "set": "--set", "freq unit": "--freq-unit", "unit": "--freq-unit",
}

#: OS errors caused by a path the user gave (exit 2); any other OSError is a runtime failure.
_PATH_ERRNOS = {errno.ENAMETOOLONG, errno.ENOTDIR, errno.EISDIR, errno.ENOENT, errno.EACCES, errno.EPERM,
                errno.ELOOP, errno.EROFS, errno.ENXIO, errno.EEXIST}


def build_parser() -> argparse.ArgumentParser:
    """The ``pneustudy`` argument parser with one sub-command per module in :data:`COMMANDS`."""
    from . import __version__
    from .commands._common import strict_types

    parser = _Parser(
        prog="pneustudy",
        description="Pneumatic vibration isolator study (Sun et al., Materials 2022): models, "
        "transmissibility, simulation and active control. Pressures are ABSOLUTE, in bar. "
        "Exit status: 0 success, 2 bad input, 1 runtime failure, 130 interrupted (Ctrl-C), 143 terminated "
        "(SIGTERM). An option is given once; --out is never one of the inputs.",
    )
    parser.add_argument("--version", action="version", version=f"pneustudy {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    _once(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        mod = importlib.import_module(f"pneustudy.commands.{name}")
        # argparse %-formats help strings: a literal "%" (as in "T in %") must be doubled
        p = sub.add_parser(mod.NAME, help=mod.HELP.replace("%", "%%"),
                           description=getattr(mod, "DESCRIPTION", mod.HELP).replace("%", "%%"))
        p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
        mod.add_arguments(p)
        _state_defaults(p)
        strict_types(p)
        _once(p)
        p.set_defaults(_run=mod.run, _tabular=getattr(mod, "TABULAR", False), _parser=p)
    return parser


def _state_defaults(p: argparse.ArgumentParser) -> None:
    """Make every option's ``--help`` state its default (or that it is required)."""
    for action in p._actions:
        if not action.option_strings or action.help in (None, argparse.SUPPRESS) or action.nargs == 0:
            continue
        text = action.help.lower()
        if action.required:
            if "required" not in text:
                action.help += " (required)"
        elif "default" not in text:
            d = action.default
            shown = "none" if d is None else str(d)
            action.help += f" (default: {shown})".replace("%", "%%")


def _option_names(args: argparse.Namespace | None) -> dict[str, str]:
    """``{dest or API name: option}`` for the command in ``args``."""
    names = dict(API_NAMES)
    sub = getattr(args, "_parser", None)
    if sub is not None:
        for action in sub._actions:
            if action.option_strings:
                opt = max(action.option_strings, key=len)
                names[action.dest] = opt
                names[action.dest.replace("_", "-")] = opt
    return names


def _short_quoted(msg: str, n: int = 80) -> str:
    """Cut every quoted value in ``msg`` to at most ``n`` characters."""
    def cut(m: re.Match) -> str:
        s = m.group(0)
        return s if len(s) <= n else s[: n - 4] + "..." + s[0]
    return re.sub(r"'(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\"", cut, msg)


def one_line(exc: BaseException, args: argparse.Namespace | None = None) -> str:
    """The one-line message for ``exc``: first line, API names replaced by the CLI option,
    quoted values cut to 80 characters, at most 400 characters in all.

    Parameters
    ----------
    exc : BaseException
        The error.
    args : argparse.Namespace, optional
        The parsed command (its options name the fields).

    Returns
    -------
    str
        The message, without the ``pneustudy: error:`` prefix.
    """
    text = str(exc)
    if isinstance(exc, OSError) and exc.strerror:
        where = exc.filename if exc.filename is not None else ""
        text = f"{_short_quoted(repr(str(where)))}: {exc.strerror}" if where != "" else exc.strerror
    msg = next((ln for ln in text.splitlines() if ln.strip()), "") or type(exc).__name__
    m = re.match(r"([A-Za-z_][\w -]*?):\s", msg)
    if m and not msg.startswith("-"):
        names = _option_names(args)
        if m.group(1) in names:
            msg = names[m.group(1)] + msg[len(m.group(1)):]
    msg = _short_quoted(msg)
    return msg if len(msg) <= 400 else msg[:397] + "..."


#: Signals that end a command (cleanup runs): Ctrl-C exits 130, the others 128 + the signal.
_STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")


class _StopSignals:
    """While a command runs: SIGINT raises :class:`KeyboardInterrupt`, SIGTERM and SIGHUP raise
    :class:`Terminated`, each recorded first (:func:`pneustudy.io.note_stop`) so that no output
    is put in place after it; a worker process that inherited the handler dies of the signal as
    before. A signal ignored when the command started (``nohup``, ``&`` in a script) stays ignored."""

    def __enter__(self) -> "_StopSignals":
        self.pid = os.getpid()
        self.old = {}
        for name in _STOP_SIGNALS:
            sig = getattr(signal, name, None)
            if sig is None:  # pragma: no cover - not POSIX
                continue
            try:
                if signal.getsignal(sig) is signal.SIG_IGN:
                    continue
                self.old[sig] = signal.signal(sig, self._handler)
            except (ValueError, OSError):  # not the main thread: leave the handlers alone
                pass
        note_stop(None)
        return self

    def _handler(self, signum, frame) -> None:
        if os.getpid() != self.pid:  # a forked child: the default action
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        note_stop(signum)
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum)

    def __exit__(self, *exc) -> bool:
        for sig, old in self.old.items():
            try:
                signal.signal(sig, old)
            except (ValueError, OSError, TypeError):  # pragma: no cover
                pass
        note_stop(None)
        return False


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pneustudy`` console script; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 success, 2 bad input, 1 runtime failure, 130 interrupted, 143 terminated (129: SIGHUP).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    args = None
    caught: list[warnings.WarningMessage] = []
    try:
        with _StopSignals():
            parser = build_parser()
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # --help, --version
                return exc.code if isinstance(exc.code, int) else 0
            if args.command is None:
                if sys.stderr is not None:
                    parser.print_help(sys.stderr)
                return 2
            from .commands._common import check_outputs
            from .io import check_out_path, check_stdout, emit, resolve_format

            # shared by every command: --out and --format are checked before any work
            if hasattr(args, "out"):
                check_out_path(args.out)
            if hasattr(args, "format"):
                args.format = resolve_format(args.format, getattr(args, "out", None))
            check_outputs(args)  # no output is an input, none inside the data folder
            out = getattr(args, "out", None)
            if out is None or str(out) == "-":  # the result (or the summary) goes to stdout
                check_stdout()

            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("default")
                result = args._run(args)
                if result is not None and not (isinstance(result, str) and result == ""):
                    emit(result, fmt=getattr(args, "format", None), out=out)
            for w in {str(w.message): w for w in caught}.values():  # success: show them, once each
                _say(f"pneustudy: warning: {one_line(w.message, args) if isinstance(w.message, BaseException) else w.message}")
            return 0
    except Terminated as exc:
        _say(f"pneustudy: terminated ({signal.Signals(exc.signum).name})")
        return 128 + int(exc.signum)
    except KeyboardInterrupt:
        _say("pneustudy: interrupted")
        return 130
    except BrokenPipeError:  # the reader went away (| head): stop quietly
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:  # pragma: no cover
            pass
        return 1
    except (UsageError, ValueError, TypeError, LookupError) as exc:
        if debug and not isinstance(exc, UsageError):  # a command-line error has no useful traceback
            raise
        _say(f"pneustudy: error: {one_line(exc, args)}")
        return 2
    except OSError as exc:
        if debug:
            raise
        if exc.errno in _PATH_ERRNOS:
            _say(f"pneustudy: error: {one_line(exc, args)}")
            return 2
        _say(f"pneustudy: failed: {type(exc).__name__}: {one_line(exc, args)}")
        return 1
    except Exception as exc:  # runtime failure
        if debug:
            raise
        _say(f"pneustudy: failed: {type(exc).__name__}: {one_line(exc, args)}")
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
