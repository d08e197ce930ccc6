"""Per-step computation time of controllers in the closed loop (private module).

:class:`Timed` wraps any controller and records, for each call, the wall-clock time and the
CPU time of the calling thread. On a shared machine the wall-clock tail is mostly preemption
(another process holding the core); the thread's CPU time is what a dedicated real-time core
would see. :func:`timing_table` runs controllers at several frequencies and tabulates both
with the transmissibility.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

import numpy as np

from ._evaluate import Sine, closed_loop
from ._plants import Plant
from ._registry import make_controller

#: Columns of :func:`timing_table`.
TIMING_COLUMNS = ["controller", "actuator", "freq_hz", "T_pct", "failures", "wall_ms_median", "wall_ms_p99",
                  "cpu_ms_median", "cpu_ms_p99"]


class Timed:
    """A controller wrapped to time each call (wall clock and thread CPU time).

    Forwards ``reset``, ``prepare`` and ``linear_system`` (if the controller has them), ``name`` and ``failures``;
    ``solve_times`` is the controller's own list if it keeps one, else the call times.

    Parameters
    ----------
    ctl : controller
        Anything with ``reset()`` and ``__call__(t, meas)``.
    """

    def __init__(self, ctl: Any) -> None:
        self.ctl = ctl
        self.name = getattr(ctl, "name", "controller")
        self.wall: list[float] = []
        self.cpu: list[float] = []
        prep = getattr(ctl, "prepare", None)
        if callable(prep):
            self.prepare = prep
        lin = getattr(ctl, "linear_system", None)
        if callable(lin):  # the closed loop's steady-state judgement reads the linear loop's poles
            self.linear_system = lin

    def reset(self) -> None:
        """Reset the controller and forget the times."""
        self.ctl.reset()
        self.wall = []
        self.cpu = []

    def __call__(self, t: float, meas) -> float:
        c0 = time.thread_time()
        t0 = time.perf_counter()
        u = self.ctl(t, meas)
        self.wall.append(time.perf_counter() - t0)
        self.cpu.append(time.thread_time() - c0)
        return u

    @property
    def failures(self) -> int:
        """The controller's failure count."""
        return int(getattr(self.ctl, "failures", 0) or 0)

    @property
    def solve_times(self) -> list[float]:
        """The controller's own solve times if it keeps them, else the call times (s)."""
        return list(getattr(self.ctl, "solve_times", []) or []) or list(self.wall)

    def stats(self) -> dict:
        """Median and 99th percentile (ms) of the wall and CPU time per call of the last run."""
        w = np.asarray(self.wall, float) * 1e3
        c = np.asarray(self.cpu, float) * 1e3
        if not len(w):
            return {k: float("nan") for k in TIMING_COLUMNS[-4:]}
        return {"wall_ms_median": float(np.median(w)), "wall_ms_p99": float(np.percentile(w, 99)),
                "cpu_ms_median": float(np.median(c)), "cpu_ms_p99": float(np.percentile(c, 99))}


def timing_table(plant: Plant, controllers: Sequence[str] | dict, freqs_hz: Sequence[float], *,
                 seed: int = 0, options: dict | None = None):
    """Per-step times and T of controllers on the closed loop at each frequency.

    Each controller is called once per control step (1 kHz) by
    :func:`pneustudy.active.closed_loop` with the default settling and measuring times; the
    whole call is timed (estimate, optimisation, bookkeeping). Wall-clock times include
    whatever else the machine runs: compare controllers within one table.

    Parameters
    ----------
    plant : Plant
    controllers : list of str or dict
        Built-in names (designed for ``plant``) or ``{name: controller}``.
    freqs_hz : array_like
        Frequencies (Hz).
    seed : int
        Noise seed.
    options : dict, optional
        ``{name: keyword arguments}`` for the built-ins.

    Returns
    -------
    pandas.DataFrame
        ``TIMING_COLUMNS``, one row per controller and frequency.
    """
    import pandas as pd

    opts = options or {}
    items = controllers.items() if isinstance(controllers, dict) else \
        ((n, make_controller(n, plant, **opts.get(n, {}))) for n in controllers)
    rows = []
    for name, ctl in items:
        timed = Timed(ctl)
        for f in freqs_hz:
            s = closed_loop(plant, timed, Sine(float(f)), seed=seed, name=name).attrs["summary"]
            rows.append({"controller": name, "actuator": plant.actuator.name, "freq_hz": float(f),
                         "T_pct": s["T_pct"], "failures": s["failures"], **timed.stats()})
    return pd.DataFrame(rows)[TIMING_COLUMNS]
