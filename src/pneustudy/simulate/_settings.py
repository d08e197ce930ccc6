"""What a run returns and the rarely changed options of a run: :class:`SimulationResult`, :class:`SimulationSettings`, the column lists."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._grid import AUTO_EXTEND, MEMORY
from .._validate import check_positive
from ..rig import RigModel

@dataclass
class SimulationResult:
    """Output of :func:`simulate`.

    Attributes
    ----------
    timeseries : pandas.DataFrame
        Columns ``t`` (s), ``Xi``, ``X0`` (m), ``vi``, ``v0`` (m/s), ``z`` (m), ``F_gas``,
        ``F_rubber`` (elastic + fractional), ``F_friction`` (N, all ``n`` springs), and
        ``pressure_abs`` (Pa); with a compliant mount also ``q`` (m, payload relative to the
        platform from the unloaded mount) and ``vp`` (m/s, payload velocity).
    summary : dict
        ``T_pct`` (Eq 28 over the window, platform velocity: the sensor) and
        :data:`SUMMARY_COLUMNS` (velocities over the window, pressure and stroke over the
        whole run; ``v_payload_peak_mps`` equals ``v_platform_peak_mps`` for a rigid mount),
        plus the operating point.
    model : RigModel
    T_periods : numpy.ndarray
        Transmissibility of each period (or block), to see the transient.
    """

    timeseries: Any
    summary: dict[str, Any]
    model: RigModel
    T_periods: np.ndarray = field(repr=False)

    def summary_frame(self):
        """The summary as a one-row :class:`pandas.DataFrame`."""
        import pandas as pd

        return pd.DataFrame([self.summary])


def excitation_arrays(excitation: Any, excitation_dt: float | None, dt: float | None,
                       duration: float | None) -> tuple[np.ndarray, np.ndarray, float, int]:
    try:
        xs = np.asarray(excitation, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("excitation: expected a 1-D array of bogie displacements (m)") from None
    if xs.ndim != 1 or xs.size < 3:
        raise ValueError(f"excitation: expected a 1-D array of at least 3 samples, got shape {xs.shape}")
    if not np.all(np.isfinite(xs)):
        bad = int(np.nonzero(~np.isfinite(xs))[0][0])
        raise ValueError(f"excitation: sample {bad} is {xs[bad]!r}; all samples must be finite")
    if excitation_dt is None:
        raise ValueError("excitation_dt: required with a sampled excitation (sample spacing in s)")
    es = check_positive("excitation_dt", excitation_dt, unit="s")
    t_s = es * np.arange(xs.size)
    h = es if dt is None else check_positive("dt", dt, unit="s")
    T_end = t_s[-1] if duration is None else min(check_positive("duration", duration, unit="s"), t_s[-1])
    nsteps = int(math.floor(T_end / h + 1e-9))
    if nsteps < 2:
        raise ValueError(f"duration: {T_end:g} s gives fewer than 2 steps of {h:g} s")
    t = h * np.arange(nsteps + 1)
    xi = xs if (dt is None and nsteps + 1 == xs.size) else np.interp(t, t_s, xs)
    xi = xi[: nsteps + 1]
    vi = np.gradient(xi, h)
    return np.ascontiguousarray(xi), np.ascontiguousarray(vi), h, nsteps


@dataclass(frozen=True)
class SimulationSettings:
    """The rarely changed options of :func:`simulate`, frozen; :data:`DEFAULT_SETTINGS` holds the defaults.

    ``simulate(p, f, settings=s, **options)`` runs with ``s`` (default
    :data:`DEFAULT_SETTINGS`) with any of these fields given as keywords applied on top
    (``s.replace(**options)``), so calls written with the old keywords work unchanged.

    Parameters
    ----------
    excitation_dt : float, optional
        Spacing (s) of a sampled ``excitation``.
    start, friction_on, friction_model, v_smooth, inlet_damping, stroke
        See :meth:`pneustudy.rig.RigModel.from_params`.
    initial_displacement, initial_velocity : float
        ``z(0)`` (m) and ``X0'(0)`` (m/s); default at rest in equilibrium.
    discard : float, optional
        Seconds of transient to drop (rounded up to whole periods); default automatic.
    tol : float
        Period-to-period relative change of T that counts as steady (default 1e-3).
    steps_per_period : int, optional
        Override of the default step choice (``>= 20``).
    method : {'fast', 'reference'}
        Compiled kernel with the exponential-sum history (default) or the plain numpy
        full-memory reference (slow: O(N^2)).
    scheme : {'wsgd', 'gl'}
        Discrete fractional derivative: second-order weighted shifted GL or first-order GL.
    memory : int
        Exact history terms ``K`` of the fast method.
    auto_extend : int
        With the automatic duration, a run that has not settled is continued to twice the
        periods, at most this many times (default 3, i.e. up to 8x); 0 disables. The
        continued run is the longer run itself (same state, same history; the exponential
        sum is fitted for the longest possible run from the start). A run (fast method) still
        not settled after the extensions is run again, from the start, for as long as the
        rig's slowest mode needs to decay (``pneustudy._grid.decay_duration``: 7 e-folds of
        the linearised rig's slowest mode plus the default duration, at most 300 s), when
        that is longer; runs that settle are not affected.

    Examples
    --------
    >>> from pneustudy import simulate
    >>> s = simulate.SimulationSettings(friction_model="tanh", tol=1e-4)
    >>> s.replace(tol=1e-3).tol
    0.001
    """

    excitation_dt: float | None = None
    start: Literal["balanced", "settle"] = "balanced"
    friction_on: Literal["absolute", "relative"] = "absolute"
    friction_model: Literal["coulomb", "tanh"] = "coulomb"
    v_smooth: float = 1e-3
    inlet_damping: float = 0.0
    stroke: float | None = None
    initial_displacement: float = 0.0
    initial_velocity: float = 0.0
    discard: float | None = None
    tol: float = 1e-3
    steps_per_period: int | None = None
    method: Literal["fast", "reference"] = "fast"
    scheme: Literal["wsgd", "gl"] = "wsgd"
    memory: int = MEMORY
    auto_extend: int = AUTO_EXTEND

    def replace(self, **options: Any) -> "SimulationSettings":
        """A copy with ``options`` changed; an unknown name raises TypeError listing the fields.

        Parameters
        ----------
        **options
            Field values.
        """
        from dataclasses import fields, replace

        names = [f.name for f in fields(self)]
        bad = [k for k in options if k not in names]
        if bad:
            raise TypeError(f"simulate() got an unexpected keyword argument {bad[0]!r}; "
                            f"allowed: {', '.join(names)} (SimulationSettings) or the keywords of simulate")
        return replace(self, **options) if options else self
