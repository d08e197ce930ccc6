"""Command-line interface: ``pneustudy <command> ...``.

Each command lives in :mod:`pneustudy.commands` as a module with ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args)``. ``run`` returns a :class:`pandas.DataFrame`
(printed or written in ``--format table|csv|json``, atomically to ``--out``), a string, or
``None``. This module does the shared work: parsing, error handling, output.

Exit status: 0 success, 2 bad input (one line on stderr naming the option and the allowed
range), 1 runtime failure (e.g. a solver that did not converge). ``--debug`` shows the
traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

#: Command modules, in the order ``--help`` lists them.
COMMANDS = [
    "params",
    "transmissibility",
    "sweep",
    "table2",
    "reproduce",
    "active",
    "chapter",
    "design",
    "export",
    "sensitivity",
]


class UsageError(ValueError):
    """Bad command-line input (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    """The ``pneustudy`` argument parser with one sub-command per module in :data:`COMMANDS`."""
    parser = _Parser(
        prog="pneustudy",
        description="Pneumatic vibration isolator study (Sun et al., Materials 2022): models, "
        "transmissibility, simulation and active control. Pressures are ABSOLUTE, in bar.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        mod = importlib.import_module(f"pneustudy.commands.{name}")
        # argparse %-formats help strings: a literal "%" (as in "T in %") must be doubled
        p = sub.add_parser(mod.NAME, help=mod.HELP.replace("%", "%%"),
                           description=getattr(mod, "DESCRIPTION", mod.HELP))
        p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run, _tabular=getattr(mod, "TABULAR", False))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pneustudy`` console script; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 success, 2 bad input, 1 runtime failure, 130 interrupted.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        from .io import emit

        result = args._run(args)
        if result is not None:
            emit(result, fmt=getattr(args, "format", "table"), out=getattr(args, "out", None))
        return 0
    except (UsageError, ValueError, TypeError) as exc:
        if debug:
            raise
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"pneustudy: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pneustudy: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # runtime failure
        if debug:
            raise
        msg = str(exc).splitlines()[0] if str(exc) else ""
        print(f"pneustudy: failed: {type(exc).__name__}: {msg}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
