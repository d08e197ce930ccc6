"""Three chapters rerun with a second parameter set: every computed claim stays true (slow: minutes).

`pneustudy chapter run NAME --set baseline` executes a chapter with the paper's baseline set
instead of the book's own (the default set, `paper`). The chapters' sentences that state a result (a trend, a
best value, more / less than the paper) are made by code, so on the rerun they must agree with
the rerun's own numbers: this test reads the answer and the computed paragraphs from the
executed notebook and checks each claim against the numbers the same notebook shows. It runs
in `make test` (every test); it is marked slow (tests/conftest.py), so `make unit` leaves it out.
"""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SECOND = "baseline"
pytestmark = pytest.mark.timeout(900)  # slow: listed in tests/conftest.py

_spec = importlib.util.spec_from_file_location("check_book", ROOT / "tools" / "check_book.py")
cb = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("check_book", cb)
_spec.loader.exec_module(cb)


def _glued(nb: dict) -> dict[str, str]:
    out = {}
    for c in nb["cells"]:
        for o in c.get("outputs", []):
            name = o.get("metadata", {}).get("scrapbook", {}).get("name")
            md = o.get("data", {}).get("application/papermill.record/text/markdown")
            if name and md:
                out[name] = "".join(md) if isinstance(md, list) else md
    return out


def _shown(nb: dict) -> list[str]:
    """Markdown the cells display (display(Markdown(...)))."""
    out = []
    for c in nb["cells"]:
        for o in c.get("outputs", []):
            md = o.get("data", {}).get("text/markdown")
            if md and not o.get("metadata", {}).get("scrapbook"):
                out.append("".join(md) if isinstance(md, list) else md)
    return out


@pytest.fixture(scope="module")
def reruns(tmp_path_factory):
    pytest.importorskip("nbclient")
    from pneustudy import chapter

    out = {}
    for name in ("sim1", "sim2", "sim3"):
        dest = tmp_path_factory.mktemp(name)
        res = chapter.run(name, SECOND, dest, timeout=600)
        out[name] = (dest, json.loads(Path(res["notebook"]).read_text(encoding="utf-8")))
    return out


def test_reruns_name_their_set_and_pass_the_static_checks(reruns):
    for name, (dest, nb) in reruns.items():
        answer = _glued(nb)["answer"]
        assert f"`{SECOND}`" in answer, (name, answer)
        assert "`paper`" not in answer, (name, answer)
        html = cb.resolve_html_dir(dest)
        probs, _ = cb.static_check(html / f"{name}.html", html_dir=html)
        assert probs == [], (name, probs)


def test_sim1_trend_and_best_value_follow_the_rerun(reruns):
    from pneustudy.studies import simulations as sims

    _, nb = reruns["sim1"]
    g = _glued(nb)
    s1 = sims.sim1(SECOND, models=["linear"])  # the linear sweep: seconds; its trend is the simulator's
    t = s1["summary"].sort_values("eps2").set_index("eps2")["T_pct"]
    trend = "falls monotonically" if t.is_monotonic_decreasing else "rises monotonically" \
        if t.is_monotonic_increasing else "varies"
    assert f"$T$ {trend}" in g["answer"], (trend, g["answer"])
    best = re.search(r"lowest at ([0-9.]+)", g["answer"])
    assert best and abs(float(best.group(1)) - float(t.idxmin())) < 1e-9, (t.idxmin(), g["answer"])
    assert f"transmissibility {trend}" in g["best_md"], g["best_md"]
    # the contrast set is the other one, and its sentence names it
    assert any("Set `paper`" in m for m in _shown(nb)), "the contrast paragraph names the other set"


def test_sim2_comparisons_follow_the_rerun(reruns):
    _, nb = reruns["sim2"]
    para = next(m for m in _shown(nb) if "transmits" in m and "against" in m)
    m = re.search(r"transmits (more|less) at 20 Hz \(([0-9.]+) % against ([0-9.]+) %\)", para)
    assert m, para
    word, ours, paper = m.group(1), float(m.group(2)), float(m.group(3))
    assert (word == "more") == (ours > paper), para
    m = re.search(r"crosses 100 % (lower|higher) than the paper's \(([0-9.]+) Hz against ([0-9.]+) Hz\)", para)
    assert m and (m.group(1) == "lower") == (float(m.group(2)) < float(m.group(3))), para
    m = re.search(r"This model's \$T\$ (rises|falls) between 20 and 40 Hz \(([0-9.]+) % to ([0-9.]+) %", para)
    assert m and (m.group(1) == "rises") == (float(m.group(3)) > float(m.group(2))), para


def test_sim3_pressure_claim_follows_the_rerun(reruns):
    _, nb = reruns["sim3"]
    ans = _glued(nb)["answer"]
    m = re.search(r"The pressure (hardly matters|matters) \(at most ([0-9.]+) %", ans)
    assert m, ans
    assert (m.group(1) == "hardly matters") == (float(m.group(2)) < 10), ans
    why = _glued(nb)["why_md"]
    m = re.search(r"and ([0-9.]+) % of the spring's dynamic stiffness", why)
    assert m and ("smaller part" in why) == (float(m.group(1)) < 50), why
