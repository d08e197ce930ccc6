"""Table 2 study: the members of a family of sets with their numbers; private.

Re-exported by :mod:`pneustudy.studies.table2`.
"""

from __future__ import annotations

import json
from typing import Any

import pandas as pd

from .. import params as _params
from ._t2_frame import table2_frame
from .selection import STORE_META, candidates_table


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
    stale = set(json.loads(STORE_META.read_text()).get("stale", [])) if STORE_META.exists() else set()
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
            from .claims import paper_claims

            cl = paper_claims(info.set_name)
            r.update({"claims_held": int(cl["holds"].sum()), "claims_total": int(len(cl))})
        rows.append(r)
    return pd.DataFrame(rows)
