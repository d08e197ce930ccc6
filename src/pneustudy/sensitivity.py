"""Global sensitivity of the transmissibility to the unreported parameters (Sobol indices).

:func:`sobol` estimates the first-order (``S1``) and total (``ST``) Sobol indices of ``T``
(Eq 28, in %) at chosen frequencies, one operating point (payload, absolute pressure), to the
parameters and ranges of a TOML file (default ``data/sensitivity/ranges.toml``, one note per
range; :func:`load_ranges`). The design is Saltelli's (SALib ``sobol`` sampling, scrambled
Sobol' sequence, seeded): ``N (k + 2)`` parameter points for ``k`` parameters and ``N`` base
samples (a power of two), each simulated at every frequency by the **nonlinear** rig
(:func:`pneustudy.simulate.sweep`), or by the exact linear model for a quick look
(``model='linear'``). Indices and their bootstrap confidence intervals (95 %, seeded) come
from SALib's ``sobol.analyze``.

``S1`` is the share of the variance of ``T`` that a parameter explains alone, ``ST`` the
share it explains with all its interactions; ``ST - S1`` measures the interactions, and a
parameter with ``ST ~ 0`` can be fixed anywhere in its range.

Execution
---------
The points are split into batches; each batch is one call of
:func:`pneustudy.simulate.sweep` (every frequency, one compiled call per batch) submitted to
a :class:`concurrent.futures.Executor`: none (serial, in this process), a process pool, or a
dask cluster (:func:`executor`: a ``dask.distributed.LocalCluster`` of ``workers``
processes, or an existing scheduler at ``tcp://host:port``). A task carries only the base set
and an array of values, so little is shipped; on a cluster a worker that dies is replaced and
its tasks are run again by the scheduler, and since every run is deterministic the indices
do not change. A progress bar on stderr counts the runs.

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Literal, Mapping, Sequence

import numpy as np

from . import units
from ._validate import check_range
from ._files import check_keys, read_toml
from .params import DATA_DIR, SPECS, ParameterSet

__all__ = ["Range", "SobolResult", "RANGES_FILE", "COLUMNS", "EXECUTORS", "MAX_SAMPLES", "load_ranges",
           "sample", "evaluate", "sobol", "executor"]

RANGES_FILE = DATA_DIR / "sensitivity" / "ranges.toml"
#: Columns of :attr:`SobolResult.indices`.
COLUMNS = ["freq_hz", "parameter", "S1", "S1_conf", "ST", "ST_conf"]
EXECUTORS = ("serial", "process", "dask")
#: Largest number of base samples :func:`sobol` accepts without ``allow_large=True``.
MAX_SAMPLES = 1024


@dataclass(frozen=True)
class Range:
    """Sampling range of one parameter.

    Attributes
    ----------
    key : str
        ``'section.field'`` of :data:`pneustudy.params.SPECS`.
    lo, hi : float
        Bounds in SI, ``lo < hi``.
    log : bool
        Sample uniformly in ``log10`` (needs ``lo > 0``).
    unit : str
        Unit of the file (for display).
    note : str
        Why this range.
    """

    key: str
    lo: float
    hi: float
    log: bool
    unit: str
    note: str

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


def load_ranges(path: str | Path | None = None) -> list[Range]:
    """Read a ranges TOML (default ``RANGES_FILE``, ``data/sensitivity/ranges.toml``).

    ``[ranges]`` maps ``"section.field"`` to ``{ lo, hi, unit, scale, note }``; ``scale`` is
    ``"linear"`` (default) or ``"log"``.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The TOML file.

    Raises
    ------
    ValueError
        Malformed file, unknown parameter or unit, ``lo >= hi``, a bound outside the
        parameter's allowed range, a log range with ``lo <= 0``, or a missing note.
    """
    data, path = read_toml(path if path is not None else RANGES_FILE, "ranges", "a ranges")
    table = data.get("ranges")
    if not isinstance(table, Mapping) or not table:
        raise ValueError(f"ranges: {path.name} needs a non-empty [ranges] table")
    out = []
    for key, e in table.items():
        section, _, name = key.partition(".")
        if section not in SPECS or name not in SPECS[section]:
            raise ValueError(f"ranges.{key}: unknown parameter; allowed section.field of pneustudy.params.SPECS")
        check_keys(e, ("lo", "hi", "unit", "scale", "note"), f"ranges.{key}")
        if not isinstance(e, Mapping) or "lo" not in e or "hi" not in e:
            raise ValueError(f"ranges.{key}: must be a table {{ lo, hi, unit, scale, note }}")
        spec = SPECS[section][name]
        unit = e.get("unit", spec.unit)
        vals = []
        for b in ("lo", "hi"):
            v = e[b]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"ranges.{key}.{b}: must be a finite number, got {v!r}")
            units.check_unit(unit, spec.unit, f"ranges.{key}")
            vals.append(units.to_si(float(v), unit))
        lo, hi = vals
        if not lo < hi:
            raise ValueError(f"ranges.{key}: lo = {e['lo']!r} is not below hi = {e['hi']!r} {unit}; need lo < hi")
        for b, v in (("lo", lo), ("hi", hi)):
            try:
                check_range(f"ranges.{key}.{b}", v, spec.lo, spec.hi, lo_open=spec.lo_open, hi_open=spec.hi_open,
                            unit=spec.unit)
            except ValueError as exc:
                raise ValueError(str(exc)) from None
        scale = e.get("scale", "linear")
        if scale not in ("linear", "log"):
            raise ValueError(f"ranges.{key}.scale: {scale!r} is not allowed; allowed 'linear', 'log'")
        if scale == "log" and lo <= 0:
            raise ValueError(f"ranges.{key}: a log range needs lo > 0, got {e['lo']!r}")
        note = e.get("note", "")
        if not isinstance(note, str) or not note.strip():
            raise ValueError(f"ranges.{key}.note: every range needs a note saying why")
        out.append(Range(key, lo, hi, scale == "log", unit, note))
    return out


def _problem(ranges: Sequence[Range]) -> dict[str, Any]:
    return {"num_vars": len(ranges), "names": [r.key for r in ranges],
            "bounds": [list(r.to_internal()) for r in ranges]}


def _check_samples(n: int, allow_large: bool) -> int:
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
        From :func:`load_ranges`.
    n : int
        Base samples, a power of two.
    seed : int
        Seed of the scrambled Sobol' sequence.
    allow_large : bool
        Accept ``n > MAX_SAMPLES``.
    """
    from SALib.sample import sobol as sobol_sample

    n = _check_samples(n, allow_large)
    U = sobol_sample.sample(_problem(ranges), n, calc_second_order=False, scramble=True, seed=seed)
    return np.column_stack([r.from_internal(U[:, j]) for j, r in enumerate(ranges)])


def _run_block(base: ParameterSet, keys: Sequence[str], values: np.ndarray, freqs: Sequence[float],
               model: str, options: Mapping[str, Any]) -> np.ndarray:
    """T (%) of a block of points at every frequency, ``(len(values), len(freqs))``; top level (pickles)."""
    from . import simulate

    variants = [dict(zip(keys, map(float, row))) for row in values]
    df = simulate.sweep(list(freqs), overrides=variants, params=base, model=model, progress=False, n_jobs=1,
                        on_error="flag", **options)
    T = df["T_pct"].to_numpy(float).reshape(len(freqs), len(variants)).T
    if "error" in df.columns and np.isnan(T).any():
        msgs = [m for m in df["error"] if m]
        raise RuntimeError(f"sensitivity: {int(np.isnan(T).sum())} of {T.size} runs failed, first: {msgs[0]}; "
                           "narrow the ranges")
    return T


def evaluate(base: ParameterSet, ranges: Sequence[Range], X: np.ndarray, freq_hz: Sequence[float], *,
             model: Literal["nonlinear", "linear"] = "nonlinear", executor: Executor | None = None,
             batch: int | None = None, progress: bool = True, **options: Any) -> np.ndarray:
    """Simulate ``T`` (%) at every point of ``X`` and every frequency: ``(len(X), len(freq_hz))``.

    Parameters
    ----------
    base : ParameterSet
        Operating point (payload, pressure) and the values of the parameters not sampled.
    ranges : sequence of Range
        Column keys of ``X``.
    X : numpy.ndarray
        Points (SI), one row each.
    freq_hz : sequence of float
        Frequencies (Hz).
    model : {'nonlinear', 'linear'}
        Simulator or exact linear response.
    executor : concurrent.futures.Executor, optional
        Runs the batches; ``None`` runs them here, one after the other.
    batch : int, optional
        Points per batch (default: 64, fewer for small designs so that every worker gets work).
    progress : bool
        Progress bar on stderr (only when it is a terminal).
    **options
        Passed to :func:`pneustudy.simulate.sweep` (``dt``, ``friction_model``, ...).
    """
    keys = [r.key for r in ranges]
    X = np.asarray(X, float)
    R = len(X)
    if batch is None:
        batch = max(1, min(64, math.ceil(R / 16)))
    blocks = [(i, min(i + batch, R)) for i in range(0, R, batch)]
    # the slowest (lowest-frequency) runs are in every block, so blocks take about the same time
    out = np.empty((R, len(freq_hz)))
    nf = len(freq_hz)
    bar = None
    if progress and getattr(sys.stderr, "isatty", lambda: False)():
        from tqdm import tqdm

        bar = tqdm(total=R * nf, unit="run", file=sys.stderr, leave=False, desc="sobol")
    try:
        if executor is None:
            for a, b in blocks:
                out[a:b] = _run_block(base, keys, X[a:b], freq_hz, model, options)
                if bar is not None:
                    bar.update((b - a) * nf)
        else:
            futs = {executor.submit(_run_block, base, keys, X[a:b], list(freq_hz), model, dict(options)): (a, b)
                    for a, b in blocks}
            try:
                for fut in as_completed(futs):
                    a, b = futs[fut]
                    out[a:b] = fut.result()
                    if bar is not None:
                        bar.update((b - a) * nf)
            except BaseException:
                for f in futs:
                    f.cancel()
                raise
    finally:
        if bar is not None:
            bar.close()
    return out


@dataclass
class SobolResult:
    """Outcome of :func:`sobol`.

    Attributes
    ----------
    indices : pandas.DataFrame
        :data:`COLUMNS`, one row per frequency and parameter.
    X : numpy.ndarray
        The Saltelli points (SI).
    T_pct : numpy.ndarray
        ``T`` (%) at every point and frequency, ``(len(X), n_freq)``.
    ranges : list of Range
        The sampled ranges.
    freq_hz : numpy.ndarray
        Frequencies (Hz).
    n : int
        Base samples.
    """

    indices: Any
    X: np.ndarray
    T_pct: np.ndarray
    ranges: list[Range]
    freq_hz: np.ndarray
    n: int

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


def sobol(freq_hz: Sequence[float] | float, mass_kg: float, pressure_bar: float, n: int = 256, *,
          params: ParameterSet | str = "adopted", ranges: Sequence[Range] | str | Path | None = None,
          model: Literal["nonlinear", "linear"] = "nonlinear", executor: Executor | None = None,
          batch: int | None = None, seed: int = 0, progress: bool = True, allow_large: bool = False,
          conf_level: float = 0.95, num_resamples: int = 100, **options: Any) -> SobolResult:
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
        Ranges, or a TOML path for :func:`load_ranges`; default ``RANGES_FILE``, ``data/sensitivity/ranges.toml``
        (its payload-mount ranges are left out for a set without a mount).
    model : {'nonlinear', 'linear'}
        Nonlinear simulator (default) or exact linear response.
    executor : concurrent.futures.Executor, optional
        See :func:`evaluate`; :func:`executor` makes one.
    batch : int, optional
        Points per batch.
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
    **options
        Passed to :func:`pneustudy.simulate.sweep`.

    Returns
    -------
    SobolResult
    """
    import pandas as pd
    from SALib.analyze import sobol as sobol_analyze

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
    if ranges is None and base.rig.mount_stiffness == 0:   # the default file's mount ranges would add a mount
        rs = [r for r in rs if not r.key.startswith("rig.mount")]
    X = sample(rs, n, seed=seed, allow_large=allow_large)
    T = evaluate(base, rs, X, fs, model=model, executor=executor, batch=batch, progress=progress, **options)
    prob = _problem(rs)
    rows = []
    for j, f in enumerate(fs):
        Si = sobol_analyze.analyze(prob, T[:, j], calc_second_order=False, num_resamples=num_resamples,
                                   conf_level=conf_level, print_to_console=False,
                                   seed=seed + 1)   # SALib ignores a seed of 0 (unseeded bootstrap)
        for i, r in enumerate(rs):
            rows.append({"freq_hz": float(f), "parameter": r.key, "S1": float(Si["S1"][i]),
                         "S1_conf": float(Si["S1_conf"][i]), "ST": float(Si["ST"][i]),
                         "ST_conf": float(Si["ST_conf"][i])})
    return SobolResult(indices=pd.DataFrame(rows, columns=COLUMNS), X=X, T_pct=T, ranges=rs, freq_hz=fs, n=int(n))


@contextlib.contextmanager
def executor(kind: Literal["serial", "process", "dask"] = "serial", workers: int = 2,
             scheduler: str | None = None, *, connect_timeout: float = 5.0) -> Iterator[Executor | None]:
    """An executor for :func:`sobol`, closed (cluster shut down) on exit.

    Parameters
    ----------
    kind : {'serial', 'process', 'dask'}
        ``'serial'`` yields ``None`` (runs in this process); ``'process'`` a
        :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes; ``'dask'`` the
        executor of a ``dask.distributed`` client: a new ``LocalCluster`` of ``workers``
        single-threaded worker processes on the loopback interface, or the scheduler at
        ``scheduler``.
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
        _check_address(scheduler)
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
            yield client.get_executor(pure=False)
        finally:
            client.close()
        return
    cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield client.get_executor(pure=False)
        finally:
            client.close()
    finally:
        cluster.close()


def _check_address(address: str) -> None:
    import re

    if not isinstance(address, str) or not re.fullmatch(r"(tcp|tls)://[A-Za-z0-9._\-\[\]:]+:\d{1,5}", address):
        raise ValueError(f"scheduler: {address!r} is not an address; expected tcp://host:port")
    port = int(address.rsplit(":", 1)[1])
    if not 1 <= port <= 65535:
        raise ValueError(f"scheduler: port {port} is out of range; allowed [1, 65535]")
