"""Where the runs go: none (serial), a process pool or a dask cluster, as a :class:`concurrent.futures.Executor`."""

from __future__ import annotations

import contextlib
from concurrent.futures import Executor
from typing import Iterator, Literal

import numpy as np

from . import EXECUTORS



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
