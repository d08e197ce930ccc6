"""Sweeps: the product of operating points, one summary row per run, in chunks on an executor."""

from __future__ import annotations

import math
import time
from concurrent.futures import Executor
from itertools import product
from typing import Any, Iterable, Literal, Mapping, Sequence

import numpy as np

from .. import params as _params, protocol as _protocol
from .._batch import baseline as _baseline_set, linear_rows, run_chunk
from .._executor import execute
from .._grid import AUTO_EXTEND, time_grid
from .._validate import check_positive, check_range
from ..params import ParameterSet
from . import CHUNK_STEPS, DEFAULT_SETTINGS, SWEEP_COLUMNS
from ._settings import SimulationSettings



def warm_up() -> float:
    """Import pandas and load (or compile, the first time on a machine) the numba kernels.

    Runs a tiny batch so that later calls start at full speed; ``sweep`` does this on its
    own, call it to keep the one-off cost out of a timing.

    Returns
    -------
    float
        Seconds it took.
    """
    t0 = time.perf_counter()
    import pandas  # noqa: F401  (start-up: every sweep and simulate builds a DataFrame)

    p = _baseline_set()
    run_chunk([(p, 50.0, {})], {"duration": 0.02, "auto_extend": 0})
    return time.perf_counter() - t0

def _variants(overrides: Mapping[str, Sequence[float]] | Sequence[Mapping[str, float]] | None
              ) -> list[dict[str, float]]:
    if overrides is None:
        return [{}]
    if isinstance(overrides, Mapping):
        keys = list(overrides)
        vals = []
        for k in keys:
            v = overrides[k]
            v = [v] if np.isscalar(v) else list(v)
            if not v:
                raise ValueError(f"overrides: {k!r} has no values; the sweep would be empty")
            vals.append(v)
        return [dict(zip(keys, combo)) for combo in product(*vals)]
    out = [dict(o) for o in overrides]
    if not out:
        raise ValueError("overrides: empty list; the sweep would be empty")
    return out


def _axis(name: str, values: Any) -> list[float | None]:
    if values is None:
        return [None]
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a scalar or 1-D sequence, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name}: empty; the sweep needs at least one value")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: all values must be finite (found NaN or inf)")
    return [float(x) for x in arr]


def sweep(freq_hz: Iterable[float] | float | None = None, mass_kg: Iterable[float] | float | None = None,
          pressure_bar: Iterable[float] | float | None = None, eps2: Iterable[float] | float | None = None,
          overrides: Mapping[str, Sequence[float]] | Sequence[Mapping[str, float]] | None = None,
          params: ParameterSet | str | None = None, duration: float | None = None, *,
          model: Literal["nonlinear", "linear"] = "nonlinear", progress: bool = True,
          executor: Executor | None = None, n_jobs: int = 2, chunk_size: int | None = None,
          on_error: Literal["raise", "flag", "keep"] = "flag", protocol: Literal["steady", "paper"] = "steady",
          settings: SimulationSettings | None = None, **options: Any):
    """Transmissibility (Eq 28) over the product of operating points, one row per run.

    Parameters
    ----------
    freq_hz, mass_kg, pressure_bar, eps2 : float or sequence, optional
        Axes of the product (Hz, kg payload, bar ABSOLUTE, eps2); ``None`` keeps the value of
        ``params``. An empty axis raises ``ValueError``.
    overrides : mapping or sequence of mappings, optional
        ``{"rubber.b": [10, 50]}`` adds axes of parameter values (SI, ``section.field``);
        a list of dicts adds one variant per dict (e.g. Monte Carlo samples). Each key becomes
        a column.
    params : ParameterSet or str
        Base set (default :data:`pneustudy.params.DEFAULT_SET`).
    duration : float, optional
        As in :func:`simulate` (default ``max(1 s, 20 periods)``).
    protocol : {'steady', 'paper'}
        ``paper``: every run as the paper ran its simulations (:mod:`pneustudy.protocol`: from
        rest, 1 s, Eq 28 over the whole record, 5 mm source); sets ``duration`` and the options
        ``discard`` and ``start`` (giving them too raises). With ``model='linear'`` T is the
        linear rig's exact 1 s record and the peak-velocity columns are NaN.
    model : {'nonlinear', 'linear'}
        Time-domain simulation, or the linearised rig's exact frequency response
        (:func:`pneustudy.linear.transmissibility`; summary columns derived from T, NaN where
        they do not apply).
    progress : bool
        ``tqdm`` bar on stderr; silent when stderr is not a terminal.
    executor : concurrent.futures.Executor, optional
        Runs chunks of runs by ``executor.submit``. Default: a thread pool of ``n_jobs``
        threads (the compiled kernel releases the GIL, so threads use both cores without
        copying). For a cluster, pass dask's ``Client(...).get_executor()``: the chunks and
        the :class:`~pneustudy.params.ParameterSet` objects pickle, and each worker compiles
        or loads the numba cache once. A ``ProcessPoolExecutor`` works the same way.
    n_jobs : int
        Threads of the default executor (default 2, both cores of this machine).
    chunk_size : int, optional
        Runs per task (default: about four tasks per job).
    on_error : {'flag', 'raise', 'keep'}
        ``keep``: as ``flag``, but a run that does not settle keeps the T of its last periods
        (its ``status`` still says ``'not settled'``), for callers that judge steadiness
        themselves (the Sobol analysis counts such runs). ``flag`` (default): every point gives a row; a run that hits an end stop (or another
        guard of the rig) or does not settle (automatic window only: no steady window even
        after the extensions) has ``T_pct = NaN``, its ``status`` (``'end stop'``,
        ``'not settled'``, ``'failed'``; ``'ok'`` otherwise) and a message in an ``error``
        column (present when some point is not ``ok``). ``raise``: such a run raises,
        :class:`~pneustudy.rig.RigError` for a guard, :class:`RuntimeError` when not settled.
    settings : SimulationSettings, optional
        As in :func:`simulate`: the fields that differ from :data:`DEFAULT_SETTINGS` apply to
        every run (a sweep refuses the per-run ones: ``excitation_dt``, the initial state,
        ``method``).
    **options
        ``dt``, ``steps_per_period``, ``tol``, ``discard``, ``start``, ``friction_on``,
        ``friction_model``, ``v_smooth``, ``inlet_damping``, ``stroke``, ``scheme``,
        ``memory``, ``auto_extend`` as in :func:`simulate`, applied on top of ``settings``.

    Returns
    -------
    pandas.DataFrame
        :data:`SWEEP_COLUMNS` (plus override columns, and ``error`` as above), one row per run
        in the order of the product: frequency outermost, then mass, pressure, eps2, overrides.

    Examples
    --------
    >>> df = sweep([20, 40], [10], [1.2], progress=False)   # doctest: +SKIP
    """
    options = _merge_options(settings, options)
    if model not in ("nonlinear", "linear"):
        raise ValueError(f"model: {model!r} is not allowed; allowed 'nonlinear', 'linear'")
    if on_error not in ("raise", "flag", "keep"):
        raise ValueError(f"on_error: {on_error!r} is not allowed; allowed 'raise', 'flag', 'keep'")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer)) or n_jobs < 1:
        raise ValueError(f"n_jobs: expected an integer >= 1, got {n_jobs!r}")
    if duration is not None:
        check_positive("duration", duration, unit="s")
    base = _base_set(params)
    if _protocol.check_protocol(protocol) == "paper":
        base, duration, options = _paper_protocol(base, duration, options)
    fs = _axis("freq_hz", freq_hz)
    fs = [base.excitation.frequency if f is None else f for f in fs]
    for f in fs:
        check_range("freq_hz", f, 0, 1e5, lo_open=True, unit="Hz")
    ms, ps, es = _axis("mass_kg", mass_kg), _axis("pressure_bar", pressure_bar), _axis("eps2", eps2)
    variants = _variants(overrides)
    specs = _specs(base, fs, ms, ps, es, variants)
    if model == "nonlinear":  # validate the grid of every frequency before any work
        for f in sorted(set(fs)):
            time_grid(f, duration, options.get("dt"), steps_per_period=options.get("steps_per_period"))
    if model == "linear":
        rows = linear_rows(specs)
        if protocol == "paper":  # the linear rig's exact 1 s record; peaks are not defined by it
            for r, (pp, f, _) in zip(rows, specs):
                T = float(_protocol.transmissibility(pp, [f], protocol="paper")[0])
                r.update({"T_pct": 100.0 * T, "v_platform_rms_mps": T * r["v_source_rms_mps"],
                          "v_platform_peak_mps": math.nan, "v_payload_peak_mps": math.nan})
    else:
        opts = {"duration": duration, "on_error": on_error, **options}
        rows = _run_nonlinear(specs, duration, options, opts, chunk_size, executor, n_jobs, progress)
    return _frame(rows, variants, on_error)


#: Options of a run that :func:`sweep` passes on (those of :func:`simulate` that apply to every run).
_RUN_OPTIONS = frozenset({"dt", "steps_per_period", "tol", "discard", "start", "friction_on", "friction_model",
                          "v_smooth", "inlet_damping", "stroke", "scheme", "memory", "auto_extend"})


def _merge_options(settings: SimulationSettings | None, options: dict) -> dict:
    """The run options: the fields of ``settings`` that differ from the defaults, then ``options``."""
    if settings is not None:
        if not isinstance(settings, SimulationSettings):
            raise TypeError(f"settings: expected a SimulationSettings, got {type(settings).__name__}")
        from dataclasses import fields as _fields

        changed = {f.name: getattr(settings, f.name) for f in _fields(settings)
                   if getattr(settings, f.name) != getattr(DEFAULT_SETTINGS, f.name)}
        options = {**changed, **options}
    unknown = set(options) - _RUN_OPTIONS
    if unknown:
        raise ValueError(f"options: unknown keyword {sorted(unknown)[0]!r}; allowed: {', '.join(sorted(_RUN_OPTIONS))}")
    return options


def _base_set(params: ParameterSet | str | None) -> ParameterSet:
    if params is None or isinstance(params, str):
        return _params.load(params)
    if isinstance(params, ParameterSet):
        return params
    raise TypeError(f"params: expected a ParameterSet or a set name, got {type(params).__name__}")


def _paper_protocol(base: ParameterSet, duration: float | None, options: dict):
    """The set, duration and options of the paper's protocol; refuses the options it sets."""
    clash = [k for k in ("discard", "auto_extend", "start") if k in options]
    if duration is not None or clash:
        raise ValueError(f"{'duration' if duration is not None else clash[0]}: set by protocol 'paper' "
                         "(1 s from rest, Eq 28 over the record, 5 mm); allowed only with protocol 'steady'")
    o = _protocol.simulate_options("paper")
    return _protocol.paper_source(base), o["duration"], {**options, "discard": o["discard"], "start": o["start"]}


def _specs(base: ParameterSet, fs, ms, ps, es, variants) -> list[tuple[ParameterSet, float, dict]]:
    """One ``(set, frequency, overrides)`` per point of the product, frequency outermost; one set
    per operating point and variant."""
    specs: list[tuple[ParameterSet, float, dict]] = []
    cache: dict[tuple, ParameterSet] = {}
    for f, m, pr, e, var in product(fs, ms, ps, es, variants):
        key = (m, pr, e, tuple(sorted(var.items())))
        pp = cache.get(key)
        if pp is None:
            pp = base.operating_point(mass_kg=m, pressure_bar=pr, eps2=e)
            if var:
                pp = pp.with_values(var, note="sweep override")
            cache[key] = pp
        specs.append((pp, f, dict(var)))
    return specs


def _run_nonlinear(specs, duration, options, opts, chunk_size, executor, n_jobs, progress) -> list[dict]:
    """The summary rows of the runs, in the order of ``specs``, computed in chunks on the executor."""
    R = len(specs)
    # longest runs first (their steps, before any extension), so that the last tasks to
    # finish are short ones and the workers end together; rows go back to product order
    steps = {f: math.prod(time_grid(f, duration, options.get("dt"),
                                    steps_per_period=options.get("steps_per_period"))[1:])
             for f in {sp[1] for sp in specs}}
    if chunk_size is None:
        # a quarter of each worker's share, and at most CHUNK_STEPS steps a chunk counting
        # the auto-extension: a compiled chunk cannot be interrupted, so Ctrl-C waits for
        # the running ones to finish
        ext = int(options.get("auto_extend", AUTO_EXTEND)) if duration is None else 0
        mean_steps = (sum(steps[sp[1]] for sp in specs) / max(R, 1)) * (1 << max(ext, 0))
        chunk_size = max(1, min(math.ceil(R / (4 * max(n_jobs, 1))), int(CHUNK_STEPS // max(mean_steps, 1))))
    order = sorted(range(R), key=lambda i: -steps[specs[i][1]])
    chunks = [[specs[j] for j in order[i:i + chunk_size]] for i in range(0, R, chunk_size)]
    done = execute(chunks, opts, executor, n_jobs, progress, R)
    rows = [None] * R
    for j, row in zip(order, done):
        rows[j] = row
    return rows


def _frame(rows: list[dict], variants: list[dict], on_error: str):
    """The rows as the sweep's DataFrame: :data:`SWEEP_COLUMNS` with the override columns after
    the operating point, and ``error`` where some run is flagged."""
    import pandas as pd

    df = pd.DataFrame(rows)
    cols = SWEEP_COLUMNS[:5] + [k for k in (variants[0] if variants else {})] + SWEEP_COLUMNS[5:]
    if on_error == "flag" and "error" in df.columns and (df["status"] != "ok").any():
        df["error"] = df["error"].fillna("")
        cols = cols + ["error"]
    for c in cols:
        if c not in df.columns:
            df[c] = math.nan
    return df[cols]
