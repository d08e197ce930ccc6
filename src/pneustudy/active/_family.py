"""Closed-loop evaluation across plants: a family of parameter sets and the rubber's mismatch corners (private module).

A controller is designed once, on its design model (the nominal member of the family at the
operating point), and then run unchanged on every member and on the nominal plant with the
rubber's stiffness ``E``, damping coefficient ``b`` and fractional order ``alpha`` each moved
by ``+-frac`` (the eight corners of that box). Each point is also run with the passive
spring, so that every row says whether the controller made that plant worse. The runs go to
a process pool.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import pickle
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Sequence

import numpy as np

from .. import params as _params
from .._validate import check_array, check_range
from . import _evaluate
from ._plants import Plant, make_plant

#: Families known before :func:`pneustudy.params.load_family` exists: name -> member set
#: names, the nominal (design) member first. ``experiment``: the sets that explain the
#: experimental Table 2 in different ways (the flanking member's measurement-floor set, the payload on a
#: compliant mount, the paper's own model). Used only when ``params.load_family`` is absent.
PROVISIONAL_FAMILIES = {"experiment": ("flanking", "two_mass_phys", "paper")}

#: The rubber fields the mismatch moves, and the short names of their columns.
MISMATCH_FIELDS = {"rubber.E": "dE", "rubber.b": "db", "rubber.alpha": "dalpha"}

#: Least settling time (s) of a family evaluation, for every controller alike: an adaptive
#: design needs a few periods to identify the plant, and a real vibration lasts.
FAMILY_SETTLE_S = 3.0

#: Largest mismatch fraction accepted.
MAX_MISMATCH = 0.9

#: Columns of :func:`evaluate_family`, in order.
FAMILY_COLUMNS = ["member", "mismatch", "dE", "db", "dalpha", "freq_hz", "mass_kg", "pressure_bar", "controller",
                  "actuator", "T_pct", "T_payload_pct", "passive_T_pct", "above_passive_pt", "peak_force_n",
                  "peak_stroke_mm", "solve_ms_median", "violations", "fallbacks", "limit_hit", "failed", "error"]

#: Columns of :func:`worst_case`.
WORST_COLUMNS = ["freq_hz", "controller", "T_worst_pct", "worst_member", "worst_mismatch", "above_passive_worst_pt",
                 "points", "failed_points"]


def family_sets(family: Any) -> tuple[dict[str, _params.ParameterSet], str]:
    """The members of a family as ``{name: ParameterSet}`` and the name of the nominal one.

    Parameters
    ----------
    family : str, Mapping or sequence
        A family name (read by ``pneustudy.params.load_family`` when it exists, else one of
        ``PROVISIONAL_FAMILIES``); a mapping ``name -> ParameterSet`` (its ``nominal``
        attribute names the nominal member, else the first key); or a sequence of set names
        and/or :class:`~pneustudy.params.ParameterSet` (the first is nominal).

    Returns
    -------
    members : dict
        ``{member name: ParameterSet}`` in order.
    nominal : str
        Name of the design member.
    """
    if isinstance(family, str):
        loader = getattr(_params, "load_family", None)
        if callable(loader):
            return family_sets(loader(family))
        if family not in PROVISIONAL_FAMILIES:
            raise ValueError(f"family: {family!r} is unknown; allowed: {', '.join(PROVISIONAL_FAMILIES)}")
        return family_sets(list(PROVISIONAL_FAMILIES[family]))
    if isinstance(family, Mapping):
        members = {str(k): _as_set(v, f"family[{k!r}]") for k, v in family.items()}
        if not members:
            raise ValueError("family: no members; allowed a non-empty mapping of name -> ParameterSet")
        nominal = getattr(family, "nominal", None)
        if isinstance(nominal, _params.ParameterSet):
            nominal = next((k for k, v in members.items() if v == nominal), nominal.name)
        nominal = str(nominal) if nominal is not None else next(iter(members))
        if nominal not in members:
            raise ValueError(f"family: nominal member {nominal!r} is not a member; allowed: {', '.join(members)}")
        return members, nominal
    if isinstance(family, (list, tuple)):
        if not family:
            raise ValueError("family: no members; allowed a non-empty list of set names or ParameterSets")
        members = {}
        for i, v in enumerate(family):
            s = _as_set(v, f"family[{i}]")
            if s.name in members:
                raise ValueError(f"family[{i}]: member {s.name!r} given twice; allowed distinct names")
            members[s.name] = s
        return members, next(iter(members))
    raise ValueError(f"family: expected a name, a mapping or a list of sets, got {type(family).__name__}")


def _as_set(v: Any, what: str) -> _params.ParameterSet:
    if isinstance(v, _params.ParameterSet):
        return v
    if isinstance(v, str):
        return _params.load(v)
    raise ValueError(f"{what}: expected a set name or a ParameterSet, got {type(v).__name__}")


def mismatch_points(pset: _params.ParameterSet, frac: float) -> list[tuple[str, dict, _params.ParameterSet]]:
    """The nominal set with the rubber's ``E``, ``b`` and ``alpha`` each moved by ``+-frac``: the 8 corners.

    Parameters
    ----------
    pset : ParameterSet
        The nominal set.
    frac : float
        Relative change, in ``(0, MAX_MISMATCH]``.

    Returns
    -------
    list of (label, changes, ParameterSet)
        ``label`` like ``"E+20% b-20% a+20%"``; ``changes`` ``{"dE": +0.2, "db": -0.2, "dalpha": +0.2}``.
    """
    frac = check_range("mismatch", frac, 0, MAX_MISMATCH, lo_open=True)
    out = []
    for signs in itertools.product((1, -1), repeat=3):
        vals, ch = {}, {}
        for s, (key, short) in zip(signs, MISMATCH_FIELDS.items()):
            vals[key] = pset.get(key) * (1 + s * frac)
            ch[short] = s * frac
        if not 0 < vals["rubber.alpha"] < 2:
            raise ValueError(f"mismatch: {frac:g} moves rubber.alpha of {pset.name!r} to {vals['rubber.alpha']:g}; "
                             f"allowed fractions keep it in (0, 2), here < {min(2 / pset.rubber.alpha - 1, 1):g}")
        label = " ".join(f"{n}{'+' if s > 0 else '-'}{100 * frac:g}%" for n, s in zip(("E", "b", "a"), signs))
        out.append((label, ch, pset.with_values(vals, note=f"mismatch {label}")))
    return out


#: The structural fields of a plant that a family member brings (a compliant mount); every other
#: field with a default is a limit or a sensor, kept from the given plant.
_STRUCTURAL = ("m_payload", "k_mount", "c_mount")


def plant_limits(plant: Plant) -> dict:
    """The actuator, limit and sensor fields of ``plant`` (what :func:`pneustudy.active.make_plant` takes).

    Parameters
    ----------
    plant : Plant
    """
    return {f.name: getattr(plant, f.name) for f in dataclasses.fields(plant)
            if (f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING)
            and f.name not in _STRUCTURAL}


def plants_for(plant: Plant, family: Any = None, mismatch: float | None = None
               ) -> list[tuple[str, str, dict, Plant]]:
    """The plants a family x mismatch evaluation runs on: ``(member, mismatch label, changes, plant)``.

    Parameters
    ----------
    plant : Plant
        Gives the actuator, its limits, the sensors and the operating point; without a
        family its set is the nominal one.
    family : optional
        See :func:`family_sets`.
    mismatch : float, optional
        See :func:`mismatch_points`.

    Returns
    -------
    list of tuple
        The nominal member first (mismatch ``"0"``), then the other members, then the corners.
    """
    m, pb, lim = plant.mass_kg, plant.pressure_bar, plant_limits(plant)
    zero = {v: 0.0 for v in MISMATCH_FIELDS.values()}
    if family is None:
        members, nominal = {plant.params.name: plant.params}, plant.params.name
    else:
        members, nominal = family_sets(family)
    order = [nominal] + [k for k in members if k != nominal]
    out = [(k, "0", zero, make_plant(plant.actuator, m, pb, params=members[k], **lim)) for k in order]
    if mismatch is not None:
        for label, ch, s in mismatch_points(members[nominal], mismatch):
            out.append((nominal, label, ch, make_plant(plant.actuator, m, pb, params=s, **lim)))
    return out


def design_plant(plant: Plant, family: Any = None) -> Plant:
    """The plant a controller is designed on: the nominal member at ``plant``'s point and limits.

    Parameters
    ----------
    plant : Plant
    family : optional
        See :func:`family_sets`; None: ``plant`` itself.
    """
    if family is None:
        return plant
    members, nominal = family_sets(family)
    return make_plant(plant.actuator, plant.mass_kg, plant.pressure_bar, params=members[nominal], **plant_limits(plant))


# -------------------------------------------------------------------------------------------
# one run (in a worker process)
# -------------------------------------------------------------------------------------------

_DESIGNED: dict = {}


def controller_in_worker(spec):
    """The controller of a task: designed (by name) or unpickled once per worker process.

    Parameters
    ----------
    spec : tuple
        ``("name", (name, options, design plant))`` or ``("object", pickled controller)``.
    """
    kind, payload = spec
    if kind == "object":
        key = ("object", payload)
        if key not in _DESIGNED:
            _DESIGNED[key] = pickle.loads(payload)
        return _DESIGNED[key]
    name, options, dplant = payload
    key = ("name", name, repr(sorted(options.items())), pickle.dumps(dplant))
    if key not in _DESIGNED:
        from ._registry import make_controller

        _DESIGNED[key] = make_controller(name, dplant, **options)
    return _DESIGNED[key]


def limit_report(plant: Plant, ts) -> tuple[int, str]:
    """Samples beyond a limit in a closed-loop trace and which limits they were.

    Parameters
    ----------
    plant : Plant
    ts : pandas.DataFrame
        :func:`pneustudy.active.closed_loop`'s ``timeseries``.

    Returns
    -------
    count : int
        Samples with ``|z| > stroke``, ``|force| > f_max`` (force actuator) or the chamber
        pressure outside ``(p_atm, p_supply)`` (valve).
    which : str
        ``"stroke"``, ``"force"``, ``"pressure"`` joined by ``+``, or ``""``.
    """
    hits = {"stroke": int(np.sum(np.abs(ts["z"].to_numpy()) > plant.stroke))}
    hits.update(plant.actuator.limit_hits(plant.rig, ts["force_n"].to_numpy(), ts["p_abs"].to_numpy()))
    return sum(hits.values()), "+".join(k for k, v in hits.items() if v)


def payload_T(res) -> float:
    """Transmissibility at the payload (%): the payload's velocity over the bogie's in the window.

    Equal to ``T_pct`` without a compliant mount.

    Parameters
    ----------
    res : ClosedLoopResult
    """
    ts, s = res.timeseries, res.summary
    t = ts["t"].to_numpy()
    w = t > s["settle_s"] + 0.5 * (t[1] - t[0])
    vp, vi = ts["vp"].to_numpy()[w], ts["vi"].to_numpy()[w]
    return 100.0 * math.sqrt(np.mean(vp**2) / np.mean(vi**2))


def run_point(task: dict) -> dict:
    """One closed-loop run of a family evaluation; a failed run is a row with ``failed`` True.

    Parameters
    ----------
    task : dict
        ``plant``, ``spec`` (the controller), ``freq``, ``amplitude``, ``seed``, ``noise``, ``settle`` and the
        row labels ``member``, ``mismatch``, ``changes``.

    Returns
    -------
    dict
        A row of ``FAMILY_COLUMNS`` without the passive columns.
    """
    from ..rig import RigError

    Sine, closed_loop, default_times = _evaluate.Sine, _evaluate.closed_loop, _evaluate.default_times

    plant = task["plant"]
    ctl = controller_in_worker(task["spec"])
    row = {"member": task["member"], "mismatch": task["mismatch"], **task["changes"], "freq_hz": task["freq"],
           "mass_kg": plant.mass_kg, "pressure_bar": plant.pressure_bar, "controller": task["name"],
           "actuator": plant.actuator.name}
    try:
        s_def, m_def = default_times(task["freq"])
        settle = max(s_def, task["settle"])
        res = closed_loop(plant, ctl, Sine(task["freq"], task["amplitude"]), seed=task["seed"], noise=task["noise"],
                          name=task["name"], settle=settle, duration=settle + m_def)
    except (RigError, RuntimeError, FloatingPointError) as e:
        row.update(T_pct=math.nan, T_payload_pct=math.nan, peak_force_n=math.nan, peak_stroke_mm=math.nan,
                   solve_ms_median=math.nan, violations=-1, fallbacks=int(getattr(ctl, "failures", 0) or 0),
                   limit_hit="end stop" if isinstance(e, RigError) else "", failed=True,
                   error=str(e).splitlines()[0][:200])
        return row
    s = res.summary
    viol, which = limit_report(plant, res.timeseries)
    fb = int(s["failures"])
    Tp = payload_T(res)
    row.update(T_pct=s["T_pct"], T_payload_pct=Tp, peak_force_n=s["peak_force_n"],
               peak_stroke_mm=s["peak_stroke_mm"], solve_ms_median=s["solve_ms_median"], violations=viol,
               fallbacks=fb, limit_hit=which, failed=bool(viol or fb or not math.isfinite(Tp)), error="")
    return row


def controller_spec(controller: Any, dplant: Plant, options: dict | None) -> tuple[tuple, str]:
    if isinstance(controller, str):
        return ("name", (controller, dict(options or {}), dplant)), controller
    if options:
        raise ValueError("options: only with a controller given by name")
    name = getattr(controller, "name", "controller")
    try:
        return ("object", pickle.dumps(controller)), name
    except Exception as e:  # noqa: BLE001 - any pickling failure
        raise ValueError(f"controller: {name!r} cannot be sent to a worker process ({type(e).__name__}); "
                         "allowed a built-in name or a picklable controller") from None


def default_jobs() -> int:
    """Worker processes by default: the CPUs this process may use (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def evaluate_family(plant: Plant, controller: Any, freqs_hz: Sequence[float] | float, *, family: Any = None,
                    mismatch: float | None = None, amplitude: float = 5e-3, seed: int = 0, noise: bool = True,
                    options: dict | None = None, n_jobs: int | None = None, passive: bool = True,
                    settle: float = FAMILY_SETTLE_S):
    """One controller, designed once on the nominal member, run on every member and mismatch corner.

    Parameters
    ----------
    plant : Plant
        Actuator, limits, sensors and operating point (its set is the nominal one when
        ``family`` is None).
    controller : str or controller
        A built-in name (designed on :func:`design_plant` with ``options``) or a controller
        designed by the caller (it must pickle: it is sent to the worker processes).
    freqs_hz : array_like
        Frequencies (Hz).
    family : optional
        See :func:`family_sets`.
    mismatch : float, optional
        See :func:`mismatch_points`.
    amplitude : float
        Bogie displacement amplitude (m).
    seed : int
        Sensor noise seed (the same for every run).
    noise : bool
        Add sensor noise.
    options : dict, optional
        Keyword arguments of a built-in controller.
    n_jobs : int, optional
        Worker processes (default ``default_jobs``); 1 runs in this process.
    passive : bool
        Also run the passive spring at every point (``passive_T_pct``, ``above_passive_pt``).
    settle : float
        Least settling time (s) before the measuring window, for every run alike (the window
        itself and a longer settling at low frequencies from :func:`pneustudy.active.default_times`).

    Returns
    -------
    pandas.DataFrame
        ``FAMILY_COLUMNS``, one row per point and frequency; ``T_payload_pct`` is T at
        the payload (at the platform without a mount); ``failed`` is True for a run with a
        limit violation, a fallback of the controller or an end stop (never a result).
    """
    import pandas as pd

    if not isinstance(plant, Plant):
        raise ValueError(f"plant: expected a Plant, got {type(plant).__name__}")
    f = check_array("freqs_hz", freqs_hz, positive=True)
    if n_jobs is None:
        n_jobs = default_jobs()
    if isinstance(n_jobs, bool) or int(n_jobs) != n_jobs or n_jobs < 1:
        raise ValueError(f"n_jobs: {n_jobs!r} is out of range; allowed an integer >= 1")
    settle = check_range("settle", settle, 0, 60, unit="s")
    dplant = design_plant(plant, family)
    spec, name = controller_spec(controller, dplant, options)
    points = plants_for(plant, family, mismatch)
    tasks = []
    for member, label, ch, pl in points:
        for fi in f:
            base = dict(plant=pl, freq=float(fi), amplitude=amplitude, seed=seed, noise=noise, member=member,
                        mismatch=label, changes=ch, settle=settle)
            tasks.append(dict(base, spec=spec, name=name, role="ctl"))
            if passive:
                tasks.append(dict(base, spec=("name", ("passive", {}, dplant)), name="passive", role="ref"))
    rows = _run_all(tasks, int(n_jobs))
    for r, t in zip(rows, tasks):
        r["_role"] = t["role"]
    df = pd.DataFrame(rows)
    if passive:
        key = ["member", "mismatch", "freq_hz"]
        pas = df[df["_role"] == "ref"][key + ["T_payload_pct"]].rename(
            columns={"T_payload_pct": "passive_T_pct"})
        df = df[df["_role"] == "ctl"].merge(pas, on=key, how="left")
        df["above_passive_pt"] = df["T_payload_pct"] - df["passive_T_pct"]
    else:
        df["passive_T_pct"] = math.nan
        df["above_passive_pt"] = math.nan
    return df[FAMILY_COLUMNS].reset_index(drop=True)


def evaluate(plant: Plant, controller: Any, freqs_hz: Sequence[float] | float, *, family: Any = None,
             mismatch: float | None = None, **options: Any):
    """Transmissibility and effort of one controller at each frequency, on one plant or across plants.

    Without ``family`` and ``mismatch``: the one-plant table (nonlinear closed loop, one row
    per frequency; keywords ``amplitude``, ``seed``, ``noise``, ``extra``, ``name``).

    Parameters
    ----------
    plant : Plant
    controller : controller, callable or str
        Across plants best a built-in name: it is designed once on the nominal member.
    freqs_hz : array_like
        Excitation frequencies (Hz).
    family : optional
        Evaluate across plants: a family name, a mapping ``name -> ParameterSet`` or a list
        of sets (see :func:`family_sets`); the controller runs on every member.
    mismatch : float, optional
        Evaluate across plants: also on the nominal set with the rubber's ``E``, ``b`` and
        ``alpha`` each moved by ``+-mismatch`` (the 8 corners).
    **options
        One plant: ``amplitude``, ``seed``, ``noise``, ``extra``, ``name``. Across plants:
        the keywords of :func:`evaluate_family` (``amplitude``, ``seed``, ``noise``,
        ``options``, ``n_jobs``, ``passive``, ``settle``).

    Returns
    -------
    pandas.DataFrame
        ``COLUMNS`` (+ ``EXTRA_COLUMNS``), one row per frequency; across plants
        ``FAMILY_COLUMNS``, one row per point and frequency (``member``, ``mismatch``).
    """
    if family is None and mismatch is None:
        if isinstance(controller, str):
            raise ValueError(f"controller: a name ({controller!r}) only with family or mismatch; "
                             "allowed a designed controller (pneustudy.active.make_controller)")
        bad = sorted(set(options) - {"amplitude", "seed", "noise", "extra", "name"})
        if bad:
            raise ValueError(f"{bad[0]}: only with family or mismatch; allowed here amplitude, seed, noise, extra, name")
        return _evaluate.evaluate(plant, controller, freqs_hz, **options)
    bad = sorted(set(options) - {"amplitude", "seed", "noise", "options", "n_jobs", "passive", "settle"})
    if bad:
        raise ValueError(f"{bad[0]}: not with family/mismatch; allowed amplitude, seed, noise, options, n_jobs, "
                         "passive, settle")
    return evaluate_family(plant, controller, freqs_hz, family=family, mismatch=mismatch, **options)


def _run_all(tasks: list[dict], n_jobs: int) -> list[dict]:
    # the slowest runs (lowest frequencies) first, so the pool ends together
    return run_all(run_point, tasks, n_jobs, key=lambda t: t["freq"])


def run_all(fn, tasks: list[dict], n_jobs: int, key=None) -> list[dict]:
    """``[fn(t) for t in tasks]`` in a process pool of ``n_jobs`` (results in order).

    Parameters
    ----------
    fn : callable
        A module-level function (it is sent to the workers).
    tasks : list of dict
    n_jobs : int
        Worker processes; 1 runs here.
    key : callable, optional
        Orders the submission (the slowest first).

    Returns
    -------
    list
    """
    if n_jobs == 1 or len(tasks) == 1:
        return [fn(t) for t in tasks]
    order = sorted(range(len(tasks)), key=(lambda i: key(tasks[i])) if key else None)
    out: list[dict | None] = [None] * len(tasks)
    with ProcessPoolExecutor(max_workers=n_jobs) as ex:
        futs = {ex.submit(fn, tasks[i]): i for i in order}
        try:
            for fut in as_completed(futs):
                out[futs[fut]] = fut.result()
        except BaseException:
            # Ctrl-C or a failed run: drop what is pending and end the running workers (a run
            # can take seconds; they must not outlive the command)
            for fut in futs:
                fut.cancel()
            for proc in list(getattr(ex, "_processes", {}).values()):
                proc.terminate()
            ex.shutdown(wait=False, cancel_futures=True)
            raise
    return out  # type: ignore[return-value]


def worst_case(table) -> Any:
    """Worst point of a family evaluation at each frequency (and controller).

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`evaluate_family`'s table.

    Returns
    -------
    pandas.DataFrame
        ``WORST_COLUMNS``: the largest ``T_payload_pct`` over the points that did not fail
        and where it is, the largest excess over passive, the number of points and of failed ones.
    """
    import pandas as pd

    rows = []
    for (fz, c), g in table.groupby(["freq_hz", "controller"], sort=True):
        ok = g[~g["failed"].astype(bool)]
        if len(ok):
            i = ok["T_payload_pct"].idxmax()
            worst = dict(T_worst_pct=float(ok.loc[i, "T_payload_pct"]), worst_member=ok.loc[i, "member"],
                         worst_mismatch=ok.loc[i, "mismatch"],
                         above_passive_worst_pt=float(ok["above_passive_pt"].max()))
        else:
            worst = dict(T_worst_pct=math.nan, worst_member="", worst_mismatch="", above_passive_worst_pt=math.nan)
        rows.append(dict(freq_hz=fz, controller=c, **worst, points=len(g), failed_points=int(g["failed"].sum())))
    return pd.DataFrame(rows, columns=WORST_COLUMNS)
