"""Executor plumbing of :func:`pneustudy.simulate.sweep`: serial, threads or any Executor; private."""

from __future__ import annotations

import sys
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Any

from ._batch import run_chunk


def progress_bar(total: int, enabled: bool):
    """A tqdm bar on stderr when enabled and stderr is a terminal, else None.

    Parameters
    ----------
    total : int
        Number of runs.
    enabled : bool
        Whether a bar is wanted.
    """
    if not (enabled and getattr(sys.stderr, "isatty", lambda: False)()):
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", file=sys.stderr, leave=False)


def execute(chunks, opts, executor, n_jobs, progress, total) -> list[dict[str, Any]]:
    """Run the chunks of a sweep serially, on a thread pool or on a given executor.

    Parameters
    ----------
    chunks : list of list
        Run specs, one list per task (:func:`pneustudy._batch.run_chunk`).
    opts : mapping
        Run options.
    executor : concurrent.futures.Executor or None
        Where to run (default: threads when ``n_jobs > 1``).
    n_jobs : int
        Threads of the default pool.
    progress : bool
        Show a progress bar.
    total : int
        Number of runs (for the bar).

    Returns
    -------
    list of dict
        The rows in chunk order.
    """
    bar = progress_bar(total, progress)
    results: list[list[dict[str, Any]] | None] = [None] * len(chunks)
    try:
        if executor is None and (n_jobs == 1 or len(chunks) == 1):
            for i, c in enumerate(chunks):
                results[i] = run_chunk(c, opts)
                if bar is not None:
                    bar.update(len(c))
        else:
            own = executor is None
            ex = ThreadPoolExecutor(max_workers=n_jobs) if own else executor
            futs: dict = {}
            try:
                futs = {ex.submit(run_chunk, c, opts): i for i, c in enumerate(chunks)}
                for fut in as_completed(futs):
                    i = futs[fut]
                    results[i] = fut.result()
                    if bar is not None:
                        bar.update(len(chunks[i]))
            except BaseException:
                # Ctrl-C or a failed run: drop the pending tasks at once (also on a given
                # executor) and do not wait for the running ones here
                for fut in futs:
                    fut.cancel()
                if own:
                    ex.shutdown(wait=False, cancel_futures=True)
                raise
            else:
                if own:
                    ex.shutdown(wait=True)
    finally:
        if bar is not None:
            bar.close()
    return [row for chunk in results for row in chunk]  # type: ignore[union-attr]
