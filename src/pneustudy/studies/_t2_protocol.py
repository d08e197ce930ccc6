"""Table 2 study: row predictors under either protocol, shared by the selection and the readings; private.

Re-exported where needed by :mod:`pneustudy.studies.table2`, :mod:`pneustudy.studies.selection`
and :mod:`pneustudy.studies.readings`. Every predictor has the signature of
:attr:`pneustudy.calibrate.ModelSpec.predict`: ``(pset, extras, rows) -> |T|`` per row.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
import pandas as pd

from .. import linear, mechanisms, protocol, spring
from ..calibrate import ModelSpec
from ..params import ParameterSet
from ._t2_candidates import AMPLITUDE_PRINTED, op_groups, row_excitation

__all__ = ["op_groups", "source_amplitude", "predict_linear_paper", "nonlinear_predictor", "rubber_b_from_eta",
           "with_eta", "predict_lf", "predict_lf_paper", "predict_floor_lf", "predict_floor_lf_paper",
           "FLOOR_LF_MODELS", "protocol_model", "append_meta"]


def source_amplitude(freq_hz) -> np.ndarray:
    """Bogie amplitude (m) per row: the measured source peak velocity / w at 40/100 Hz, else 5 mm.

    Parameters
    ----------
    freq_hz : array_like
    """
    from .. import paperdata

    ex = paperdata.experiments()
    vmax = {float(k): float(v) for k, v in ex.groupby("freq_hz")["source_peak_velocity_m_s"].first().items()}
    f = np.asarray(freq_hz, float)
    return np.array([vmax[float(fi)] / (2 * math.pi * fi) if float(fi) in vmax else AMPLITUDE_PRINTED for fi in f])


def _linear_paper(method: str) -> Callable:
    def predict(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
        T = np.empty(len(rows))
        for p, idx, w in op_groups(pset, rows):
            T[idx] = protocol.transmissibility(p, w / (2 * math.pi), protocol="paper", method=method)
        return T
    predict.__name__ = f"linear_paper_{method}"
    return predict


#: The linear rig (with its mount if any) under the paper protocol: exact, and the rational form
#: the fits use (about 15 times faster, within 0.6 %).
predict_linear_paper = _linear_paper("exact")
predict_linear_paper_rational = _linear_paper("rational")


def nonlinear_predictor(friction_on: str, source: str, protocol_name: str = "paper") -> Callable:
    """A predictor running the nonlinear simulator on each row.

    Parameters
    ----------
    friction_on : {'absolute', 'relative'}
        Eq 19 on the platform velocity or on the velocity relative to the bogie.
    source : {'amplitude', 'velocity'}
        The stated 5 mm, or the quoted peak velocities at 40/100 Hz (5 mm elsewhere).
    protocol_name : {'paper', 'steady'}

    Returns
    -------
    callable
        A :attr:`~pneustudy.calibrate.ModelSpec.predict`; a row whose run hits an end stop is NaN.
    """
    protocol.check_protocol(protocol_name)
    opts = protocol.simulate_options(protocol_name)

    def predict(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
        from .. import simulate
        from ..rig import RigError

        T = np.empty(len(rows))
        for i, r in enumerate(rows.itertuples(index=False)):
            p = pset.operating_point(mass_kg=float(r.mass_kg), pressure_bar=float(r.pressure_bar))
            p = protocol.paper_source(p) if source == "amplitude" else row_excitation(p, float(r.freq_hz))
            try:
                T[i] = simulate.simulate(p, float(r.freq_hz), timeseries=False, friction_on=friction_on,
                                         **opts).summary["T_pct"] / 100.0
            except RigError:
                T[i] = math.nan
        return T
    return predict


def rubber_b_from_eta(p: ParameterSet, eta100: float) -> float:
    """The ``b`` that gives the connector the loss factor ``eta100`` at 100 Hz (Eq 15 solved for b).

    For ``0 < a <= 1`` the loss factor of ``k_x + b (j w)^a`` rises with frequency, so
    ``eta100 <= 1`` keeps it at most 1 over 1-100 Hz:
    ``b = eta k_x / (w^a (sin(a pi/2) - eta cos(a pi/2)))``, ``w = 2 pi 100 Hz``.

    Parameters
    ----------
    p : ParameterSet
        Geometry and rubber (``k_x`` of Eq 17, ``a``).
    eta100 : float
        Loss factor at 100 Hz, ``0 <= eta100 < tan(a pi/2)``.
    """
    kx = spring.rubber_stiffness(p.geometry, p.rubber)
    try:
        return spring.damping_for_loss_factor(kx, p.rubber.alpha, eta100, 2 * math.pi * 100.0)
    except ValueError as exc:
        raise ValueError(str(exc).replace("eta:", "eta100:", 1)) from None


def with_eta(pset: ParameterSet, ex: Mapping[str, float]) -> ParameterSet:
    """``pset`` with ``rubber.b`` from ``ex['rubber_eta100']`` (:func:`rubber_b_from_eta`).

    Parameters
    ----------
    pset : ParameterSet
    ex : mapping
    """
    return pset.with_values({"rubber.b": rubber_b_from_eta(pset, ex["rubber_eta100"])}, source="calibrated",
                            note="from the fitted loss factor at 100 Hz (rubber_eta100)")


def predict_lf(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """The linear rig, steady state, with ``b`` set by the loss factor at 100 Hz (NaN if impossible)."""
    try:
        p = with_eta(pset, ex)
    except ValueError:
        return np.full(len(rows), np.nan)
    T = np.empty(len(rows))
    for q, idx, w in op_groups(p, rows):
        T[idx] = linear.transmissibility(q, w / (2 * math.pi))
    return T


def predict_lf_paper(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """As :func:`predict_lf` under the paper protocol (rational closed form, as fitted)."""
    try:
        p = with_eta(pset, ex)
    except ValueError:
        return np.full(len(rows), np.nan)
    return predict_linear_paper_rational(p, ex, rows)


def _floor(T: np.ndarray, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    return mechanisms.measurement_floor(T, rows["freq_hz"].to_numpy(float), ex["floor_t40"], ex["floor_beta"])


def predict_floor_lf(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`predict_lf` (steady state) seen through the measurement floor
    (:func:`pneustudy.mechanisms.measurement_floor`, extras ``floor_t40``, ``floor_beta``)."""
    return _floor(predict_lf(pset, ex, rows), ex, rows)


def predict_floor_lf_paper(pset: ParameterSet, ex: Mapping[str, float], rows: pd.DataFrame) -> np.ndarray:
    """:func:`predict_lf_paper` (1 s from rest) seen through the measurement floor."""
    return _floor(predict_lf_paper(pset, ex, rows), ex, rows)


#: Candidate models that are the loss-factor rig plus the measurement floor, by name: the
#: steady-state and the paper-protocol predictor (:func:`protocol_model` swaps them).
FLOOR_LF_MODELS = ("floor_nr", "floor_nr_1s", "floor_lf_1s")


def protocol_model(model, protocol_name: str, meta: Mapping | None = None):
    """The model that computes a set's Table 2 rows under ``protocol_name``.

    A loss-factor rig seen through the measurement floor (:data:`FLOOR_LF_MODELS`) becomes its
    rig under ``protocol_name`` with the same floor. Otherwise ``steady`` returns ``model``
    unchanged, and ``paper`` (from rest, 1 s, Eq 28 over the record,
    5 mm): the linear rig becomes its exact 1 s transient (:func:`pneustudy.protocol.transmissibility`);
    the nonlinear one, or a set whose ``[meta] friction_on`` is ``absolute``/``relative``
    (the readings), the simulator with :func:`pneustudy.protocol.simulate_options` and the
    stated 5 mm source (a reading's own source, ``[meta] source``, if it has one).

    Parameters
    ----------
    model : str or ModelSpec
        ``'linear'``, ``'nonlinear'`` or a ModelSpec.
    protocol_name : {'steady', 'paper'}
    meta : mapping, optional
        The set's ``[meta]``.

    Returns
    -------
    str or ModelSpec

    Raises
    ------
    ValueError
        A candidate model that is not the rig itself (a floor, a describing function) has no
        defined 1 s reading.
    """
    protocol.check_protocol(protocol_name)
    meta = dict(meta or {})
    name = model if isinstance(model, str) else getattr(model, "name", "")
    if isinstance(model, ModelSpec) and name in FLOOR_LF_MODELS:  # the rig under either protocol, then the floor
        pred = predict_floor_lf_paper if protocol_name == "paper" else predict_floor_lf
        return ModelSpec(f"{name}_{protocol_name}", pred, model.extras,
                         f"loss-factor rig ({protocol_name} protocol) seen through the measurement floor")
    if protocol_name == "steady":
        return model
    fo = str(meta.get("friction_on", ""))
    if name == "nonlinear" or fo in ("absolute", "relative"):
        fo = fo if fo in ("absolute", "relative") else "absolute"
        src = str(meta.get("source", "amplitude")) if "reading" in meta else "amplitude"
        return ModelSpec(f"nonlinear_paper_{fo}", nonlinear_predictor(fo, src), {},
                         "nonlinear rig, paper protocol (1 s from rest; 5 mm, or a reading's quoted velocities)")
    if isinstance(model, ModelSpec) and "rubber_eta100" in model.extras:
        return ModelSpec(f"{name}_paper", predict_lf_paper, model.extras, "two-mass rig, 1 s from rest")
    if name in ("linear", "paper", "two_mass", "two_mass_phys", "paper_steady") or name.endswith("_1s"):
        return ModelSpec("linear_paper", predict_linear_paper, {}, "linear rig, paper protocol (1 s from rest)")
    raise ValueError(f"protocol: 'paper' is not defined for model {name!r} (not the rig itself); "
                     "allowed with --model linear or nonlinear")


def append_meta(path: Path, extra: Mapping[str, str]) -> None:
    """Insert string keys into the ``[meta]`` table of a saved set, right after ``[meta]``.

    Parameters
    ----------
    path : pathlib.Path
    extra : mapping of str to str
    """
    from ..io import write_atomic

    lines = Path(path).read_text(encoding="utf-8").splitlines()
    i = lines.index("[meta]") + 1
    for k, v in extra.items():
        lines.insert(i, f'{k} = "{v}"')
        i += 1
    write_atomic(path, "\n".join(lines) + "\n")
