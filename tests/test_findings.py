"""The findings page: every verdict follows the stated rule, every link resolves, no typed numbers."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pneustudy import paperdata
from pneustudy.studies import findings as F

BOOK = Path(__file__).resolve().parents[1] / "book"


@pytest.fixture(scope="module")
def df():
    return F.findings()


def test_at_least_15_claims_all_parts(df):
    assert len(df) >= 15
    assert df["id"].is_unique
    where = " ".join(df["where"])
    for part in ("Abstract", "simulation 1", "simulation 2", "simulation 3", "Section 5.2", "Table 2",
                 "Section 6"):
        assert part in where, part
    assert set(df["verdict"]) <= set(F.VERDICTS)
    assert F.summary(df).sum() == len(df)


def test_verdicts_follow_the_rule(df):
    """Recompute each verdict from the columns, independently of findings.verdict()."""
    tol = paperdata.quoted("s52.error_max")

    def ok(test, x, ref, t):
        return {"approx": abs(x / ref - 1) <= t + 1e-12, "at_most": x <= ref, "at_least": x >= ref,
                "equal": abs(x - ref) <= t + 1e-12}[test]

    for _, r in df.iterrows():
        if not np.isfinite(r["ours"]):
            want = "not testable"
        elif np.isfinite(r["implied"]) and not ok(r["implied_test"], r["paper"], r["implied"],
                                                   tol if r["implied_test"] == "approx" else r["tol"]):
            want = "contradicted by the paper itself"
        elif ok(r["test"], r["ours"], r["paper"], r["tol"]):
            want = "reproduced"
        else:
            want = "differs"
        assert r["verdict"] == want, (r["id"], r["verdict"], want)
        if r["test"] == "approx":
            assert r["tol"] == pytest.approx(tol)


def test_rule_cases():
    base = dict(paper=10.0, test="approx", tol=0.2, implied=float("nan"), implied_test="")
    assert F.verdict({**base, "ours": 11.9}) == "reproduced"
    assert F.verdict({**base, "ours": 12.1}) == "differs"
    assert F.verdict({**base, "ours": float("nan")}) == "not testable"
    assert F.verdict({**base, "ours": 10.0, "implied": 5.0, "implied_test": "approx"}) == \
        "contradicted by the paper itself"
    assert F.verdict({**base, "ours": 10.0, "test": "at_most", "tol": 0.0}) == "reproduced"
    assert F.verdict({**base, "ours": 10.1, "test": "at_most", "tol": 0.0}) == "differs"
    assert F.verdict({**base, "ours": 0.45, "paper": 0.5, "test": "equal", "tol": 0.05}) == "reproduced"
    assert F.verdict({**base, "ours": 0.4, "paper": 0.5, "test": "equal", "tol": 0.05}) == "differs"
    with pytest.raises(ValueError, match="test"):
        F.passes("roughly", 1, 1, 0.1)


def test_paper_values_are_read_from_data(df):
    """Every paper value is a number of data/paper (a text number, a Table 2 or an experiments cell)."""
    known = set(paperdata.text_numbers()["value"]) | set(paperdata.table2()["exp_pct"]) | \
        set(paperdata.experiments()["platform_peak_velocity_m_s"])
    for _, r in df.iterrows():
        assert any(math.isclose(r["paper"], v, rel_tol=1e-12) for v in known), (r["id"], r["paper"])
        for k in (x.strip() for x in r["keys"].split(",")):
            if not k.endswith(".csv"):
                paperdata.quoted_row(k)  # raises for an unknown key


def test_links_resolve(df):
    toc = (BOOK / "_toc.yml").read_text()
    for link in df["link"]:
        page, _, anchor = link.partition("#")
        stem = page.removesuffix(".html")
        assert (BOOK / f"{stem}.md").exists(), link
        assert f"file: {stem}\n" in toc, link
        assert anchor in F.section_anchors(BOOK / f"{stem}.md"), link


def test_section_anchors_like_docutils(tmp_path):
    md = tmp_path / "x.md"
    md.write_text("# Title\n\n```{code-cell}\n# not a heading\n```\n\n## Peak velocities and $T$ beside the "
                  "paper's\n\n## Twice\n\n## Twice\n")
    a = F.section_anchors(md)
    assert a == {"title", "peak-velocities-and-t-beside-the-paper-s"}


def test_findings_follow_the_parameter_set():
    """Nothing is hard-coded: another parameter set gives other 'ours' (and the same paper values)."""
    a = F.findings("flanking")
    b = F.findings("baseline")
    fixed = ~a["quantity"].str.contains("farthest")  # the worst-case rows pick their case from ours
    assert (a.loc[fixed, "paper"].to_numpy() == b.loc[fixed, "paper"].to_numpy()).all()
    fin = np.isfinite(a["ours"]) & np.isfinite(b["ours"])
    assert (np.abs(a.loc[fin, "ours"] - b.loc[fin, "ours"]) > 1e-9).sum() >= 10


def test_html_and_figure(df):
    html = F.to_html(df)
    assert html.count("<tr>") == len(df) + 1
    for link in df["link"]:
        assert f'href="{link}"' in html
    fig = F.plot_findings(df)
    assert len(fig.axes) == 1
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_answer_and_headlines_follow_the_verdicts():
    """The answer box's two sentences and the intro's headlines are made from the verdicts, for any counts."""
    rows = [("Abstract; Section 5.2", "T is around 20 % under 40 Hz vibration", "%", 0.817, "differs"),
            ("Abstract", "the spring is effective beyond 7 Hz", "Hz", 5.97, "reproduced"),
            ("Section 5.1", "a", "-", 1.0, "reproduced"),
            ("Section 5.1", "b", "-", 1.0, "contradicted by the paper itself"),
            ("Section 6", "c", "-", float("nan"), "not testable")]
    df = pd.DataFrame(rows, columns=["where", "claim", "unit", "ours", "verdict"])
    text = F.answer(df)
    assert text.count(". ") + text.endswith(".") == 2, text
    assert "Of the paper's 5 claims, 2 hold" in text and "1 does not" in text
    assert "contradict 1" in text and "1 cannot be tested" in text
    assert "(" not in text and "`" not in text
    heads = F.headlines(df)
    assert len(heads) == 2
    assert "0.817 %" in heads[0] and "does not hold" in heads[0]
    assert "5.97 Hz" in heads[1] and "the claim holds" in heads[1]
    only = F.answer(df[df.verdict == "reproduced"])
    assert only == "Of the paper's 2 claims, 2 hold with the study's model.", only


def test_family_findings_one_column_pair_per_member(monkeypatch):
    """The rows about the experiment, every member's value beside the others (findings stubbed per set)."""
    from pneustudy import params as P

    fam = P.load_family("experiment")
    seen = []

    def fake(set_name):
        seen.append(set_name)
        k = len(seen)
        return pd.DataFrame({"id": ["T40", "sim1", "lf"], "claim": ["c"] * 3, "quantity": ["q"] * 3, "unit": ["%"] * 3,
                             "paper": [20.0, 10.0, 7.0], "ours": [float(k), 10.0 * k, 100.0 * k],
                             "verdict": ["differs", "reproduced", "reproduced"],
                             "link": ["experiments.html#a", "sim1.html#b", "linear.html#c"],
                             "keys": ["abstract.t_40hz", "sim1.t_max", "exp.lowfreq_mass"]})

    monkeypatch.setattr(F, "findings", fake)
    df = F.family_findings("experiment")
    assert seen == [i.set_name for i in fam.info.values()]
    assert list(df["id"]) == ["T40", "lf"]            # sim1 is neither on an experiment page nor cites s52/exp
    for k, m in enumerate(fam.info, start=1):
        assert df[f"ours_{m}"].tolist() == [float(k), 100.0 * k]
        assert df[f"verdict_{m}"].tolist() == ["differs", "reproduced"]
    assert len(F.family_findings("experiment", rows="all")) == 3
    with pytest.raises(ValueError, match="rows"):
        F.family_findings("experiment", rows="some")
