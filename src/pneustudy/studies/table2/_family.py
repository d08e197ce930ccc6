"""Table 2 study: the family of hypotheses, each member's numbers, the floor's size, the protocol assumption; private.

Also :func:`describe_set`, one sentence saying what a Table 2 set's rig is. Re-exported by
:mod:`pneustudy.studies.table2` and :mod:`pneustudy.studies.selection`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ... import calibrate, mechanisms, paperdata, params as _params, spring, units
from ...params import ParameterSet
from ._frame import table2_frame
from ._registry import all_candidates
from ._store import candidates_table, stale_keys


def family_summary(name: str = "experiment", table: pd.DataFrame | None = None, *,
                   with_claims: bool = True) -> pd.DataFrame:
    """Each member of a family of sets with its numbers: fit, out-of-sample tests, gates, claims.

    Parameters
    ----------
    name : str
        Family in ``data/params/families``.
    table : pandas.DataFrame, optional
        The candidates table (default the stored one).
    with_claims : bool
        Recompute the paper's Fig 9-13 claims for every member (:func:`pneustudy.studies.claims.paper_claims`,
        seconds per member).

    Returns
    -------
    pandas.DataFrame
        One row per member: ``member, set, candidate, protocol``; the member's own set on Table 2
        (its ``[meta]`` model, under the member's protocol): ``exp_within20`` (of 11 rows within 20 % of the experiment),
        ``sim_within10`` (within 10 % of the paper's simulation); its candidate's row of the
        selection: ``loo_within20, loo_max_err_pct, lofo_within20, lofo_max_err_pct, at_bound,
        gates_ok, n_starts, stale``; and ``claims_held``, ``claims_total`` (Fig 9-13).
    """
    fam = _params.load_family(name)
    if table is None:
        table = candidates_table()[0]
    by = table.set_index("candidate")
    stale = set(stale_keys())
    rows = []
    for member, info in fam.info.items():
        t = table2_frame(info.set_name, protocol=info.protocol or "steady")
        r: dict[str, Any] = {"member": member, "set": info.set_name, "candidate": info.candidate,
                             "protocol": info.protocol,
                             "exp_within20": int((t["err_vs_exp_pct"].abs() <= 20 + 1e-9).sum()),
                             "sim_within10": int((t["err_vs_sim_pct"].abs() <= 10 + 1e-9).sum())}
        if info.candidate in by.index:
            c = by.loc[info.candidate]
            r.update({"loo_within20": int(c["loo_within20"]), "loo_max_err_pct": float(c["loo_max_err_pct"]),
                      "lofo_within20": int(c["lofo_within20"]), "lofo_max_err_pct": float(c["lofo_max_err_pct"]),
                      "at_bound": c["at_bound"] if isinstance(c["at_bound"], str) else "",
                      "gates_ok": bool(c["gates_ok"]), "n_starts": int(c["n_starts"]),
                      "stale": info.candidate in stale})
        if with_claims:
            from ..claims import paper_claims

            cl = paper_claims(info.set_name)
            r.update({"claims_held": int(cl["holds"].sum()), "claims_total": int(len(cl))})
        rows.append(r)
    return pd.DataFrame(rows)


def floor_size(name: str = "flanking") -> pd.DataFrame:
    """What a fitted measurement floor must be, in platform motion, at the quoted source velocities.

    The floor ``T_fl = floor_t40 (f / 40 Hz)^-floor_beta`` of a saved set's ``[meta]`` is a
    share of the source signal. With the source peak velocities the paper quotes at 40 and
    100 Hz (:func:`pneustudy.paperdata.experiments`) it is a platform-sensor reading of
    velocity ``T_fl V_s`` (peak), i.e. an RMS velocity ``T_fl V_s / sqrt 2`` and an RMS
    acceleration ``2 pi f`` times that, in m/s^2 and in g: the size a sensor's noise or
    cross-talk would need to have, or the motion an unmeasured path would have to carry.

    Parameters
    ----------
    name : str
        Set name in ``data/params`` whose ``[meta]`` has ``extra_floor_t40`` and ``extra_floor_beta``.

    Returns
    -------
    pandas.DataFrame
        One row per quoted frequency: ``freq_hz``, ``floor_pct``, ``source_peak_m_s``,
        ``floor_rms_m_s``, ``floor_rms_m_s2``, ``floor_rms_g``.
    """
    meta = calibrate.read_meta(name)
    if "extra_floor_t40" not in meta:
        raise ValueError(f"name: set {name!r} has no measurement floor in its [meta] (extra_floor_t40)")
    t40, beta = float(meta["extra_floor_t40"]), float(meta["extra_floor_beta"])
    src = paperdata.experiments().groupby("freq_hz")["source_peak_velocity_m_s"].first()
    f = src.index.to_numpy(float)
    T = t40 * (f / 40.0) ** (-beta)
    v = T * src.to_numpy(float) / math.sqrt(2.0)
    a = 2 * math.pi * f * v
    return pd.DataFrame({"freq_hz": f, "floor_pct": 100 * T, "source_peak_m_s": src.to_numpy(float),
                         "floor_rms_m_s": v, "floor_rms_m_s2": a, "floor_rms_g": a / units.G})


def protocol_assumption(name: str = "flanking") -> pd.DataFrame:
    """A set fitted under the paper protocol, its Table 2 rows under both protocols.

    The 1 s from-rest protocol is what the paper states for its simulations; applying it to
    the measurements is an assumption. This gives, per row, the set's T as fitted (its
    ``[meta]`` candidate, ``paper`` protocol) and the same rig, floor and values in steady
    state (the candidate's steady twin, ``*_1s`` without the suffix), with the errors
    against the experiment.

    Parameters
    ----------
    name : str
        A saved set whose ``[meta] candidate`` ends in ``_1s`` and has a steady twin among
        :func:`all_candidates`.

    Returns
    -------
    pandas.DataFrame
        ``freq_hz, mass_kg, pressure_bar, exp_pct, paper_pct, steady_pct, err_paper_pct,
        err_steady_pct``.
    """
    meta = calibrate.read_meta(name)
    key = str(meta.get("candidate", ""))
    cands = all_candidates()
    twin = key[:-3] if key.endswith("_1s") else ""
    if twin not in cands:
        raise ValueError(f"name: set {name!r} (candidate {key!r}) has no steady-state twin among the candidates")
    ex = {k[len("extra_"):]: float(v) for k, v in meta.items() if k.startswith("extra_")}
    pset = _params.load(name)
    t2 = paperdata.table2()
    rows = t2[["freq_hz", "mass_kg", "pressure_bar"]]
    out = rows.copy()
    out["exp_pct"] = t2["exp_pct"].to_numpy(float)
    out["paper_pct"] = calibrate.predict_pct(pset, rows, cands[key].model, ex)
    out["steady_pct"] = calibrate.predict_pct(pset, rows, cands[twin].model, ex)
    out["err_paper_pct"] = 100 * (out["paper_pct"] / out["exp_pct"] - 1)
    out["err_steady_pct"] = 100 * (out["steady_pct"] / out["exp_pct"] - 1)
    return out.reset_index(drop=True)



def describe_set(pset_or_name: ParameterSet | str = "flanking") -> str:
    """One sentence (Markdown) saying what a Table 2 set's rig is, computed from the set.

    The rig (one mass, or the payload on a compliant mount on a platform), the rubber (order,
    loss factor at 10 and 100 Hz, ``k_x``) and, for a saved set whose ``[meta]`` model
    includes one, the measurement floor (a hypothesis). Chapters glue it instead of typing a
    set's values.

    Parameters
    ----------
    pset_or_name : ParameterSet or str
        A set, or a set name in ``data/params`` (default ``'flanking'``).

    Returns
    -------
    str
    """
    meta: dict = {}
    if isinstance(pset_or_name, str):
        meta = calibrate.read_meta(pset_or_name)
        pset = _params.load(pset_or_name)
    elif isinstance(pset_or_name, ParameterSet):
        pset = pset_or_name
    else:
        raise ValueError(f"pset_or_name: expected a ParameterSet or a set name, got {type(pset_or_name).__name__}")
    p, r = pset, pset.rig
    kx = spring.rubber_stiffness(p.geometry, p.rubber) if p.geometry.L2 > p.rubber.h0 else 0.0
    eta = mechanisms.connector_loss_factor(p, [10.0, 100.0])
    if r.has_mount:
        rig_txt = (f"the payload on a compliant mount ({r.mount_stiffness / 1e3:.0f} kN/m, damping ratio "
                   f"{100 * r.mount_damping_ratio:.1f} %) on a {r.platform_mass:.2f} kg platform")
    else:
        rig_txt = ("the paper's one-mass rig (the payload rigidly on the platform"
                   + (f", platform {r.platform_mass:.2f} kg" if r.platform_mass > 0 else "") + ")")
    if np.all(np.isfinite(eta)):
        loss = f"loss factor {eta[0]:.2g} at 10 Hz, {eta[1]:.2g} at 100 Hz"
    else:
        loss = "a storage stiffness that turns negative with frequency (no loss factor)"
    txt = (f"{rig_txt}, a fractional Kelvin-Voigt rubber of order $a$ = {p.rubber.alpha:.3g} with "
           f"$k_x$ = {kx / 1e3:.2f} kN/m and {loss}")
    if "extra_floor_t40" in meta:
        fl = floor_size(pset_or_name).set_index("freq_hz")
        g = ", ".join(f"{r.floor_rms_g:.1f} g at {f:g} Hz" for f, r in fl.iterrows())
        txt += (f"; the measured $T$ is the rig's combined in power with an unmeasured additive path of "
                f"{100 * float(meta['extra_floor_t40']):.1f} % of the source at 40 Hz falling as "
                f"$f^{{-{float(meta['extra_floor_beta']):.2f}}}$, at the quoted source velocities a platform motion of "
                f"{g} RMS (frame flanking, payload-plate chatter or the data processing, not sensor noise: a "
                "hypothesis; the linear model and the simulator run the rig alone)")
    if meta.get("candidate"):
        proto = meta.get("protocol", "steady")
        txt += (f" (candidate `{meta['candidate']}`, fitted to Table 2 under the `{proto}` protocol"
                + (": 1 s from rest, Eq 28 over the record" if proto == "paper" else ": transient discarded") + ")")
    return txt
