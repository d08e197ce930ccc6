"""How the findings are shown: the counts, the answer in words, the HTML tables and the figure.

Split from :mod:`pneustudy.studies.findings` (which re-exports every public name here): that
module computes the claims and their verdicts, this one turns its frame into sentences, tables
and a plot.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["VERDICTS", "VERDICT_COLORS", "summary", "answer", "headlines", "short_where", "to_html", "plot_findings"]

#: The four verdicts, in the order the page counts them.
VERDICTS = ("reproduced", "differs", "contradicted by the paper itself", "not testable")


def summary(df: pd.DataFrame) -> pd.Series:
    """Number of claims per verdict, in ``VERDICTS`` order (zeros kept).

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`findings` output.
    """
    return df["verdict"].value_counts().reindex(list(VERDICTS), fill_value=0)


def _n(k: int, one: str, many: str) -> str:
    return "none " + one if k == 0 else f"{k} {one if k == 1 else many}"


def answer(df: pd.DataFrame) -> str:
    """The findings in two short sentences of plain words (the page's answer box), from the counts.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`findings` output.
    """
    n = summary(df)
    held, differ, contra, untested = (int(n[v]) for v in VERDICTS)
    first = (f"Of the paper's {len(df)} claims, {_n(held, 'holds', 'hold')} with the study's model"
             + (f" and {_n(differ, 'does', 'do')} not." if differ else "."))
    rest = [x for x in (f"the paper's own numbers contradict {contra}" if contra else "",
                        f"{untested} cannot be tested here" if untested else "") if x]
    return first + (f" Of the rest, {' and '.join(rest)}." if rest else "")


_PLAIN = {"reproduced": "the claim holds", "differs": "the claim does not hold",
          "contradicted by the paper itself": "the paper's own numbers contradict the claim",
          "not testable": "the study cannot test the claim"}


def headlines(df: pd.DataFrame) -> list[str]:
    """One plain sentence per claim of the paper's abstract (the ``where`` of the row starts with
    *Abstract*): the claim, what the study computes for it, the verdict in words.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`findings` output.
    """
    from ..units import fmt_sig

    out = []
    for r in df[df["where"].str.startswith("Abstract")].itertuples():
        unit = "" if r.unit == "-" else r.unit
        ours = "no value" if not np.isfinite(r.ours) else fmt_sig(r.ours, unit)
        out.append(f"The paper says {r.claim}; the study's model gives {ours}, so {_PLAIN[r.verdict]}.")
    return out


#: Colours of the verdicts in :func:`plot_findings`.
VERDICT_COLORS = {"reproduced": "#2a9d55", "differs": "#e07b00", "contradicted by the paper itself": "#b03060",
                  "not testable": "#8c8c8c"}


def _fmt(v: float, unit: str) -> str:
    if v is None or not np.isfinite(v):
        return "-"
    u = "" if unit == "-" else (" %" if unit == "%" else f" {unit}")
    return f"{v:.3g}{u}"


_TEST_WORDS = {"approx": "within {tol:.0f} %", "at_most": "at most", "at_least": "at least", "equal": "equal (+/- {tol:g})"}


def short_where(where: str) -> str:
    """The paper's places of a claim in short form (``Section 5.1, simulation 1 (Fig 9-10)`` -> ``Sec 5.1 sim 1``).

    Parameters
    ----------
    where : str
        The ``where`` column of :func:`findings`.
    """
    out = []
    for part in where.split("; "):
        p = re.sub(r"Section (\d)", r"Sec \1", part)
        p = p.replace(" (Conclusions)", "").replace("findings ", "").replace(", simulation ", " sim ")
        p = p.replace("conclusions of the simulations ", "concl. ").replace(" paragraph", "")
        p = re.sub(r" \(Fig [^)]*\)", "", p)
        p = p.replace(", (", " (")
        p = re.sub(r", Fig \d+\w?$", "", p)
        if p not in out:
            out.append(p)
    return "; ".join(out)


def to_html(df: pd.DataFrame, part: str = "claims") -> str:
    """The findings as HTML tables for the book.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`findings` output.
    part : {'claims', 'tests'}
        ``claims``: number, claim and place, paper, ours, verdict, link (the answer);
        ``tests``: number, what we compare, the test, what the paper's own numbers give.

    Returns
    -------
    str
        A ``<table class="findings">`` (or ``findings-tests``); each verdict cell carries the
        class ``verdict-<word>``.
    """
    import html

    if part not in ("claims", "tests"):
        raise ValueError(f"part: {part!r} is not allowed; allowed: claims, tests")
    rows = []
    for n, (_, r) in enumerate(df.iterrows(), start=1):
        if part == "claims":
            v = r["verdict"]
            page = r["link"].partition("#")[0].replace(".html", "")
            rows.append(
                f"<tr><td>{n}</td>"
                f"<td>{html.escape(r['claim'])} <small>({html.escape(short_where(r['where']))})</small></td>"
                f"<td>{_fmt(r['paper'], r['unit'])}</td><td>{_fmt(r['ours'], r['unit'])}</td>"
                f"<td class=\"verdict-{v.split()[0]}\" style=\"color:{VERDICT_COLORS[v]};font-weight:bold\">{v}</td>"
                f"<td><a href=\"{html.escape(r['link'])}\">{html.escape(page)}</a></td></tr>")
        else:
            tol = 100 * r["tol"] if r["test"] == "approx" else r["tol"]
            test = _TEST_WORDS[r["test"]].format(tol=tol)
            imp = (f"{_fmt(r['implied'], r['unit'])}: {html.escape(r['implied_from'])}"
                   if np.isfinite(r["implied"]) else "")
            rows.append(f"<tr><td>{n}</td><td>{html.escape(r['quantity'])}</td><td>{html.escape(test)}</td>"
                        f"<td>{imp}</td></tr>")
    if part == "claims":
        head = "<tr><th>#</th><th>claim (where)</th><th>paper</th><th>ours</th><th>verdict</th><th>shown in</th></tr>"
        cls = "findings"
    else:
        head = "<tr><th>#</th><th>what we compare</th><th>test</th><th>the paper's own other numbers</th></tr>"
        cls = "findings-tests"
    return (f'<table class="{cls}" style="font-size:0.8em;width:100%">'
            f"<thead>{head}</thead><tbody>{''.join(rows)}</tbody></table>")


def plot_findings(df: pd.DataFrame, ax: Any = None, set_name: str | None = None) -> Any:
    """Ours / paper per claim on a log axis, coloured by verdict, with the ``approx`` tolerance band.

    Parameters
    ----------
    df : pandas.DataFrame
        :func:`findings` output.
    ax : matplotlib Axes, optional
    set_name : str, optional
        The parameter set ``df`` was computed with, named in the title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import textwrap

    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    d = df.iloc[::-1].reset_index(drop=True)
    if ax is None:
        fig, ax = plt.subplots(figsize=(8.5, 0.3 * len(d) + 1.2))
    else:
        fig = ax.figure
    tol = float(df.loc[df["test"] == "approx", "tol"].iloc[0]) if (df["test"] == "approx").any() else 0.2
    ax.axvspan(1 - tol, 1 + tol, color="0.9", zorder=0)
    ax.axvline(1.0, color="0.5", lw=0.8)
    ratio = d["ours"] / d["paper"]
    lo, hi = 1.0, 1.0
    for i, r in d.iterrows():
        col = VERDICT_COLORS[r["verdict"]]
        if np.isfinite(ratio[i]):
            x = float(ratio[i])
            lo, hi = min(lo, x), max(hi, x)
            ax.plot([1, x], [i, i], color=col, lw=1, alpha=0.6)
            ax.plot(x, i, "o", color=col, ms=6)
        if np.isfinite(r["implied"]):
            x = float(r["implied"] / r["paper"])
            lo, hi = min(lo, x), max(hi, x)
            ax.plot(x, i, "D", mfc="none", mec=VERDICT_COLORS["contradicted by the paper itself"], ms=6)
    lo, hi = lo / 1.5, hi * 1.5
    for i, r in d.iterrows():
        if not np.isfinite(ratio[i]):
            ax.text(1.0, i, "  not testable", va="center", fontsize=8, color=VERDICT_COLORS["not testable"])
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.set_yticks(range(len(d)))
    # numbered as the rows of the findings table (the paper's order), so a shortened claim is found there
    ax.set_yticklabels([f"{len(d) - i}. " + textwrap.shorten(r["claim"], 48, placeholder="...")
                        for i, r in d.iterrows()], fontsize=8.5)
    ax.set_ylim(-0.7, len(d) - 0.3)
    ax.set_xlabel("ours / paper (-), log scale (for a bound: ours / bound)")
    handles = [Line2D([], [], marker="o", ls="", color=c, label=v) for v, c in VERDICT_COLORS.items()
               if v != "not testable"]
    handles.append(Line2D([], [], marker="D", ls="", mfc="none",
                          mec=VERDICT_COLORS["contradicted by the paper itself"],
                          label="the paper's own other numbers / paper"))
    handles.append(plt.Rectangle((0, 0), 1, 1, color="0.9", label=f"within {100 * tol:.0f} % of the paper"))
    ax.legend(handles=handles, fontsize=8, loc="lower left", framealpha=0.95)
    ax.grid(True, axis="x", which="both", alpha=0.3)
    counts = summary(df)
    ax.set_title((f"parameter set {set_name}\n" if set_name else "") + "The paper's claims: "
                 + ", ".join(f"{n} {v}" for v, n in counts.items()), fontsize=10)
    fig.tight_layout()
    return fig
