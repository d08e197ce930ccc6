"""Table 2 study: the table regenerated for any parameter set, model and protocol; private.

Re-exported by :mod:`pneustudy.studies.table2`.
"""

from __future__ import annotations

from typing import Mapping

import pandas as pd

from ... import calibrate, mechanisms, paperdata, params as _params, protocol
from ...calibrate import NONLINEAR, ModelSpec
from ...params import ParameterSet
from ._registry import CANDIDATES, all_candidates


#: Columns of the regenerated Table 2.
TABLE2_COLUMNS = ["freq_hz", "mass_kg", "pressure_bar", "paper_sim_pct", "paper_exp_pct", "model_pct",
                  "err_vs_sim_pct", "err_vs_exp_pct"]


def _model_of(name: str) -> tuple[ModelSpec | str, dict[str, float]]:
    """Model and extras recorded in a saved set's ``[meta]`` (plain linear when none)."""
    meta = calibrate.read_meta(name)
    if "reading" in meta:  # a set of studies.readings: the paper's model, read one way
        fo = meta.get("friction_on", "none")
        if fo in ("absolute", "relative"):
            return ModelSpec(f"reading_{meta['reading']}", mechanisms.nonlinear_predictor(fo, meta.get("source", "amplitude"),
                                                                                "steady"), {},
                             "nonlinear rig, steady state, the reading's friction and source"), {}
        return "linear", {}
    mname = meta.get("model", "linear")
    extras = {k[len("extra_"):]: float(v) for k, v in meta.items() if k.startswith("extra_")}
    if mname in CANDIDATES:
        return CANDIDATES[mname].model, extras
    if mname == "nonlinear":
        return NONLINEAR, extras
    if mname == "linear":
        return mname, extras
    cands = all_candidates()
    if mname in cands:
        return cands[mname].model, extras
    raise ValueError(f"set {name!r}: [meta] model {mname!r} is unknown; allowed: linear, nonlinear, "
                     + ", ".join(cands))


def set_model(name: str) -> tuple[ModelSpec | str, dict[str, float]]:
    """The model and extra parameters a saved set's ``[meta]`` records (``'linear'`` when none).

    Parameters
    ----------
    name : str
        Set name in ``data/params`` (or a ``.toml`` path).

    Returns
    -------
    (str or ModelSpec, dict)
        For :func:`pneustudy.calibrate.predict_pct`.
    """
    return _model_of(name)


def table2_frame(pset_or_name: ParameterSet | str = _params.DEFAULT_SET, model: str | ModelSpec | None = None,
                 extras: Mapping[str, float] | None = None, protocol: str = "steady") -> pd.DataFrame:
    """Table 2 regenerated: the paper's two columns beside the model, with relative errors.

    Parameters
    ----------
    pset_or_name : ParameterSet or str
        A parameter set, or the name of one in ``data/params`` (default :data:`pneustudy.params.DEFAULT_SET`). A saved
        set brings its model and extra parameters from its ``[meta]`` (see
        :func:`pneustudy.calibrate.save`); a ParameterSet uses the linear model.
    model : str or ModelSpec, optional
        Override the model: ``'linear'`` (:mod:`pneustudy.linear`, which includes the payload
        mount of a set that has one), ``'nonlinear'`` (:data:`NONLINEAR`: the time-domain rig,
        40/100 Hz rows at the measured source velocity, 3/7/10 Hz at 5 mm; about 1 s), a
        candidate key or a ModelSpec.
    extras : mapping, optional
        Override the model's extra parameters.
    protocol : {'steady', 'paper'}
        ``steady`` (default): the model as resolved. ``paper``: from rest, 1 s, Eq 28 over the
        whole record, 5 mm source (:mod:`pneustudy.protocol`): the linear rig's exact 1 s
        transient, or the nonlinear simulator run that way (with a reading set's friction).
        A candidate that is not the rig itself (floor, describing functions) raises.

    Returns
    -------
    pandas.DataFrame
        :data:`TABLE2_COLUMNS`, the 11 rows in the paper's order; ``paper_*`` columns are
        :func:`pneustudy.paperdata.table2` exactly; ``err = (model - paper)/paper`` in %.
    """
    ex: dict[str, float] = {}
    meta: dict = {}
    if isinstance(pset_or_name, str):
        pset = calibrate.resolve_base(pset_or_name)
        mdl, ex = _model_of(pset_or_name)
        meta = calibrate.read_meta(pset_or_name)
    elif isinstance(pset_or_name, ParameterSet):
        pset, mdl = pset_or_name, "linear"
    else:
        raise ValueError(f"pset_or_name: expected a ParameterSet or a set name, got {type(pset_or_name).__name__}")
    if model is not None:
        mdl = CANDIDATES[model].model if isinstance(model, str) and model in CANDIDATES else model
        if isinstance(mdl, str) and mdl == "nonlinear":
            mdl = NONLINEAR
        if not isinstance(mdl, ModelSpec) or mdl.extras.keys() != dict(ex).keys():
            ex = {k: v for k, v in ex.items() if isinstance(mdl, ModelSpec) and k in mdl.extras}
    ex.update(extras or {})
    if protocol != "steady":
        mdl = protocol_model(mdl, protocol, meta if model is None or model == "nonlinear" else
                             {k: v for k, v in meta.items() if k != "friction_on"})
        ex = {k: v for k, v in ex.items() if isinstance(mdl, ModelSpec) and k in mdl.extras}
    t2 = paperdata.table2()
    rows = t2[["freq_hz", "mass_kg", "pressure_bar"]]
    T = calibrate.predict_pct(pset, rows, mdl, ex)
    out = pd.DataFrame({
        "freq_hz": t2["freq_hz"], "mass_kg": t2["mass_kg"], "pressure_bar": t2["pressure_bar"],
        "paper_sim_pct": t2["sim_pct"], "paper_exp_pct": t2["exp_pct"], "model_pct": T,
    })
    out["err_vs_sim_pct"] = 100.0 * (out["model_pct"] - out["paper_sim_pct"]) / out["paper_sim_pct"]
    out["err_vs_exp_pct"] = 100.0 * (out["model_pct"] - out["paper_exp_pct"]) / out["paper_exp_pct"]
    return out[TABLE2_COLUMNS].reset_index(drop=True)


#: Candidate models that are the loss-factor rig plus the measurement floor, by name: the
#: steady-state and the paper-protocol predictor (:func:`protocol_model` swaps them).
FLOOR_LF_MODELS = ("floor_nr", "floor_nr_1s", "floor_lf_1s")


def protocol_model(model, protocol_name: str, meta: Mapping | None = None):
    """The model that computes a set's Table 2 rows under ``protocol_name``.

    A loss-factor rig seen through the measurement floor (``FLOOR_LF_MODELS``) becomes its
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
        pred = mechanisms.predict_floor_lf_paper if protocol_name == "paper" else mechanisms.predict_floor_lf
        return ModelSpec(f"{name}_{protocol_name}", pred, model.extras,
                         f"loss-factor rig ({protocol_name} protocol) seen through the measurement floor")
    if protocol_name == "steady":
        return model
    fo = str(meta.get("friction_on", ""))
    if name == "nonlinear" or fo in ("absolute", "relative"):
        fo = fo if fo in ("absolute", "relative") else "absolute"
        src = str(meta.get("source", "amplitude")) if "reading" in meta else "amplitude"
        return ModelSpec(f"nonlinear_paper_{fo}", mechanisms.nonlinear_predictor(fo, src), {},
                         "nonlinear rig, paper protocol (1 s from rest; 5 mm, or a reading's quoted velocities)")
    if isinstance(model, ModelSpec) and "rubber_eta100" in model.extras:
        return ModelSpec(f"{name}_paper", mechanisms.predict_lf_paper, model.extras, "two-mass rig, 1 s from rest")
    if name in ("linear", "paper", "two_mass", "two_mass_phys", "paper_steady") or name.endswith("_1s"):
        return ModelSpec("linear_paper", mechanisms.predict_linear_paper, {}, "linear rig, paper protocol (1 s from rest)")
    raise ValueError(f"protocol: 'paper' is not defined for model {name!r} (not the rig itself); "
                     "allowed with --model linear or nonlinear")
