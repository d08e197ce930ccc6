"""``pneustudy table2``: Table 2 regenerated beside the paper's columns, the candidates table, and the sets it writes.

``pneustudy table2 [--set NAME] [--model linear|nonlinear] [--protocol steady|paper]``
regenerates the 11 rows; ``pneustudy table2 --candidates [--recompute]`` prints one row per
candidate model of the selection (:mod:`pneustudy.studies.table2`) and says on stderr
whether it read the stored result or recomputed it; ``--readings [--recompute]`` the readings
of the paper's model against its simulated column.

Writing a parameter set is this command's job, not the study's: ``--adopt KEY [--name NAME]``
refits a candidate and writes ``data/params/NAME.toml`` (:func:`adopt_candidate`; ``NAME``
defaults to ``KEY`` and an existing set is overwritten only when ``--name`` names it),
``--record-outcome [--name NAME]`` writes the rule's outcome into that set's ``[meta]``
(:func:`record_outcome`; default the set of the nominal member of the family
:data:`OUTCOME_FAMILY`), and ``--readings --recompute`` writes the best reading as
``data/params/paper.toml`` (``save_paper``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

from .. import params as _params
from ._common import arguments, family_or_set, given, prepare_out, source_name, with_member

NAME = "table2"
#: The family whose nominal member's set ``--record-outcome`` writes when no ``--name`` is given.
OUTCOME_FAMILY = "experiment"
HELP = "Table 2 regenerated: paper simulated/experimental T (%) beside the model, with errors"
DESCRIPTION = ("Table 2 of the paper (11 rows) with columns freq_hz, mass_kg, pressure_bar (absolute), "
               "paper_sim_pct, paper_exp_pct (read from data/paper/table2.csv), model_pct and the "
               "relative errors err_vs_sim_pct, err_vs_exp_pct = (model - paper)/paper in %. A saved set "
               f"brings its model (recorded in its [meta]); default: the set {_params.DEFAULT_SET}. "
               "--protocol paper computes T as the paper states it (from rest, 1 s, Eq 28 over the whole record, "
               "5 mm source). "
               "--candidates prints the model-selection table instead (candidate, n_params, n_starts, "
               "loo_lofo_starts, rss, aicc, bic, "
               "in_sample_within20, loo_within20, loo_max_err_pct, lofo_within20, lofo_max_err_pct, at_bound, "
               "profile_ok, gates_ok, adopted), read from "
               "data/candidates/ unless --recompute is given (minutes). --family NAME gives the 11 rows once per "
               "member of the family, with a member column first. --adopt KEY refits candidate KEY and writes "
               "data/params/NAME.toml (--name, default KEY; a set that exists is overwritten only when --name "
               "names it) and prints its Table 2; --record-outcome writes the rule's outcome into the [meta] of "
               f"the set --name (default: the set of the nominal member of the family {OUTCOME_FAMILY}); "
               "--readings prints the readings of the paper's model against its simulated column (with "
               "--recompute: refitted, stored, and the best written as data/params/paper.toml).")
TABULAR = True

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from .. import calibrate


def _own(p: argparse.ArgumentParser) -> None:
    """``--model``, ``--protocol``, ``--candidates``, ``--recompute``."""
    p.add_argument("--model", default=None, choices=("linear", "nonlinear"),
                   help="override the set's model: linear frequency response, or the nonlinear rig simulated "
                        "in time (steady: 40/100 Hz rows at the measured source velocity, 3/7/10 Hz at 5 mm)")
    p.add_argument("--protocol", default=None, choices=("steady", "paper"),
                   help="steady: transient discarded; paper: from rest, 1 s, Eq 28 over the whole record, 5 mm "
                        "source, as Section 5.1 states (default: the protocol the set was fitted under, recorded "
                        "in its [meta], else steady; with --family each member's protocol)")
    p.add_argument("--candidates", action="store_true",
                   help="print the candidates table of the model selection instead of Table 2")
    p.add_argument("--recompute", action="store_true",
                   help="with --candidates: refit every candidate (LOO, LOFO, bootstrap; minutes) and store "
                        "the result in data/candidates/, instead of reading it")
    p.add_argument("--only", default=None, metavar="KEYS",
                   help="with --recompute: recompute only these candidates (comma-separated keys) and merge them "
                        "into the stored table; the stored provenance lists the rows left stale")
    p.add_argument("--adopt", default=None, metavar="KEY",
                   help="refit the runnable candidate KEY and write it as data/params/NAME.toml (see --name); "
                        "prints the new set's Table 2")
    p.add_argument("--record-outcome", action="store_true",
                   help="write the selection rule's outcome into the [meta] of data/params/NAME.toml (see --name)")
    p.add_argument("--name", default=None, metavar="NAME",
                   help="with --adopt / --record-outcome: the set written (a letter, then letters, digits, _ or -); "
                        "default with --adopt KEY: KEY, refused if that set exists (give --name to overwrite it); "
                        f"with --record-outcome: the set of the nominal member of the family {OUTCOME_FAMILY}")
    p.add_argument("--readings", action="store_true",
                   help="print the readings of the paper's model against its simulated column (with --recompute: "
                        "refit them, store the table and write the best as data/params/paper.toml)")


add_arguments = arguments("source", "family", _own, "output")


_WRITERS = ("candidates", "adopt", "record_outcome", "readings")


def _check_modes(args: argparse.Namespace) -> str | None:
    """The one mode given (``candidates``, ``adopt``, ``record_outcome``, ``readings``) or None; refuses mixtures."""
    on = [m for m in _WRITERS if getattr(args, m, None) not in (None, False)]
    if len(on) > 1:
        raise ValueError(f"--{on[1].replace('_', '-')}: not with --{on[0].replace('_', '-')}; give one of "
                         "--candidates, --adopt, --record-outcome, --readings")
    mode = on[0] if on else None
    if getattr(args, "recompute", False) and mode not in ("candidates", "readings"):
        raise ValueError("--recompute: only with --candidates or --readings")
    if getattr(args, "only", None) is not None and not (mode == "candidates" and getattr(args, "recompute", False)):
        raise ValueError("--only: only with --candidates --recompute")
    if given(args, "name") and mode not in ("adopt", "record_outcome"):
        raise ValueError("--name: only with --adopt or --record-outcome")
    if mode is not None:
        if getattr(args, "family", None) is not None:
            raise ValueError(f"--family: not with --{mode.replace('_', '-')}; drop --family")
        if getattr(args, "protocol", None) is not None or getattr(args, "model", None) is not None:
            raise ValueError(f"--{mode.replace('_', '-')}: the candidates carry their own model and protocol; "
                             "drop --model/--protocol")
        for opt in ("--set", "--params"):
            if given(args, opt.lstrip("-")):
                raise ValueError(f"{opt}: not used with --{mode.replace('_', '-')} (the study's candidate models, "
                                 "whatever the set); remove it")
    return mode


def _candidates(args: argparse.Namespace):
    from ..studies import table2 as t2

    kw = {}
    if getattr(args, "only", None) is not None:
        allowed = list(t2.all_candidates())
        keys = [k.strip() for k in args.only.split(",") if k.strip()]
        bad = [k for k in keys if k not in allowed]
        if not keys or bad:
            raise ValueError(f"--only: {(bad or [args.only])[0][:40]!r} is not a candidate; allowed: "
                             + ", ".join(allowed))
        kw["keys"] = keys
    df, status = t2.candidates_table(recompute=bool(getattr(args, "recompute", False)), **kw)
    print(status, file=sys.stderr)
    return df[t2.CLI_COLUMNS]


def _readings(args: argparse.Namespace):
    from ..studies import readings

    if not getattr(args, "recompute", False):
        df, status = readings.readings_table()
    else:
        df, fits = readings.recompute_readings()
        best = str(df.iloc[0]["reading"])
        path = save_paper(fits[best], best)
        status = f"readings: recomputed ({len(df)} readings); the best, {best!r}, written to {Path(path).name}"
    print(status, file=sys.stderr)
    return df


def run(args: argparse.Namespace):
    """Table 2 of the chosen set, or with ``--candidates`` the model-selection table.

    Parameters
    ----------
    args : argparse.Namespace
        The set, ``--model``, ``--protocol``, ``--candidates``, ``--recompute`` and the output options.

    Returns
    -------
    pandas.DataFrame
        Table 2 (:data:`pneustudy.studies.table2.TABLE2_COLUMNS`, 11 rows; with ``--adopt``, of the
        set written), with ``--readings`` the readings table, with ``--record-outcome`` one row
        (``set``, ``outcome``) or, with ``--candidates``, ``pneustudy.studies.table2.CLI_COLUMNS``,
        one row per candidate;
        with ``--family``, a ``member`` column first and the 11 rows once per member (each
        member's set brings its own model).
    """
    prepare_out(args)
    mode = _check_modes(args)
    if mode == "candidates":
        return _candidates(args)
    if mode == "readings":
        return _readings(args)
    if mode == "adopt":
        from ..studies import table2 as t2

        name = args.name if args.name is not None else args.adopt
        adopt_candidate(args.adopt, args.name)
        print(f"table2: candidate {args.adopt!r} written to data/params/{name}.toml", file=sys.stderr)
        return t2.table2_frame(name)
    if mode == "record_outcome":
        import pandas as pd

        name = args.name if args.name is not None else outcome_set()
        said = record_outcome(name)
        print(f"table2: outcome written to data/params/{name}.toml", file=sys.stderr)
        return pd.DataFrame([{"set": name, "outcome": said}])
    from .. import params
    from ..studies import table2

    model, chosen = getattr(args, "model", None), getattr(args, "protocol", None)
    if getattr(args, "family", None) is None:
        name = source_name(args)
        return table2.table2_frame(name, model=model, protocol=fitted_protocol(name, chosen))
    family_or_set(args)  # refuses --set/--params beside --family
    fam = params.load_family(args.family)
    frames = []
    for member, info in fam.info.items():
        proto = fitted_protocol(info.set_name, chosen or info.protocol or None)
        frames.append((member, table2.table2_frame(info.set_name, model=model, protocol=proto).assign(protocol=proto)))
    return with_member(frames)


def fitted_protocol(name: str | None, given: str | None = None) -> str:
    """The protocol Table 2 is computed under: ``given`` (``--protocol``), else the one the set was
    fitted under (its ``[meta] protocol``), else ``'steady'``.

    Parameters
    ----------
    name : str or None
        Set name or TOML path (None: the default set).
    given : {'steady', 'paper'}, optional
    """
    if given is not None:
        return given
    from .. import calibrate, params

    proto = calibrate.read_meta(params.DEFAULT_SET if name is None else name).get("protocol", "steady")
    return proto if proto in ("steady", "paper") else "steady"


def adopt_candidate(key: str, name: str | None = None, *, starts: int | None = None, seed: int = 0,
                    table: pd.DataFrame | None = None) -> calibrate.FitResult:
    """Refit candidate ``key`` (its own procedure) and save it as ``data/params/NAME.toml`` (``--adopt KEY``).

    The saved set is a plain rig (``[meta] model = "linear"``; a loss-factor parameter is turned
    into ``rubber.b``; a model of the measurement is kept), with ``[meta]`` keys ``candidate``,
    ``protocol`` (the one it was fitted under) and what :func:`record_outcome` writes (the rule,
    its outcome, the candidate's row of the selection), so that every consumer runs the same rig.

    Parameters
    ----------
    key : str
        A runnable candidate (``pneustudy.studies.table2.RUNNABLE``).
    name : str, optional
        Set name; default ``key``, refused (``ValueError``) if that set exists, so that only a
        name given on purpose overwrites a set (a family member's, say).
    starts : int, optional
        Starts of the fit (default: the stored table's setting, else 3).
    seed : int
    table : pandas.DataFrame, optional
        The candidates table whose row is recorded (default the stored one).

    Returns
    -------
    pneustudy.calibrate.FitResult
        The refit (its ``pset`` is the saved set).
    """
    import dataclasses

    from .. import calibrate
    from ..mechanisms import with_eta
    from ..studies import table2 as t2

    if key not in t2.RUNNABLE:
        raise ValueError(f"key: {key!r} is not runnable by the toolbox; allowed: {', '.join(t2.RUNNABLE)}")
    if name is None:
        name = key
        if (_params.PARAMS_DIR / f"{name}.toml").exists():
            whose = _membership(name)
            raise ValueError(f"name: set {name!r} exists in data/params" + (f" ({whose})" if whose else "")
                             + f"; give it as the name (--name {name}) to overwrite it, or another name")
    calibrate.check_set_name(name)
    if table is None:
        table = t2.candidates_table()[0]
    if starts is None:
        starts = int(json.loads(t2.STORE_META.read_text())["settings"]["starts"]) if t2.STORE_META.exists() else 3
    c = t2.all_candidates()[key]
    res = t2.fit_candidate(c, "exp", starts=max(starts, c.min_starts), seed=seed)
    pset = res.pset
    fixed = {k: v for k, v in t2.FIXED.items() if k not in c.free and (k in c.model.extras or k in c.start)}
    if "rubber_eta100" in res.extras:
        pset = with_eta(pset, res.extras)
        if "rubber_eta100" in fixed:
            pset = pset.with_values({"rubber.b": pset.rubber.b}, source="assumed", note=(
                f"from the assumed loss factor {res.extras['rubber_eta100']:g} at 100 Hz and the calibrated "
                f"k_x (rubber.thickness), Eq 15 solved for b ({fixed['rubber_eta100'][1]})"))
    for k, (v, reason) in fixed.items():
        if k in c.start:
            pset = pset.with_values({k: v}, source="assumed", note=reason)
    if key in t2.MEASUREMENT_MODELS:
        model = c.model
    else:
        model = calibrate.LINEAR
        res = dataclasses.replace(res, extras={})
    res = dataclasses.replace(res, pset=pset, model=model)
    path = calibrate.save(res, name, description=(
        f"candidate '{key}' ({c.title}), fitted to the 11 experimental rows under the '{c.protocol}' protocol "
        "(log-ratio least squares); see the chapter 'Reconciling Table 2'"))
    append_meta(path, {"candidate": key, "protocol": c.protocol})
    record_outcome(name, table)  # the rule's outcome, the candidate's row and the description that says both
    return res


def outcome_set() -> str:
    """The set ``--record-outcome`` writes without ``--name``: that of the nominal member of :data:`OUTCOME_FAMILY`.

    Returns
    -------
    str
        A set name in ``data/params`` (``flanking`` as shipped).
    """
    fam = _params.load_family(OUTCOME_FAMILY)
    return fam.info[fam.nominal].set_name


def _membership(name: str) -> str:
    """``"member 'm' of the family 'f'"`` for each family member whose set is ``name``, joined; ``""`` if none."""
    found = []
    for f in _params.families():
        try:
            fam = _params.load_family(f)
        except ValueError:  # a family that does not load names no set here
            continue
        found += [f"member {m!r} of the family {f!r}" for m, s in fam.set_names().items() if s == name]
    return ", ".join(found)


def record_outcome(name: str | None = None, table: pd.DataFrame | None = None) -> str:
    """Write the rule's current outcome into a saved candidate set's ``[meta]`` (``--record-outcome``).

    Replaces ``selection`` (the candidate the rule adopts, or ``none``), ``rule``, ``outcome`` (the
    sentence of :func:`pneustudy.studies.table2.outcome`), the set's own row of the table (``loo_*``, ``lofo_*``,
    ``in_sample_within20``, ``n_starts``, ``at_bound``, ``profile_ok``) and ``description``
    (the candidate, the family member the set is, if any, and whether the rule adopts it); the
    fitted values are left as they are.

    Parameters
    ----------
    name : str, optional
        Set name in ``data/params`` whose ``[meta] candidate`` is a row of the table; default
        :func:`outcome_set`.
    table : pandas.DataFrame, optional
        The candidates table (default the stored one).

    Returns
    -------
    str
        The outcome sentence.
    """
    from .. import calibrate
    from ..io import write_atomic
    from ..studies import table2 as t2

    if name is None:
        name = outcome_set()
    if table is None:
        table = t2.candidates_table()[0]
    path = _params.PARAMS_DIR / f"{name}.toml"
    meta = calibrate.read_meta(name)
    key = meta.get("candidate")
    if not key or key not in set(table["candidate"]):
        raise ValueError(f"name: set {name!r} names no candidate of the table ([meta] candidate = {key!r})")
    winner = t2.adoption_rule(table)
    row = table.set_index("candidate").loc[key]
    said = t2.outcome(table)
    new = {"selection": winner if winner is not None else "none", "rule": t2.RULE_TEXT, "outcome": said,
           "n_starts": f"{int(row['n_starts'])}", "loo_max_err_pct": f"{row['loo_max_err_pct']:.4f}",
           "loo_within20": f"{int(row['loo_within20'])}", "lofo_max_err_pct": f"{row['lofo_max_err_pct']:.4f}",
           "lofo_within20": f"{int(row['lofo_within20'])}",
           "in_sample_within20": f"{int(row['in_sample_within20'])}",
           "at_bound": row["at_bound"] if isinstance(row["at_bound"], str) else "",
           "profile_ok": "" if row["profile_ok"] is None or (isinstance(row["profile_ok"], float)
                                                            and math.isnan(row["profile_ok"])) else str(row["profile_ok"])}
    c = t2.all_candidates()[key]
    whose = _membership(name)
    new["description"] = ((f"{whose}: " if whose else "")
                          + f"candidate '{key}' ({c.title}), fitted to the 11 experimental rows under the "
                          f"'{c.protocol}' protocol (log-ratio least squares); "
                          + ("adopted" if winner == key else "not adopted")
                          + f" by the selection rule as it stands ({said[0].lower() + said[1:].rstrip('.')}); "
                          "see the chapter 'Reconciling Table 2'")
    lines = path.read_text(encoding="utf-8").splitlines()
    start = lines.index("[meta]")
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("[")), len(lines))
    keep = [ln for ln in lines[start + 1:end] if ln.split("=", 1)[0].strip() not in new]
    q = {k: v.replace("\\", "\\\\").replace('"', '\\"') for k, v in new.items()}
    body = [f'{k} = "{v}"' for k, v in q.items()] + keep
    write_atomic(path, "\n".join(lines[:start + 1] + body + lines[end:]) + "\n")
    return said


def save_paper(result: calibrate.FitResult, reading: str) -> object:
    """Write a reading's fit as ``data/params/paper.toml`` (provenance ``calibrated`` vs the sim column; ``--readings --recompute``).

    Parameters
    ----------
    result : pneustudy.calibrate.FitResult
        Output of :func:`pneustudy.studies.readings.fit_reading`.
    reading : str
        Its key; recorded in ``[meta]`` with the protocol, friction and source.

    Returns
    -------
    pathlib.Path
    """
    from .. import calibrate, protocol
    from ..studies import readings

    rd = readings.READINGS[reading]
    note = (f"fitted to Table 2's simulated column only (reading '{reading}': {rd.title}; log-ratio least squares, "
            "studies.readings)")
    pset = result.pset
    if rd.source == "amplitude":
        pset = protocol.paper_source(pset)
    result.pset = pset
    path = calibrate.save(result, readings.PAPER_SET, note=note, description=(
        f"the paper's model (one moving mass m0, Eq 18-25), reading '{reading}' ({rd.title}), unstated rubber "
        "and friction values calibrated against Table 2's simulated column only"))
    append_meta(path, {"reading": reading, "protocol": rd.protocol, "friction_on": rd.friction_on,
                        "source": rd.source})
    return path


def append_meta(path: Path, extra: Mapping[str, str]) -> None:
    """Insert string keys into the ``[meta]`` table of a saved set, right after ``[meta]``.

    Parameters
    ----------
    path : pathlib.Path
    extra : mapping of str to str
    """
    from ..io import write_atomic

    lines = Path(path).read_text(encoding="utf-8").splitlines()
    i = lines.index("[meta]") + 1
    for k, v in extra.items():
        lines.insert(i, f'{k} = "{v}"')
        i += 1
    write_atomic(path, "\n".join(lines) + "\n")
