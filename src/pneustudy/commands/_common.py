"""Argument helpers shared by the CLI commands: value specs, parameter sets, output options."""

from __future__ import annotations

import argparse
import math

import numpy as np

from .. import params as _params, units
from ..io import FORMATS, check_out_path
from ..io import shorten as _short

#: Largest number of grid points a command accepts without ``--yes``.
MAX_POINTS = 20000
#: Highest excitation frequency a command accepts (Hz), whatever ``--freq-unit``.
FREQ_MAX_HZ = 1e5


def parse_spec(text: str, option: str, *, lo: float = -math.inf, hi: float = math.inf,
               lo_open: bool = False, unit: str = "") -> np.ndarray:
    """Parse ``40``, ``3,7,10`` or ``start:stop:step`` (inclusive) into a sorted-as-given array.

    Every value is range-checked; the error names ``option``.

    Parameters
    ----------
    text : str
        The option's value.
    option : str
        Option name that starts the error message, e.g. ``"--freq"``.
    lo, hi : float
        Allowed range of every value (``hi`` inclusive).
    lo_open : bool
        Exclude ``lo`` itself.
    unit : str
        Unit shown in the message.

    Examples
    --------
    >>> parse_spec("1:3:1", "--freq").tolist()
    [1.0, 2.0, 3.0]
    """
    text = str(text).strip()
    u = f" {unit}" if unit else ""
    if not text:
        raise ValueError(f"{option}: empty value; expected N, N,N,... or start:stop:step")
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not all(math.isfinite(v) for v in parts):
                raise ValueError
            if step <= 0:
                raise ValueError(f"{option}: step {step:g} must be > 0 in start:stop:step")
            if stop < start:
                raise ValueError(f"{option}: range {_short(text)} is inverted (stop < start); expected start <= stop")
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n > 10 * MAX_POINTS:
                raise ValueError(f"{option}: range {_short(text)} has {n} points; allowed at most {10 * MAX_POINTS}")
            values = start + step * np.arange(n)
        else:
            values = np.array([float(x) for x in text.split(",")])
    except ValueError as exc:
        if str(exc).startswith(option):
            raise
        raise ValueError(f"{option}: cannot parse {_short(text)}; expected N, N,N,... or start:stop:step") from None
    values = np.round(values, 12)
    for v in values:
        bad = (not math.isfinite(v)) or (v <= lo if lo_open else v < lo) or v > hi
        if bad:
            left = "(" if lo_open else "["
            raise ValueError(f"{option}: {v:g}{u} is out of range; allowed {left}{lo:g}, {hi:g}]{u}")
    return values


def add_param_source(p: argparse.ArgumentParser, default: str | None = None) -> None:
    """Add ``--set NAME`` / ``--params FILE`` (mutually exclusive) to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    default : str, optional
        Default of ``--set``; default :data:`pneustudy.params.DEFAULT_SET`.
    """
    if default is None:
        default = _params.DEFAULT_SET
    g = p.add_mutually_exclusive_group()
    g.add_argument("--set", default=default, metavar="NAME", action=_Given,
                   help=f"named parameter set in data/params: {', '.join(_available())} (default: {default})")
    g.add_argument("--params", default=None, metavar="FILE", action=_Given,
                   help="parameter set TOML file (see `pneustudy params show`; default: use --set)")


class _Given(argparse._StoreAction):
    """A store action that also records that the user gave the option (``args._given``), so a
    command can refuse an option it would ignore even when its value equals the default."""

    def __call__(self, parser, namespace, values, option_string=None):
        super().__call__(parser, namespace, values, option_string)
        given = set(getattr(namespace, "_given", set()))
        given.add(self.dest)
        namespace._given = given


def _available() -> list[str]:
    from .. import params

    return params.available()


def load_params(args: argparse.Namespace):
    """The :class:`~pneustudy.params.ParameterSet` chosen by ``--params`` or ``--set``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    """
    from .. import params

    if getattr(args, "params", None) is not None:
        return params.load_file(args.params)
    name = getattr(args, "set", None)
    return params.load(name if name is not None else _params.DEFAULT_SET)


def add_output(p: argparse.ArgumentParser) -> None:
    """Add ``--format`` and ``--out`` to ``p`` (the rules of every tabular command).

    :func:`pneustudy.cli.main` checks ``--out`` before the command runs and picks the format
    from its suffix when ``--format`` is absent; :func:`pneustudy.io.emit` writes it.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    """
    p.add_argument("--format", default=None, choices=FORMATS,
                   help="output format (default: from the --out suffix, .csv -> csv, .json -> json, "
                        "else an aligned table)")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="write to FILE, atomically (through a symbolic link: its target; a FIFO, device or "
                        "folder is refused); - is standard output (default: standard output)")


def add_operating_point(p: argparse.ArgumentParser, *, spec: bool = False) -> None:
    """Add the required ``--mass`` (kg) and ``--pressure`` (bar, absolute) to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    spec : bool
        Accept value specs (``N``, ``N,N,...``, ``start:stop:step``) instead of one number.
    """
    kind = "SPEC" if spec else "KG"
    p.add_argument("--mass", required=True, metavar=kind,
                   help="payload mass in kg, in (0, 1000]" + (" (SPEC)" if spec else "") + " (required)")
    p.add_argument("--pressure", required=True, metavar="SPEC" if spec else "BAR",
                   help="chamber pressure in bar, ABSOLUTE, in (ambient, 20] (the paper's 1.2 and 2.0 bar are "
                        "absolute; required)")


def add_freq(p: argparse.ArgumentParser, limit: int = MAX_POINTS) -> None:
    """Add ``--freq SPEC``, ``--freq-unit`` and ``--yes`` (allow large grids) to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    limit : int
        Largest grid the command accepts without ``--yes`` (stated in its help).
    """
    p.add_argument("--freq", required=True, metavar="SPEC",
                   help="excitation frequency: 40, 3,7,10 or start:stop:step (inclusive); each in "
                        f"(0, {FREQ_MAX_HZ:g}] Hz after --freq-unit (required)")
    p.add_argument("--freq-unit", default="Hz", choices=sorted(units.FREQ_UNITS),
                   help="unit of --freq (default Hz)")
    p.add_argument("--yes", action="store_true", help=f"allow grids of more than {limit} points")


def freqs_hz(args: argparse.Namespace) -> np.ndarray:
    """The ``--freq`` values in Hz, range-checked, after ``--freq-unit`` conversion.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    """
    scale = units.hz_from(1.0, args.freq_unit)
    hi = FREQ_MAX_HZ / scale
    f = parse_spec(args.freq, "--freq", lo=0.0, lo_open=True, hi=hi, unit=args.freq_unit)
    return np.array([units.hz_from(v, args.freq_unit) for v in f])


def masses(args: argparse.Namespace) -> np.ndarray:
    """The ``--mass`` values in kg, each in (0, 1000].

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    """
    return parse_spec(args.mass, "--mass", lo=0.0, lo_open=True, hi=1000.0, unit="kg")


def pressures(args: argparse.Namespace, p_atm_bar: float) -> np.ndarray:
    """The ``--pressure`` values in bar (absolute), each in (ambient, 20].

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    p_atm_bar : float
        Ambient pressure (bar, absolute): the exclusive lower bound.
    """
    return parse_spec(args.pressure, "--pressure", lo=p_atm_bar, lo_open=True, hi=20.0, unit="bar absolute")


def check_grid_size(n: int, args: argparse.Namespace, limit: int = MAX_POINTS) -> None:
    """Refuse a grid of more than ``limit`` points unless ``--yes`` was given.

    Parameters
    ----------
    n : int
        Number of grid points requested.
    args : argparse.Namespace
        Parsed command-line arguments (``args.yes``).
    limit : int
        Largest grid allowed without ``--yes``.
    """
    if n > limit and not getattr(args, "yes", False):
        raise ValueError(f"grid: {n} points requested; allowed at most {limit} without --yes")


def prepare_out(args: argparse.Namespace) -> None:
    """Validate ``--out`` before any work (see :func:`pneustudy.io.check_out_path`); the CLI
    already does it for every command with ``--out``, so this is only needed by code that
    calls a command's ``run`` directly.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    """
    check_out_path(getattr(args, "out", None))


def refuse_unused(args: argparse.Namespace, used_with: str, *options: str) -> None:
    """Refuse options the command would ignore in this mode (never silently ignore one).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments; an option counts as given when its action is
        ``_Given`` and it was on the command line, or else when its value is not None
        (or True for a flag).
    used_with : str
        What the options need, for the message, e.g. ``"params show"``.
    *options : str
        Option strings, e.g. ``"--set"``.
    """
    given = getattr(args, "_given", set())
    for opt in options:
        dest = opt.lstrip("-").replace("-", "_")
        value = getattr(args, dest, None)
        if dest in given or (dest not in ("set",) and value is not None and value is not False):
            raise ValueError(f"{opt}: only used with {used_with}; remove it")
