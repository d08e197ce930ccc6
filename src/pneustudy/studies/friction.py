"""How much the bearing friction (Eq 19) changes the transmissibility: the sweep with and without it."""

from __future__ import annotations

from typing import Any, Iterable

import pandas as pd

from .. import params as _params, simulate
from ..params import ParameterSet

__all__ = ["friction_effect"]


def friction_effect(freq_hz: Iterable[float] | float, mass_kg: Iterable[float] | float | None = None,
                    pressure_bar: Iterable[float] | float | None = None, *,
                    params: ParameterSet | str | None = None, **kwargs: Any):
    """How much the bearing friction (Eq 19) changes T: the sweep with and without it.

    Parameters
    ----------
    freq_hz, mass_kg, pressure_bar : float or sequence
        Axes as in :func:`pneustudy.simulate.sweep`.
    params : ParameterSet or str, optional
        Base set (default :data:`pneustudy.params.DEFAULT_SET`); its ``rig.friction`` is the
        "with friction" case.
    **kwargs
        Passed to :func:`pneustudy.simulate.sweep` (``progress``, ``n_jobs``, ``friction_model`` ...).

    Returns
    -------
    pandas.DataFrame
        ``freq_hz, mass_kg, pressure_bar, friction, T_pct`` (with friction),
        ``T_pct_frictionless``, ``dT_pct`` (percentage points) and ``dT_rel_pct``
        (relative change of T, %), plus ``settled`` (both runs settled).
    """
    if params is None or isinstance(params, str):
        params = _params.load(params)
    f = params.rig.friction
    on = simulate.sweep(freq_hz, mass_kg, pressure_bar, params=params, **kwargs)
    off = simulate.sweep(freq_hz, mass_kg, pressure_bar, params=params.with_values({"rig.friction": 0.0}), **kwargs)
    out = pd.DataFrame({"freq_hz": on["freq_hz"], "mass_kg": on["mass_kg"],
                        "pressure_bar": on["pressure_bar"], "friction": f, "T_pct": on["T_pct"],
                        "T_pct_frictionless": off["T_pct"].to_numpy()})
    out["dT_pct"] = out["T_pct"] - out["T_pct_frictionless"]
    out["dT_rel_pct"] = 100.0 * out["dT_pct"] / out["T_pct_frictionless"]
    out["settled"] = on["settled"].to_numpy() & off["settled"].to_numpy()
    return out
