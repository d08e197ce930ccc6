"""Argument helpers shared by the CLI commands: value specs, parameter sets, output options.

A command declares the shared options it takes in one line,
``add_arguments = arguments("point", "freq", _own, "source", "output")`` (names of
:data:`SHARED` and the command's own adder functions, in ``--help`` order), and reads them
back in ``run`` with one call, ``inp = inputs(args)`` (:func:`inputs`: ``--out`` checked, the
parameter set loaded, ``--mass``/``--pressure``/``--freq`` parsed and range-checked).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from typing import Callable, NamedTuple

import numpy as np

from .. import params as _params, units
from ..io import FORMATS, check_not_input, check_out_path
from ..io import shorten as _short

#: Largest number of grid points a command accepts without ``--yes``.
MAX_POINTS = 20000
#: Longest ``--horizon`` (samples) a command accepts: the linear MPC's own limit, for every
#: predictive controller (an NMPC or RTI horizon of 10^5 builds an NLP for minutes).
MAX_HORIZON = 400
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


def integer(lo: int | None = None, hi: int | None = None, *, allowed: str | None = None,
            unit: str = "") -> Callable[[str], int]:
    """An argparse ``type`` for an integer option: decimal ASCII digits with an optional sign,
    in ``[lo, hi]``; anything else (``1e3``, ``2.0``, ``0x10``, ``1_000``, other scripts'
    digits) is refused with a message that states the allowed range (the CLI names the option).

    Parameters
    ----------
    lo, hi : int, optional
        Inclusive bounds (None: unbounded on that side).
    allowed : str, optional
        The range as the message states it, e.g. ``"an integer in [0, 2**32)"``; default from
        ``lo`` and ``hi``.
    unit : str
        Unit shown after the value.

    Returns
    -------
    callable
        ``parse(text) -> int``, raising :class:`argparse.ArgumentTypeError`.

    Examples
    --------
    >>> integer(0, 2**32 - 1)("7")
    7
    """
    if allowed is None:
        if lo is not None and hi is not None:
            allowed = f"an integer in [{lo}, {hi}]"
        elif lo is not None:
            allowed = f"an integer >= {lo}"
        elif hi is not None:
            allowed = f"an integer <= {hi}"
        else:
            allowed = "an integer"
    u = f" {unit}" if unit else ""

    def parse(text: str) -> int:
        t = str(text).strip()
        if not re.fullmatch(r"[+-]?[0-9]+", t, flags=re.ASCII):
            raise argparse.ArgumentTypeError(f"{_short(str(text))} is not an integer; allowed {allowed}{u}")
        if len(t.lstrip("+-")) > 30:  # beyond any bound here (and int() of 4301+ digits raises)
            raise argparse.ArgumentTypeError(f"{_short(t)} is out of range; allowed {allowed}{u}")
        v = int(t)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"{v}{u} is out of range; allowed {allowed}{u}")
        return v

    parse.__name__ = "integer"
    parse.integer_range = (lo, hi)  # type: ignore[attr-defined]
    return parse


_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:nan|inf|infinity)",
                     re.ASCII | re.IGNORECASE)


def number(allowed: str = "a number") -> Callable[[str], float]:
    """An argparse ``type`` for a real option: a decimal number in ASCII (``nan`` and ``inf``
    pass, for the command's range check to name); ``0x10``, ``1_000``, other scripts' digits
    or a word are refused with a message that states ``allowed``.

    Parameters
    ----------
    allowed : str
        The allowed values as the message states them, e.g. ``"(0, 1e5] N"``.

    Returns
    -------
    callable
        ``parse(text) -> float``, raising :class:`argparse.ArgumentTypeError`.

    Examples
    --------
    >>> number("(0, 1)")("0.95")
    0.95
    """
    def parse(text: str) -> float:
        t = str(text).strip()
        if not _NUMBER.fullmatch(t):
            raise argparse.ArgumentTypeError(f"{_short(str(text))} is not a number; allowed {allowed}")
        return float(t)

    parse.__name__ = "number"
    return parse


#: The allowed range an option's ``--help`` states, e.g. ``in (0, 1e5]`` or ``>= 1``.
_HELP_RANGE = re.compile(r"[\[(]\s*-?[\w.*+-]+\s*,\s*[\w.*+-]+\s*[\])](?:\s*[a-zA-Z/%]+\b)?|[<>]=\s*[\w.]+")


def strict_types(parser: argparse.ArgumentParser) -> None:
    """Give every option of ``parser`` declared with ``type=int`` or ``type=float`` the strict
    parsers :func:`integer` and :func:`number`, whose messages state the range its ``--help``
    gives (the command still checks the range itself).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        A command's sub-parser.
    """
    for action in parser._actions:
        if action.type not in (int, float):
            continue
        m = _HELP_RANGE.search(action.help or "")
        shown = m.group(0).strip() if m else None
        if action.type is int:
            action.type = integer(allowed=f"an integer {shown}" if shown else None)
        else:
            action.type = number(shown or "a number")


_seed = integer(0, 2**32 - 1, allowed="an integer in [0, 2**32)")


def seed(text: str) -> int:
    """The argparse ``type`` of ``--seed``: a NumPy seed, an integer in ``[0, 2**32)``.

    Parameters
    ----------
    text : str
        The option's value.

    Returns
    -------
    int
        The seed; :class:`argparse.ArgumentTypeError` for anything else (``1e23``, ``2**32``, ``-1``).

    Examples
    --------
    >>> seed("7")
    7
    """
    return _seed(text)


def add_param_source(p: argparse.ArgumentParser, default: str | None = None, *, unset: str | None = None) -> None:
    """Add ``--set NAME`` / ``--params FILE`` (mutually exclusive) to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    default : str, optional
        Default of ``--set``; default :data:`pneustudy.params.DEFAULT_SET`.
    unset : str, optional
        Given: neither option has a default (both stay None) and their help says that this
        is used instead, e.g. ``"the set the book runs the chapter with"``.
    """
    if default is None and unset is None:
        default = _params.DEFAULT_SET
    shown = unset if unset is not None else default
    g = p.add_mutually_exclusive_group()
    g.add_argument("--set", default=None if unset is not None else default, metavar="NAME", action=_Given,
                   help=f"named parameter set in data/params: {', '.join(_available())} (default: {shown})")
    g.add_argument("--params", default=None, metavar="FILE", action=_Given,
                   help="parameter set TOML file (see `pneustudy params show`; default: "
                        + (f"{unset})" if unset is not None else "use --set)"))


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
    if name is not None and _is_path(name):  # a file given to --set: its messages name --set
        return params.load_file(name, option="set")
    return params.load(name if name is not None else _params.DEFAULT_SET)


def add_family(p: argparse.ArgumentParser) -> None:
    """Add ``--family NAME`` to ``p``: run every member of a family of sets (``data/params/families``).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    """
    p.add_argument("--family", default=None, metavar="NAME",
                   help="run every member of a family of parameter sets in data/params/families ("
                        + ", ".join(_params.families()) + "): one row per member per point, with a member column; "
                        "not with --set/--params")


def family_or_set(args: argparse.Namespace, base=None) -> list:
    """The sets a command runs: ``[(member, ParameterSet), ...]`` of ``--family``, else ``[(None, set)]``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments (``args.family``, ``--set``/``--params``).
    base : pneustudy.params.ParameterSet, optional
        The set already loaded from ``--set``/``--params`` (default: loaded here); used only
        without ``--family``.

    Returns
    -------
    list of (str or None, ParameterSet)
        In the family's order; the member name is None without ``--family``.
    """
    name = getattr(args, "family", None)
    if name is None:
        return [(None, base if base is not None else load_params(args))]
    if getattr(args, "params", None) is not None or "set" in getattr(args, "_given", set()):
        raise ValueError("--family: runs the family's own sets; remove --set/--params")
    fam = _params.load_family(name)
    return list(fam.items())


def with_member(frames: list, column: str = "member"):
    """Concatenate per-member tables of :func:`family_or_set`, a ``member`` column first.

    Parameters
    ----------
    frames : list of (str or None, pandas.DataFrame)
        Member name and its table; a single ``(None, df)`` is returned as ``df`` unchanged.
    column : str
        Name of the added column.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    if len(frames) == 1 and frames[0][0] is None:
        return frames[0][1]
    out = [df.assign(**{column: m})[[column] + [c for c in df.columns if c != column]] for m, df in frames]
    return pd.concat(out, ignore_index=True)


def _is_path(name: str) -> bool:
    """``--set`` given a file path (as :func:`pneustudy.params.load` reads it), not a set name."""
    text = str(name)
    return text.endswith(".toml") or "/" in text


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


def add_operating_point(p: argparse.ArgumentParser, *, spec: bool = False, pressure: bool = True) -> None:
    """Add the required ``--mass`` (kg) and ``--pressure`` (bar, absolute) to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    spec : bool
        Accept value specs (``N``, ``N,N,...``, ``start:stop:step``) instead of one number.
    pressure : bool
        Add ``--pressure`` too (False: ``--mass`` alone).
    """
    if spec:
        p.add_argument("--mass", required=True, metavar="SPEC",
                       help="payload mass in kg: 10, 10,50 or 10:50:10; each in (0, 1000] (required)")
    else:
        p.add_argument("--mass", required=True, metavar="KG", help="payload mass in kg, in (0, 1000] (required)")
    if pressure:
        p.add_argument("--pressure", required=True, metavar="SPEC" if spec else "BAR",
                       help="chamber pressure in bar, ABSOLUTE" + (": 1.2, 1.2,2 or 1.2:2:0.2; each" if spec else ",")
                            + " in (ambient, 20] (the paper's 1.2 and 2.0 bar are absolute; required)")


def add_actuator(p: argparse.ArgumentParser) -> None:
    """Add ``--actuator force|valve`` (default force) to ``p``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    """
    from .. import actuators

    p.add_argument("--actuator", default="force", choices=actuators.names(),
                   help="force: 100 N voice coil in parallel; valve: +-3 g/s proportional flow valve")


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


def horizon_options(args: argparse.Namespace, controllers: tuple[str, ...] | None = None) -> dict:
    """``{"horizon": N}`` from ``--horizon`` (an integer >= 1), ``{}`` when it is absent.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments (``args.horizon``, ``args.controller``).
    controllers : tuple of str, optional
        The controllers that take a horizon; another ``--controller`` with ``--horizon`` is
        refused. Default: every controller the command offers.
    """
    if getattr(args, "horizon", None) is None:
        return {}
    if controllers is not None and args.controller not in controllers:
        raise ValueError(f"--horizon: only for --controller {', '.join(controllers)}, not {args.controller}")
    if args.horizon < 1:
        raise ValueError(f"--horizon: {args.horizon} is out of range; allowed an integer >= 1")
    return {"horizon": args.horizon}


def given(args: argparse.Namespace, dest: str) -> bool:
    """Whether the user typed the option whose ``dest`` is ``dest`` (not just its default).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments (the CLI records the options given in ``args._given``).
    dest : str
        The option's ``dest``, e.g. ``"workers"``.
    """
    return dest in getattr(args, "_given", set())


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse an output that is one of the command's inputs, before any work.

    The outputs are the values of ``--out`` (a file, or a folder when its metavar is ``DIR``);
    the inputs are the values of the command's other ``FILE`` options (``--params``,
    ``--ranges``, ``--constraints``), a file given to ``--set``, and the study's data folder (the stored sets ``--set``
    names, the paper's data, the default ranges and constraints). Paths are compared after
    following symbolic links, and by inode (a hard link), see :func:`pneustudy.io.check_not_input`.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments (``args._parser`` is the command's parser).
    """
    sub = getattr(args, "_parser", None)
    if sub is None:
        return
    outs, ins = [], []
    for a in sub._actions:
        if not a.option_strings:
            continue
        v = getattr(args, a.dest, None)
        if v is None or isinstance(v, bool):
            continue
        if "--out" in a.option_strings:
            if str(v) != "-" and str(v).strip():
                outs.append((str(v), a.metavar == "DIR"))
        elif a.metavar == "FILE" or (a.dest == "set" and _is_path(str(v))):
            ins.append((max(a.option_strings, key=len), str(v)))
    for out, folder in outs:
        check_not_input(out, ins, folder=folder, protected=[("the study's data folder", _params.DATA_DIR)])


def source_name(args: argparse.Namespace) -> str | None:
    """What the user chose the parameter set with: the ``--params`` file, else the ``--set`` name.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    """
    return args.params if getattr(args, "params", None) is not None else getattr(args, "set", None)


#: Shared option groups a command declares by name in :func:`arguments`.
SHARED: dict[str, Callable[[argparse.ArgumentParser], None]] = {
    "point": add_operating_point,                               # one --mass, one --pressure
    "grid": lambda p: add_operating_point(p, spec=True),        # --mass SPEC, --pressure SPEC
    "masses": lambda p: add_operating_point(p, spec=True, pressure=False),  # --mass SPEC alone
    "freq": add_freq,                                           # --freq, --freq-unit, --yes
    "actuator": add_actuator,                                   # --actuator force|valve
    "source": add_param_source,                                 # --set NAME | --params FILE
    "family": add_family,                                       # --family NAME (family_or_set)
    "output": add_output,                                       # --format, --out FILE
}


def arguments(*parts: str | Callable[[argparse.ArgumentParser], None]) -> Callable[[argparse.ArgumentParser], None]:
    """A command's ``add_arguments(p)``: shared groups and its own adders, in ``--help`` order.

    Parameters
    ----------
    *parts : str or callable
        Names of :data:`SHARED` groups, or functions ``f(p)`` that add the command's own
        options; ``--help`` lists the options in this order.

    Returns
    -------
    callable
        ``add_arguments(p)`` for :func:`pneustudy.cli.build_parser`.

    Examples
    --------
    >>> add = arguments("point", "freq", "source", "output")
    >>> p = argparse.ArgumentParser()
    >>> add(p)
    >>> sorted(a.dest for a in p._actions if a.dest in ("mass", "freq", "set", "out"))
    ['freq', 'mass', 'out', 'set']
    """
    adders = []
    for part in parts:
        if isinstance(part, str):
            if part not in SHARED:
                raise ValueError(f"parts: unknown option group {part!r}; allowed: {', '.join(SHARED)}")
            adders.append(SHARED[part])
        elif callable(part):
            adders.append(part)
        else:
            raise ValueError(f"parts: expected a group name or a function, got {type(part).__name__}")

    def add_arguments(p: argparse.ArgumentParser) -> None:
        for add in adders:
            add(p)

    probe = argparse.ArgumentParser(add_help=False)
    add_arguments(probe)
    listed = ", ".join(f"``{a.option_strings[0] if a.option_strings else a.metavar or a.dest}``"
                       for a in probe._actions)
    add_arguments.__doc__ = (f"Add this command's options to its sub-parser: {listed}.\n\n"
                             "Parameters\n----------\np : argparse.ArgumentParser\n    The command's sub-parser.\n")
    # documented (API reference, docstring test) as the declaring command's own function
    add_arguments.__module__ = sys._getframe(1).f_globals.get("__name__", __name__)
    return add_arguments


class Inputs(NamedTuple):
    """The shared inputs of a command, parsed and range-checked by :func:`inputs`.

    Attributes
    ----------
    params : pneustudy.params.ParameterSet
        The set chosen by ``--set`` / ``--params``.
    mass : float or numpy.ndarray or None
        ``--mass`` in kg: one value (``point="one"``), an array (``"grid"``), or None.
    pressure : float or numpy.ndarray or None
        ``--pressure`` in bar, absolute, likewise.
    freq : numpy.ndarray or None
        ``--freq`` in Hz, or None without ``freq``.
    """

    params: object
    mass: object
    pressure: object
    freq: object


def inputs(args: argparse.Namespace, *, point: str | None = "one", freq: bool = True, limit: int | None = MAX_POINTS,
           hint: str = "") -> Inputs:
    """Check ``--out``, load the parameter set and parse the operating point and ``--freq``.

    In this order, so a command with several bad options names the same one first:
    ``--out``, ``--set``/``--params``, ``--mass``, ``--pressure``, ``--freq``, the grid size.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    point : {"one", "grid", None}
        ``"one"``: exactly one ``--mass`` and one ``--pressure``; ``"grid"``: value specs;
        None: the command has neither.
    freq : bool
        Parse ``--freq`` (with ``--freq-unit``).
    limit : int or None
        Most frequencies accepted without ``--yes`` (:func:`check_grid_size`); None: no check
        here (the command checks its whole grid itself).
    hint : str
        Appended to the "give one ..." messages of ``point="one"``, e.g. where grids go.

    Returns
    -------
    Inputs
        ``(params, mass, pressure, freq)``.
    """
    if point not in ("one", "grid", None):
        raise ValueError(f"point: {point!r} is not allowed; allowed 'one', 'grid' or None")
    prepare_out(args)
    base = load_params(args)
    m = p = f = None
    if point is not None:
        m = masses(args)
        p = pressures(args, base.gas.p_atm / 1e5)
        if point == "one":
            if len(m) != 1:
                raise ValueError("--mass: give one payload in kg" + hint)
            if len(p) != 1:
                raise ValueError("--pressure: give one absolute pressure in bar" + hint)
            m, p = float(m[0]), float(p[0])
    if freq:
        f = freqs_hz(args)
        if limit is not None:
            check_grid_size(len(f), args, limit=limit)
    return Inputs(base, m, p, f)
