"""The Saltelli design (:func:`sample`) and the runs at its points (:func:`evaluate`), in tasks for an executor."""

from __future__ import annotations

import math
import sys
from concurrent.futures import Executor, as_completed
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from ..params import ParameterSet
from . import MAX_SAMPLES, RUN_OPTIONS, STEP_SECONDS, TASK_SECONDS
from ._ranges import Range


def problem(ranges: Sequence[Range]) -> dict[str, Any]:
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
    U = sobol_sample.sample(problem(ranges), n, calc_second_order=False, scramble=True, seed=seed)
    return np.column_stack([r.from_internal(U[:, j]) for j, r in enumerate(ranges)])


def _run_block(base: ParameterSet, keys: Sequence[str], values: np.ndarray, freqs: Sequence[float],
               model: str, options: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """T (%) and status (:data:`STATUS`) of a block of points at every frequency, each
    ``(len(values), len(freqs))``; top level (pickles)."""
    from .. import _batch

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
    from .._grid import time_grid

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

