"""The findings rows about the experiment for every member of a family (:func:`member_table`).

:func:`pneustudy.studies.findings.family_findings` calls :func:`member_table` with its own
``findings``; this module imports nothing of it (no import cycle).
"""

from __future__ import annotations

from typing import Callable

import pandas as pd

__all__ = ["EXPERIMENT_PAGES", "member_table"]

#: Pages whose claims are about the experiment (Section 5.2, Table 2): the rows
#: :func:`member_table` gives for every member of a family.
EXPERIMENT_PAGES = ("experiments.html", "table2.html")


def member_table(run: Callable[[str], pd.DataFrame], family: str = "experiment", *, rows: str = "experiment",
                 progress: Callable[[str], None] | None = None) -> pd.DataFrame:
    """The findings rows about the experiment, with every member's value and verdict beside each other.

    Parameters
    ----------
    run : callable
        ``run(set_name)`` returns the findings table of one set
        (:func:`pneustudy.studies.findings.findings`).
    family : str
        A family in ``data/params/families`` (:func:`pneustudy.params.load_family`).
    rows : {'experiment', 'all'}
        ``experiment``: the claims whose ``link`` is on one of :data:`EXPERIMENT_PAGES` or whose
        ``keys`` cite Section 5.2 (``s52.``) or the experiments (``exp.``); ``all``: every claim.
    progress : callable, optional
        Called with each member's name before its :func:`pneustudy.studies.findings.findings` run (about 15 s each).

    Returns
    -------
    pandas.DataFrame
        One row per claim: ``id, claim, quantity, unit, paper, link`` and, per member ``M``,
        ``ours_M`` and ``verdict_M`` (:func:`pneustudy.studies.findings.findings` on the member's set).
    """
    from .. import params as _params

    if rows not in ("experiment", "all"):
        raise ValueError(f"rows: {rows!r} is not allowed; allowed 'experiment', 'all'")
    fam = _params.load_family(family)
    say = progress or (lambda name: None)
    out = None
    for member, info in fam.info.items():
        say(member)
        df = run(info.set_name)
        if rows == "experiment":
            about = (df["link"].str.split("#").str[0].isin(EXPERIMENT_PAGES)
                     | df["keys"].str.contains(r"(?:^|[ ,])(?:s52|exp)\.", regex=True))
            df = df[about]
        part = df[["id", "ours", "verdict"]].rename(columns={"ours": f"ours_{member}", "verdict": f"verdict_{member}"})
        out = (df[["id", "claim", "quantity", "unit", "paper", "link"]].merge(part, on="id") if out is None
               else out.merge(part, on="id", how="outer"))
    return out.reset_index(drop=True)
