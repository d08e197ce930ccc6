"""Global sensitivity of the transmissibility to the unreported parameters (Sobol indices).

:func:`sobol` estimates the first-order (``S1``) and total (``ST``) Sobol indices of ``T``
(Eq 28, in %) at chosen frequencies, one operating point (payload, absolute pressure), to the
parameters and ranges of a TOML file (default ``data/sensitivity/ranges.toml``, one note per
range; :func:`load_ranges`). The design is Saltelli's (SALib ``sobol`` sampling, scrambled
Sobol' sequence, seeded): ``N (k + 2)`` parameter points for ``k`` parameters and ``N`` base
samples (a power of two), each simulated at every frequency by the **nonlinear** rig
(the batch runner of :func:`pneustudy.simulate.sweep`), or by the exact linear model for a
quick look (``model='linear'``). Indices and their bootstrap confidence intervals (95 %,
seeded) come from SALib's ``sobol.analyze``.

``S1`` is the share of the variance of ``T`` that a parameter explains alone, ``ST`` the
share it explains with all its interactions; ``ST - S1`` measures the interactions, and a
parameter with ``ST ~ 0`` can be fixed anywhere in its range.

The ranges follow the set
-------------------------
A range belongs to a *part* of the rig (:data:`PARTS`): the payload mount
(``rig.mount_stiffness``, ``rig.mount_damping_ratio``) exists only in a set with
``rig.mount_stiffness > 0``, the parallel support path only with ``rig.support_stiffness > 0``,
the bearing friction only with ``rig.friction > 0``. Sampling a part the set does not have
would analyse a different rig, so :func:`resolve` leaves the default file's ranges for absent
parts out (and says which, :attr:`SobolResult.left_out`) and refuses a range of the user's
own file for an absent part (``ValueError``, one line; the CLI exits 2).

A range may be **relative** (``relative = true``: ``lo`` and ``hi`` are factors of the set's
value) and may be on a **product** of fields, ``"rubber.E*rubber.thickness"``: only the product
enters the model (Eq 17), and a calibration that fits the thickness with ``E`` fixed fixes the
product, not the factors. The product is sampled (a relative range, about the set's product);
a sample moves the first factor, ``E = P / thickness``, and leaves the others at the set's
values.

Runs that hit an end stop or do not settle
------------------------------------------
Every run has a status (:data:`STATUS`): ``settled``; ``unsettled`` (the per-period ``T``
still changed by more than the simulator's tolerance after the auto-extension to 8x the
default duration; its ``T`` over the last periods is used, as :func:`pneustudy.simulate.simulate`
reports it); ``endstop`` (the platform reached an end stop, or the state left the admissible
region: ``T`` is not defined). Nothing is dropped: a frequency at which some samples hit an
end stop is analysed, and the counts are columns of the result (``n_endstop``,
``n_unsettled``).

The Saltelli estimator needs an output at every point, so an end-stop sample enters as a
**censored** value: ``T`` clipped to ``T_cap``, the largest ``T`` of the samples of that
frequency that stayed within the stroke. An end stop is reached by a response larger than
the stroke allows, so the clipped value keeps the samples' order (an end-stop sample ranks at
the top) without inventing a number beyond what was observed; the indices are those of the
output ``min(T, T_cap)``, i.e. of ``T`` where it is defined and of "at least the largest
defined response" where it is not. Which parameters drive the end stops is reported
separately: ``ST_endstop`` is the total index of the end-stop indicator (1 for an end-stop
sample, 0 otherwise), NaN when no sample reached one. With more than :data:`MAX_ENDSTOP_SHARE`
of a frequency's samples at an end stop the censored output is mostly the cap and its indices
say little; :func:`sobol` still returns them and the count says so.

``settle='flag'`` (default) keeps an unsettled run after the auto-extension; the simulator's
own last resort (running again for as long as the rig's slowest linear mode needs to decay,
up to 300 s; ``settle='decay'``) made the whole analysis about 3.3 times slower and changed
``T`` of the flagged runs by at most 0.5 % (measured on the default ranges and set, 16 base
samples at 3, 10, 20, 40 and 100 Hz; a test checks 2 % at 10 Hz).

Execution
---------
The points are split into tasks of about :data:`TASK_SECONDS` of compiled work (from the
steps per point at the given frequencies); each task is one call of the batch runner
(every frequency, one compiled call per task) submitted to a
:class:`concurrent.futures.Executor`: none (serial, in this process), a process pool, or a
dask cluster (:func:`executor`: a ``dask.distributed.LocalCluster`` of ``workers``
processes, or an existing scheduler at ``tcp://host:port``). The operating point is sent to a
dask cluster once (scattered to every worker); a task carries its array of values. On a
cluster a worker that dies is replaced and its tasks are run again by the scheduler, and
since every run is deterministic the indices do not change. A progress bar on stderr counts
the runs.

Examples
--------
>>> from pneustudy import sensitivity
>>> res = sensitivity.sobol([3.0, 40.0], mass_kg=10, pressure_bar=1.2, n=64)   # doctest: +SKIP
>>> res.indices                                                               # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import math
import sys
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterator, Literal, Mapping, Sequence

import numpy as np

from . import units
from ._validate import check_range
from ._files import check_keys, read_toml
from .params import DATA_DIR, SPECS, ParameterSet

__all__ = ["Range", "SobolResult", "RANGES_FILE", "COLUMNS", "EXECUTORS", "MAX_SAMPLES", "PARTS", "STATUS",
           "TASK_SECONDS", "MAX_ENDSTOP_SHARE", "load_ranges", "resolve", "sample", "evaluate", "sobol",
           "executor", "family_members", "censor"]

RANGES_FILE = DATA_DIR / "sensitivity" / "ranges.toml"
#: Columns of :attr:`SobolResult.indices`.
COLUMNS = ["freq_hz", "parameter", "S1", "S1_conf", "ST", "ST_conf", "n_runs", "n_endstop", "n_unsettled",
           "ST_endstop"]
EXECUTORS = ("serial", "process", "dask")
#: Largest number of base samples :func:`sobol` accepts without ``allow_large=True``.
MAX_SAMPLES = 1024
#: Status codes of a run in :attr:`SobolResult.status`.
STATUS = {0: "settled", 1: "unsettled", 2: "endstop"}
#: Aimed compiled work of one task (s): long enough that shipping it costs little, short
#: enough that two workers end together and Ctrl-C does not wait long.
TASK_SECONDS = 0.1
#: Cost of one nominal step of the rig (s) for sizing the tasks, the auto-extension of the
#: unsettled runs included (measured on the default ranges: a point at 3, 10, 20, 40 and 100 Hz,
#: about 33 000 nominal steps, costs 10-40 ms of compiled work depending on the machine's load);
#: its accuracy only shifts the task length.
STEP_SECONDS = 3.0e-7
#: Run options :func:`evaluate` passes on to the simulator (those of :func:`pneustudy.simulate.sweep`).
RUN_OPTIONS = frozenset({"duration", "dt", "steps_per_period", "tol", "discard", "start", "friction_on",
                         "friction_model", "v_smooth", "inlet_damping", "stroke", "scheme", "memory", "auto_extend"})
#: Above this share of end-stop samples at a frequency its censored indices say little (module doc).
MAX_ENDSTOP_SHARE = 0.25

#: The parts of the rig a range can belong to: field -> (part, whether a set has it, what
#: the set says when it does not).
PARTS: dict[str, tuple[str, Callable[[ParameterSet], bool], str]] = {
    "rig.mount_stiffness": ("compliant payload mount", lambda p: p.rig.has_mount, "rig.mount_stiffness = 0"),
    "rig.mount_damping_ratio": ("compliant payload mount", lambda p: p.rig.has_mount, "rig.mount_stiffness = 0"),
    "rig.support_stiffness": ("parallel support path", lambda p: p.rig.support_stiffness > 0,
                              "rig.support_stiffness = 0"),
    "rig.friction": ("bearing friction", lambda p: p.rig.friction > 0, "rig.friction = 0"),
}


@dataclass(frozen=True)
class Range:
    """Sampling range of one parameter, or of a product of parameters.

    Attributes
    ----------
    key : str
        ``'section.field'`` of :data:`pneustudy.params.SPECS`, or a product of such fields
        ``'rubber.E*rubber.thickness'``.
    lo, hi : float
        Bounds in SI (of the product for a product), ``lo < hi``; factors of the set's value
        when ``relative``.
    log : bool
        Sample uniformly in ``log10`` (needs ``lo > 0``).
    unit : str
        Unit of the file (for display).
    note : str
        Why this range.
    relative : bool
        ``lo``, ``hi`` are factors of the set's value (:func:`resolve` makes them absolute).
    """

    key: str
    lo: float
    hi: float
    log: bool
    unit: str
    note: str
    relative: bool = False

    @property
    def factors(self) -> tuple[str, ...]:
        """The fields of the key, ``('rubber.E', 'rubber.thickness')`` for a product."""
        return tuple(self.key.split("*"))

    @property
    def field(self) -> str:
        """The set field a sample moves (the first factor of a product)."""
        return self.factors[0]

    def value_of(self, p: ParameterSet) -> float:
        """The set's value of the key (the product of its factors), SI.

        Parameters
        ----------
        p : ParameterSet
            A set.
        """
        return math.prod(p.get(k) for k in self.factors)

    def to_internal(self) -> tuple[float, float]:
        """Bounds in the sampling coordinate (``log10`` or plain SI)."""
        return (math.log10(self.lo), math.log10(self.hi)) if self.log else (self.lo, self.hi)

    def from_internal(self, u: np.ndarray) -> np.ndarray:
        """SI values from sampling coordinates.

        Parameters
        ----------
        u : numpy.ndarray
            Values in the sampling coordinate.
        """
        return 10.0 ** u if self.log else u

    def field_values(self, values: np.ndarray, p: ParameterSet) -> np.ndarray:
        """Values of :attr:`field` that give the sampled ``values`` of the key at set ``p``.

        Parameters
        ----------
        values : numpy.ndarray
            Sampled values of the key (SI).
        p : ParameterSet
            The set (the other factors of a product keep its values).
        """
        rest = math.prod(p.get(k) for k in self.factors[1:]) if len(self.factors) > 1 else 1.0
        return np.asarray(values, float) / rest


def _number(key: str, b: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"ranges.{key}.{b}: must be a finite number, got {v!r}")
    return float(v)


def load_ranges(path: str | Path | None = None) -> list[Range]:
    """Read a ranges TOML (default ``RANGES_FILE``, ``data/sensitivity/ranges.toml``).

    ``[ranges]`` maps ``"section.field"`` (or a product ``"a.x*b.y"``) to
    ``{ lo, hi, unit, scale, note, relative }``; ``scale`` is ``"linear"`` (default) or
    ``"log"``; ``relative = true`` makes ``lo``, ``hi`` factors of the set's value (unit
    ``"-"``), and a product needs it.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The TOML file.

    Raises
    ------
    ValueError
        Malformed file, unknown parameter or unit, ``lo >= hi``, a bound outside the
        parameter's allowed range, a log range with ``lo <= 0``, a product that is not
        relative, or a missing note.
    """
    data, path = read_toml(path if path is not None else RANGES_FILE, "ranges", "a ranges")
    table = data.get("ranges")
    if not isinstance(table, Mapping) or not table:
        raise ValueError(f"ranges: {path.name} needs a non-empty [ranges] table")
    out = []
    for key, e in table.items():
        factors = key.split("*")
        for fk in factors:
            section, _, name = fk.partition(".")
            if section not in SPECS or name not in SPECS[section]:
                raise ValueError(f"ranges.{key}: unknown parameter {fk!r}; allowed section.field of "
                                 "pneustudy.params.SPECS, or a product of them joined by '*'")
        if len(set(factors)) != len(factors):
            raise ValueError(f"ranges.{key}: a product names a field twice")
        check_keys(e, ("lo", "hi", "unit", "scale", "note", "relative"), f"ranges.{key}")
        if not isinstance(e, Mapping) or "lo" not in e or "hi" not in e:
            raise ValueError(f"ranges.{key}: must be a table {{ lo, hi, unit, scale, note }}")
        relative = e.get("relative", False)
        if not isinstance(relative, bool):
            raise ValueError(f"ranges.{key}.relative: must be true or false, got {relative!r}")
        if len(factors) > 1 and not relative:
            raise ValueError(f"ranges.{key}: a range on a product needs relative = true "
                             "(lo, hi as factors of the set's product)")
        section, _, name = factors[0].partition(".")
        spec = SPECS[section][name]
        if relative:
            unit = e.get("unit", "-")
            if unit != "-":
                raise ValueError(f"ranges.{key}.unit: a relative range is in factors of the set's value; "
                                 f"allowed unit '-', got {unit!r}")
            lo, hi = (_number(key, b, e[b]) for b in ("lo", "hi"))
            if not lo > 0:
                raise ValueError(f"ranges.{key}.lo: a relative range needs factors > 0, got {e['lo']!r}")
        else:
            unit = e.get("unit", spec.unit)
            units.check_unit(unit, spec.unit, f"ranges.{key}")
            lo, hi = (units.to_si(_number(key, b, e[b]), unit) for b in ("lo", "hi"))
        if not lo < hi:
            raise ValueError(f"ranges.{key}: lo = {e['lo']!r} is not below hi = {e['hi']!r} {unit}; need lo < hi")
        if not relative:
            _check_spec(key, lo, hi)
        scale = e.get("scale", "linear")
        if scale not in ("linear", "log"):
            raise ValueError(f"ranges.{key}.scale: {scale!r} is not allowed; allowed 'linear', 'log'")
        if scale == "log" and lo <= 0:
            raise ValueError(f"ranges.{key}: a log range needs lo > 0, got {e['lo']!r}")
        note = e.get("note", "")
        if not isinstance(note, str) or not note.strip():
            raise ValueError(f"ranges.{key}.note: every range needs a note saying why")
        out.append(Range(key, lo, hi, scale == "log", unit, note, relative))
    return out


def _check_spec(key: str, lo: float, hi: float, where: str = "") -> None:
    section, _, name = key.partition(".")
    spec = SPECS[section][name]
    for b, v in (("lo", lo), ("hi", hi)):
        try:
            check_range(f"ranges.{key}.{b}", v, spec.lo, spec.hi, lo_open=spec.lo_open, hi_open=spec.hi_open,
                        unit=spec.unit)
        except ValueError as exc:
            raise ValueError(str(exc) + where) from None


def resolve(ranges: Sequence[Range], p: ParameterSet, *, strict: bool = True) -> tuple[list[Range], list[str]]:
    """The ranges that apply to set ``p``, absolute (module doc, *The ranges follow the set*).

    Parameters
    ----------
    ranges : sequence of Range
        From :func:`load_ranges`.
    p : ParameterSet
        The set (an operating point of it).
    strict : bool
        Refuse a range for a part the set does not have (a user's file); ``False`` leaves it
        out (the default file, written for every set).

    Returns
    -------
    (list of Range, list of str)
        The ranges with absolute SI bounds, and the keys left out with the reason.

    Raises
    ------
    ValueError
        ``strict`` and a range for an absent part; a relative range of a field the set has at
        0; bounds of the moved field outside its allowed range.
    """
    keep, left = [], []
    for r in ranges:
        absent = [(k, PARTS[k]) for k in r.factors if k in PARTS and not PARTS[k][1](p)]
        if absent:
            k, (part, _, says) = absent[0]
            msg = f"set {p.name!r} has no {part} ({says})"
            if strict:
                raise ValueError(f"ranges.{r.key}: {msg}; remove the range or use a set with one")
            left.append(f"{r.key}: {msg}")
            continue
        if r.relative:
            v0 = r.value_of(p)
            if not v0 > 0:
                raise ValueError(f"ranges.{r.key}: relative to the set's value, which is {v0:g}; "
                                 "give an absolute range (relative = false)")
            r = replace(r, lo=r.lo * v0, hi=r.hi * v0, relative=False)
        flo, fhi = r.field_values(np.array([r.lo, r.hi]), p)
        _check_spec(r.field, float(flo), float(fhi), f" (range {r.key} at set {p.name!r})")
        if r.field == "rig.platform_mass" and p.rig.has_mount and not flo > 0:
            raise ValueError(f"ranges.{r.key}.lo: must be > 0 with a compliant mount (set {p.name!r}); "
                             "allowed (0, 1000] kg")
        keep.append(r)
    if not keep:
        raise ValueError(f"ranges: none applies to set {p.name!r} (" + "; ".join(left) + ")")
    return keep, left


def _problem(ranges: Sequence[Range]) -> dict[str, Any]:
    return {"num_vars": len(ranges), "names": [r.key for r in ranges],
            "bounds": [list(r.to_internal()) for r in ranges]}


def check_samples(n: int, allow_large: bool) -> int:
    """The sample count ``n`` if it is a power of two >= 2 (and at most :data:`MAX_SAMPLES` unless allowed).

    Parameters
    ----------
    n : int
        Base samples of the Saltelli design.
    allow_large : bool
        Accept ``n > MAX_SAMPLES`` (the CLI's ``--yes``).

    Returns
    -------
    int
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2 or (int(n) & (int(n) - 1)):
        raise ValueError(f"samples: {n!r} is not allowed; allowed a power of two >= 2 (e.g. 64, 1024)")
    if n > MAX_SAMPLES and not allow_large:
        raise ValueError(f"samples: {n} is above {MAX_SAMPLES}; allowed at most {MAX_SAMPLES} without --yes")
    return int(n)


def sample(ranges: Sequence[Range], n: int, *, seed: int = 0, allow_large: bool = False) -> np.ndarray:
    """Saltelli points (SI), ``N (k + 2)`` rows, one column per range (SALib, first and total order).

    Parameters
    ----------
    ranges : sequence of Range
        Absolute ranges (:func:`resolve`; a relative range is sampled in its factors).
    n : int
        Base samples, a power of two.
    seed : int
        Seed of the scrambled Sobol' sequence.
    allow_large : bool
        Accept ``n > MAX_SAMPLES``.
    """
    from SALib.sample import sobol as sobol_sample

    n = check_samples(n, allow_large)
    U = sobol_sample.sample(_problem(ranges), n, calc_second_order=False, scramble=True, seed=seed)
    return np.column_stack([r.from_internal(U[:, j]) for j, r in enumerate(ranges)])


def _run_block(base: ParameterSet, keys: Sequence[str], values: np.ndarray, freqs: Sequence[float],
               model: str, options: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """T (%) and status (:data:`STATUS`) of a block of points at every frequency, each
    ``(len(values), len(freqs))``; top level (pickles)."""
    from . import _batch

    pts = [base.with_values(dict(zip(keys, map(float, row))), note="sensitivity sample") for row in values]
    specs = [(pp, float(f), {}) for pp in pts for f in freqs]
    if model == "linear":
        rows = _batch.linear_rows(specs)
    else:
        rows = _batch.run_chunk(specs, {**options, "on_error": "keep"})  # unsettled: flagged, T kept
    T = np.array([r["T_pct"] for r in rows], float).reshape(len(pts), len(freqs))
    st = np.array([2 if r.get("error") else (0 if r.get("settled", True) else 1) for r in rows],
                  np.int8).reshape(len(pts), len(freqs))
    return T, st


def _steps_per_point(freqs: Sequence[float], options: Mapping[str, Any]) -> float:
    from ._grid import time_grid

    return float(sum(math.prod(time_grid(f, options.get("duration"), options.get("dt"),
                                         steps_per_period=options.get("steps_per_period"))[1:]) for f in freqs))


def evaluate(base: ParameterSet, ranges: Sequence[Range], X: np.ndarray, freq_hz: Sequence[float], *,
             model: Literal["nonlinear", "linear"] = "nonlinear", executor: Executor | None = None,
             batch: int | None = None, progress: bool = True, settle: Literal["flag", "decay"] = "flag",
             **options: Any) -> tuple[np.ndarray, np.ndarray]:
    """Simulate ``T`` (%) at every point of ``X`` and every frequency, with each run's status.

    Parameters
    ----------
    base : ParameterSet
        Operating point (payload, pressure) and the values of the parameters not sampled.
    ranges : sequence of Range
        Column keys of ``X`` (absolute, :func:`resolve`).
    X : numpy.ndarray
        Points (SI), one row each.
    freq_hz : sequence of float
        Frequencies (Hz).
    model : {'nonlinear', 'linear'}
        Simulator or exact linear response.
    executor : concurrent.futures.Executor, optional
        Runs the tasks; ``None`` runs them here, one after the other. An executor with a
        ``scatter`` method (the dask one of :func:`executor`) gets the operating point once.
    batch : int, optional
        Points per task (default: about :data:`TASK_SECONDS` of compiled work each, and at
        least four tasks per worker's share when the design is small).
    progress : bool
        Progress bar on stderr (only when it is a terminal).
    settle : {'flag', 'decay'}
        An unsettled run after the auto-extension is flagged (default), or run again for as
        long as the rig's slowest mode needs (module doc).
    **options
        Run options of :func:`pneustudy.simulate.sweep` (``dt``, ``friction_model``, ...).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``T`` (%, NaN at an end stop) and the status codes (:data:`STATUS`), each
        ``(len(X), len(freq_hz))``.
    """
    if settle not in ("flag", "decay"):
        raise ValueError(f"settle: {settle!r} is not allowed; allowed 'flag', 'decay'")
    unknown = set(options) - RUN_OPTIONS
    if unknown:
        raise ValueError(f"options: unknown keyword {sorted(unknown)[0]!r}; allowed: {', '.join(sorted(RUN_OPTIONS))}")
    X = np.asarray(X, float)
    keys = [r.field for r in ranges]
    # the sampled coordinate of a product is the product; the set moves its first factor
    V = np.column_stack([r.field_values(X[:, j], base) for j, r in enumerate(ranges)]) if len(X) else X
    opts = dict(options)
    if settle == "flag":
        opts["decay_rerun"] = False
    R = len(V)
    nf = len(freq_hz)
    if batch is None:
        per_point = 1e-4 if model == "linear" else STEP_SECONDS * _steps_per_point(freq_hz, opts)
        batch = max(1, min(int(TASK_SECONDS / max(per_point, 1e-9)), math.ceil(R / 8)))
    blocks = [(i, min(i + batch, R)) for i in range(0, R, batch)]
    T = np.empty((R, nf))
    S = np.empty((R, nf), np.int8)
    bar = None
    if progress and getattr(sys.stderr, "isatty", lambda: False)():
        from tqdm import tqdm

        bar = tqdm(total=R * nf, unit="run", file=sys.stderr, leave=False, desc="sobol")
    try:
        if executor is None:
            for a, b in blocks:
                T[a:b], S[a:b] = _run_block(base, keys, V[a:b], freq_hz, model, opts)
                if bar is not None:
                    bar.update((b - a) * nf)
        else:
            scatter = getattr(executor, "scatter", None)
            shared = scatter(base) if callable(scatter) else base
            futs = {executor.submit(_run_block, shared, keys, V[a:b], list(freq_hz), model, opts): (a, b)
                    for a, b in blocks}
            try:
                for fut in as_completed(futs):
                    a, b = futs[fut]
                    T[a:b], S[a:b] = fut.result()
                    if bar is not None:
                        bar.update((b - a) * nf)
            except BaseException:
                for f in futs:
                    f.cancel()
                raise
    finally:
        if bar is not None:
            bar.close()
    return T, S


@dataclass
class SobolResult:
    """Outcome of :func:`sobol`.

    Attributes
    ----------
    indices : pandas.DataFrame
        :data:`COLUMNS`, one row per frequency and parameter.
    X : numpy.ndarray
        The Saltelli points (SI, in the sampled coordinate: the product for a product range).
    T_pct : numpy.ndarray
        ``T`` (%) at every point and frequency, ``(len(X), n_freq)``; NaN at an end stop.
    status : numpy.ndarray
        Status code of every run (:data:`STATUS`), same shape.
    ranges : list of Range
        The sampled ranges (absolute).
    freq_hz : numpy.ndarray
        Frequencies (Hz).
    n : int
        Base samples.
    T_cap : numpy.ndarray
        The value an end-stop sample enters the estimator with, per frequency (%, module doc).
    left_out : list of str
        Ranges of the file left out for parts the set does not have, with the reason.
    """

    indices: Any
    X: np.ndarray
    T_pct: np.ndarray
    ranges: list[Range]
    freq_hz: np.ndarray
    n: int
    status: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.int8))
    T_cap: np.ndarray = field(default_factory=lambda: np.zeros(0))
    left_out: list[str] = field(default_factory=list)

    def top(self, freq_hz: float, k: int = 2, by: str = "ST") -> list[str]:
        """The ``k`` parameters with the largest index ``by`` at ``freq_hz``.

        Parameters
        ----------
        freq_hz : float
            One of the analysed frequencies (Hz).
        k : int
            How many.
        by : {'ST', 'S1'}
            Which index.
        """
        df = self.indices[np.isclose(self.indices["freq_hz"], freq_hz)]
        if df.empty:
            raise ValueError(f"freq_hz: {freq_hz:g} Hz was not analysed; analysed: "
                             f"{', '.join(f'{f:g}' for f in self.freq_hz)}")
        return list(df.sort_values(by, ascending=False)["parameter"].iloc[:k])

    def flagged(self) -> Any:
        """Runs per frequency by status: ``freq_hz, n_runs, n_settled, n_unsettled, n_endstop, T_cap_pct``."""
        import pandas as pd

        return pd.DataFrame({"freq_hz": self.freq_hz, "n_runs": np.full(len(self.freq_hz), self.status.shape[0]),
                             "n_settled": (self.status == 0).sum(0), "n_unsettled": (self.status == 1).sum(0),
                             "n_endstop": (self.status == 2).sum(0), "T_cap_pct": self.T_cap})


def censor(T: np.ndarray, status: np.ndarray) -> tuple[np.ndarray, float]:
    """The estimator's output at one frequency: ``T`` with every end-stop sample set to the
    largest ``T`` of the others (module doc), and that cap (NaN if every sample hit one).

    Parameters
    ----------
    T : numpy.ndarray
        ``T`` (%) of the samples (NaN at an end stop).
    status : numpy.ndarray
        Their status codes (:data:`STATUS`).
    """
    ok = status != 2
    if not ok.any():
        return np.full(T.shape, np.nan), math.nan
    cap = float(np.max(T[ok]))
    Y = np.where(ok, T, cap)
    return Y, cap


def _indices(prob: dict[str, Any], Y: np.ndarray, *, conf_level: float, num_resamples: int,
             seed: int) -> dict[str, np.ndarray]:
    from SALib.analyze import sobol as sobol_analyze

    k = prob["num_vars"]
    if not np.all(np.isfinite(Y)) or np.ptp(Y) == 0.0:
        # no output (every sample at an end stop) or no spread: no index is defined
        nan = np.full(k, np.nan) if not np.all(np.isfinite(Y)) else np.zeros(k)
        return {"S1": nan, "S1_conf": nan, "ST": nan, "ST_conf": nan}
    return sobol_analyze.analyze(prob, Y, calc_second_order=False, num_resamples=num_resamples,
                                 conf_level=conf_level, print_to_console=False,
                                 seed=seed + 1)   # SALib ignores a seed of 0 (unseeded bootstrap)


def sobol(freq_hz: Sequence[float] | float, mass_kg: float, pressure_bar: float, n: int = 256, *,
          params: ParameterSet | str = "adopted", ranges: Sequence[Range] | str | Path | None = None,
          model: Literal["nonlinear", "linear"] = "nonlinear", executor: Executor | None = None,
          batch: int | None = None, seed: int = 0, progress: bool = True, allow_large: bool = False,
          conf_level: float = 0.95, num_resamples: int = 100, settle: Literal["flag", "decay"] = "flag",
          strict: bool | None = None, **options: Any) -> SobolResult:
    """First-order and total Sobol indices of ``T`` at each frequency (module doc).

    Parameters
    ----------
    freq_hz : float or sequence of float
        Frequencies (Hz), each in (0, 1e5].
    mass_kg : float
        Payload (kg).
    pressure_bar : float
        Chamber pressure (bar, absolute).
    n : int
        Base samples, a power of two (``N (k + 2)`` points, each run at every frequency).
    params : ParameterSet or str
        Set of the values that are not sampled (default ``'adopted'``).
    ranges : sequence of Range, path or None
        Ranges, or a TOML path for :func:`load_ranges`; default ``RANGES_FILE``,
        ``data/sensitivity/ranges.toml``. Resolved against the set (:func:`resolve`).
    model : {'nonlinear', 'linear'}
        Nonlinear simulator (default) or exact linear response.
    executor : concurrent.futures.Executor, optional
        See :func:`evaluate`; :func:`executor` makes one.
    batch : int, optional
        Points per task.
    seed : int
        Seed of the sampling (``seed``) and of the bootstrap of the confidence intervals
        (``seed + 1``).
    progress : bool
        Progress bar.
    allow_large : bool
        Accept ``n > MAX_SAMPLES``.
    conf_level : float
        Level of the bootstrap confidence intervals ``S1_conf``, ``ST_conf`` (half-widths).
    num_resamples : int
        Bootstrap resamples.
    settle : {'flag', 'decay'}
        What happens to a run that has not settled after the auto-extension (:func:`evaluate`).
    strict : bool, optional
        Refuse a range for a part the set does not have (:func:`resolve`); default: refuse for
        given ranges, leave out for the default file.
    **options
        Run options of :func:`pneustudy.simulate.sweep`.

    Returns
    -------
    SobolResult
    """
    import pandas as pd

    from . import params as _params

    fs = np.atleast_1d(np.asarray(freq_hz, float))
    if fs.size == 0:
        raise ValueError("freq_hz: empty; give at least one frequency")
    for f in fs:
        check_range("freq_hz", f, 0, 1e5, lo_open=True, unit="Hz")
    if model not in ("nonlinear", "linear"):
        raise ValueError(f"model: {model!r} is not allowed; allowed 'nonlinear', 'linear'")
    check_range("conf_level", conf_level, 0, 1, lo_open=True, hi_open=True)
    base = _params.load(params) if isinstance(params, str) else params
    base = base.operating_point(mass_kg=mass_kg, pressure_bar=pressure_bar)
    rs = list(ranges) if isinstance(ranges, (list, tuple)) else load_ranges(ranges)
    rs, left = resolve(rs, base, strict=(ranges is not None) if strict is None else bool(strict))
    X = sample(rs, n, seed=seed, allow_large=allow_large)
    T, S = evaluate(base, rs, X, fs, model=model, executor=executor, batch=batch, progress=progress,
                    settle=settle, **options)
    prob = _problem(rs)
    rows, caps = [], []
    for j, f in enumerate(fs):
        Y, cap = censor(T[:, j], S[:, j])
        caps.append(cap)
        Si = _indices(prob, Y, conf_level=conf_level, num_resamples=num_resamples, seed=seed)
        n_end = int((S[:, j] == 2).sum())
        st_end = (_indices(prob, (S[:, j] == 2).astype(float), conf_level=conf_level, num_resamples=num_resamples,
                           seed=seed)["ST"] if 0 < n_end < len(S) else np.full(len(rs), np.nan))
        for i, r in enumerate(rs):
            rows.append({"freq_hz": float(f), "parameter": r.key, "S1": float(Si["S1"][i]),
                         "S1_conf": float(Si["S1_conf"][i]), "ST": float(Si["ST"][i]),
                         "ST_conf": float(Si["ST_conf"][i]), "n_runs": int(len(S)), "n_endstop": n_end,
                         "n_unsettled": int((S[:, j] == 1).sum()), "ST_endstop": float(st_end[i])})
    return SobolResult(indices=pd.DataFrame(rows, columns=COLUMNS), X=X, T_pct=T, ranges=rs, freq_hz=fs, n=int(n),
                       status=S, T_cap=np.array(caps), left_out=left)


def family_members(spec: str | Sequence[str]) -> list[tuple[str, ParameterSet]]:
    """The members of a family: ``(name, set)`` pairs.

    ``spec`` is a family name when :func:`pneustudy.params.load_family` exists and knows it,
    else a comma-separated list of set names (``"adopted,two_mass_phys"``), or a sequence of
    names.

    Parameters
    ----------
    spec : str or sequence of str
        Family name or set names.

    Raises
    ------
    ValueError
        Empty, or a name that is neither a family nor a set.
    """
    from . import params as _params

    if isinstance(spec, str):
        load_family = getattr(_params, "load_family", None)
        if load_family is not None and "," not in spec:
            try:
                fam = load_family(spec)
            except (KeyError, ValueError, FileNotFoundError):
                fam = None
            if fam is not None:
                fam = getattr(fam, "members", fam)
                items = fam.items() if isinstance(fam, Mapping) else ((m.name, m) for m in fam)
                return [(str(k), v) for k, v in items]
        names = [s.strip() for s in spec.split(",")]
    else:
        names = [str(s).strip() for s in spec]
    if not names or any(not s for s in names):
        raise ValueError(f"family: {spec!r} is empty or has an empty name; give set names separated by commas")
    known = _params.available()
    bad = [s for s in names if s not in known]
    if bad:
        raise ValueError(f"family: {bad[0]!r} is not a set; allowed: {', '.join(known)} (comma-separated)")
    return [(s, _params.load(s)) for s in dict.fromkeys(names)]


class _DaskExecutor(Executor):
    """A dask client as a :class:`concurrent.futures.Executor` with ``scatter`` (broadcast once)."""

    def __init__(self, client):
        self._client = client
        self._ex = client.get_executor(pure=False)

    def submit(self, fn, /, *args, **kwargs):
        """Run ``fn(*args, **kwargs)`` on a worker (not cached: every call runs).

        Parameters
        ----------
        fn : callable
            Top-level function.
        *args, **kwargs
            Its arguments; a scattered future is replaced by its value on the worker.
        """
        return self._ex.submit(fn, *args, **kwargs)

    def scatter(self, obj):
        """Send ``obj`` to every worker once; returns the future to pass to :meth:`submit`.

        Parameters
        ----------
        obj : object
            Picklable data shared by the tasks.
        """
        return self._client.scatter(obj, broadcast=True, hash=False)

    def shutdown(self, wait=True, *, cancel_futures=False):
        """Nothing to do: the client is closed by :func:`executor`.

        Parameters
        ----------
        wait, cancel_futures : bool
            Ignored.
        """


@contextlib.contextmanager
def executor(kind: Literal["serial", "process", "dask"] = "serial", workers: int = 2,
             scheduler: str | None = None, *, connect_timeout: float = 5.0) -> Iterator[Executor | None]:
    """An executor for :func:`sobol`, closed (cluster shut down) on exit.

    Parameters
    ----------
    kind : {'serial', 'process', 'dask'}
        ``'serial'`` yields ``None`` (runs in this process); ``'process'`` a
        :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes; ``'dask'`` the
        executor of a ``dask.distributed`` client (with a ``scatter`` method that sends shared
        data to every worker once): a new ``LocalCluster`` of ``workers`` single-threaded
        worker processes on the loopback interface, or the scheduler at ``scheduler``.
    workers : int
        Worker processes (>= 1; ignored with ``scheduler``).
    scheduler : str, optional
        ``tcp://host:port`` of a running dask scheduler (implies ``kind='dask'``).
    connect_timeout : float
        Seconds to wait for the scheduler before raising :class:`ConnectionError`.

    Yields
    ------
    concurrent.futures.Executor or None
    """
    if kind not in EXECUTORS:
        raise ValueError(f"executor: {kind!r} is not allowed; allowed {', '.join(EXECUTORS)}")
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or not 1 <= workers <= 256:
        raise ValueError(f"workers: {workers!r} is out of range; allowed integers in [1, 256]")
    if scheduler is not None:
        if kind != "dask":
            raise ValueError(f"scheduler: needs the dask executor, not {kind!r}")
        check_address(scheduler)
    if kind == "serial":
        yield None
        return
    if kind == "process":
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # spawn: a fresh interpreter per worker (no forked locks or numba state)
        with ProcessPoolExecutor(max_workers=int(workers), mp_context=multiprocessing.get_context("spawn")) as ex:
            yield ex
        return
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError) as exc:
            raise ConnectionError(f"--scheduler: cannot reach {scheduler} within {connect_timeout:g} s "
                                  f"({type(exc).__name__})") from None
        try:
            yield _DaskExecutor(client)
        finally:
            client.close()
        return
    cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield _DaskExecutor(client)
        finally:
            client.close()
    finally:
        cluster.close()


def check_address(address: str) -> None:
    """Refuse a dask scheduler address that is not ``tcp://host:port`` or ``tls://host:port``.

    Parameters
    ----------
    address : str
    """
    import re

    if not isinstance(address, str) or not re.fullmatch(r"(tcp|tls)://[A-Za-z0-9._\-\[\]:]+:\d{1,5}", address):
        raise ValueError(f"scheduler: {address!r} is not an address; expected tcp://host:port")
    port = int(address.rsplit(":", 1)[1])
    if not 1 <= port <= 65535:
        raise ValueError(f"scheduler: port {port} is out of range; allowed [1, 65535]")
