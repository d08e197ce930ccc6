"""The shared options of the commands: parameter source, family, output, operating point, actuator, frequencies, and reading them back."""

from __future__ import annotations

import argparse

import numpy as np

from ... import params as _params, units
from ...io import FORMATS, check_not_input, check_out_path

from . import FREQ_MAX_HZ, MAX_POINTS
from ._values import parse_spec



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
    from ... import params

    return params.available()


def load_params(args: argparse.Namespace):
    """The :class:`~pneustudy.params.ParameterSet` chosen by ``--params`` or ``--set``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command-line arguments.
    """
    from ... import params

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
    from ... import actuators

    p.add_argument("--actuator", default="force", choices=actuators.names(),
                   help="force: 100 N voice coil in parallel; valve: +-3 g/s proportional flow valve")


def add_protocol(p: argparse.ArgumentParser) -> None:
    """Add ``--protocol steady|paper`` (default steady) to ``p``: how a run reads Eq 28.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's sub-parser.
    """
    p.add_argument("--protocol", default="steady", choices=["steady", "paper"],
                   help="steady: the transient discarded, T over a settled window (default); paper: from rest, 1 s, "
                        "Eq 28 over the whole record, 5 mm source (Section 5.1)")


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

