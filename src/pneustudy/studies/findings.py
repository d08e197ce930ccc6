"""The paper's claims, one row each, beside ours, with a verdict computed by one stated rule.

:func:`findings` runs the studies of the book (:mod:`~pneustudy.studies.simulations`,
:mod:`~pneustudy.studies.experiments`, :mod:`~pneustudy.studies.table2`, :mod:`pneustudy.linear`)
on a parameter set (default: the book's, :data:`pneustudy.params.DEFAULT_SET`) and returns one row per claim of the
paper: the abstract, each simulation, each experiment, Table 2 and the conclusions. The
paper's value of every row is read from ``data/paper`` (:mod:`pneustudy.paperdata`); what a
claim means as a test (a value, a bound, a choice) and where the book shows it are code.

The rule (:data:`RULE`, :func:`verdict`)
    Each claim is a test of one quantity against the paper's value: ``approx`` (a value:
    ``|x / paper - 1| <= tol``, with ``tol`` the paper's own yardstick of agreement between
    simulation and experiment, *below 20 %*, ``s52.error_max``), ``at_most`` / ``at_least``
    (a bound: ``x <= paper`` / ``x >= paper``) or ``equal`` (a choice on a grid:
    ``|x - paper| <= half the grid step``). The verdict is, in this order:

    1. **not testable** if the study computes no value for the quantity (``ours`` is NaN);
    2. **contradicted by the paper itself** if the paper's value fails the test ``implied_test``
       against what the paper's own other numbers give for the same quantity (``implied``,
       with ``implied_from`` saying which);
    3. **reproduced** if ours passes the test;
    4. **differs** otherwise.

Links (``link``) name a chapter and a section anchor of the built book
(``sim1.html#the-paper-s-numbers-beside-ours``); :func:`section_anchors` lists the anchors a
chapter's headings produce, and a test checks that every link resolves.

Example
-------
>>> from pneustudy.studies import findings
>>> df = findings.findings()                     # doctest: +SKIP
>>> df[["claim", "paper", "ours", "verdict"]]    # doctest: +SKIP
"""

from __future__ import annotations

import math
import re
import unicodedata
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pandas as pd

from .. import linear, paperdata
from ..params import ParameterSet
from ._findings_show import (VERDICT_COLORS, VERDICTS, answer, headlines, plot_findings, short_where, summary,
                             to_html)

__all__ = ["VERDICTS", "TESTS", "RULE", "COLUMNS", "tolerance", "passes", "verdict", "findings",
           "section_anchors", "slug", "plot_findings", "summary", "to_html", "short_where", "VERDICT_COLORS",
           "answer", "headlines", "family_findings", "EXPERIMENT_PAGES"]


#: The tests a claim can be (see the module docstring).
TESTS = ("approx", "at_most", "at_least", "equal")

#: The rule, as the findings page states it.
RULE = ("A claim is *not testable* when the study computes no value for it; *contradicted by the paper "
        "itself* when the paper's own other numbers fail the claim's test; *reproduced* when ours passes "
        "it; *differs* otherwise. The tests: a value (`approx`) passes within the paper's own yardstick, "
        "|ours / paper - 1| <= {tol:.0f} % (its bound on simulation-experiment errors); a bound (`at_most`, "
        "`at_least`) passes when ours is on the claimed side; a choice on a grid (`equal`) passes within "
        "half a grid step.")

#: Columns of :func:`findings`.
COLUMNS = ["id", "where", "claim", "quantity", "unit", "paper", "ours", "test", "tol", "implied",
           "implied_test", "implied_from", "verdict", "link", "keys", "note"]


def _default_set() -> str:
    from .. import params as _params  # read at each call: a rerun may point it elsewhere

    return _params.DEFAULT_SET


def tolerance() -> float:
    """Relative tolerance of an ``approx`` test: the paper's *error rates below 20 %* (``s52.error_max``)."""
    return paperdata.quoted("s52.error_max")


def passes(test: str, value: float, reference: float, tol: float) -> bool:
    """Whether ``value`` passes ``test`` against ``reference``.

    Parameters
    ----------
    test : {'approx', 'at_most', 'at_least', 'equal'}
        ``approx``: ``|value / reference - 1| <= tol``; ``at_most``: ``value <= reference``;
        ``at_least``: ``value >= reference``; ``equal``: ``|value - reference| <= tol``
        (``tol`` in the quantity's unit, half a grid step).
    value, reference : float
    tol : float

    Returns
    -------
    bool
    """
    if test not in TESTS:
        raise ValueError(f"test: {test!r} is not allowed; allowed: {', '.join(TESTS)}")
    value, reference = float(value), float(reference)
    if test == "approx":
        return abs(value / reference - 1.0) <= tol + 1e-12
    if test == "at_most":
        return value <= reference
    if test == "at_least":
        return value >= reference
    return abs(value - reference) <= tol + 1e-12


def verdict(row: Any) -> str:
    """The verdict of one claim row by :data:`RULE` (needs ``paper, ours, test, tol, implied, implied_test``).

    Parameters
    ----------
    row : mapping or pandas.Series
        A row of :func:`findings`.

    Returns
    -------
    str
        One of ``VERDICTS``.
    """
    ours = row["ours"]
    if ours is None or (isinstance(ours, float) and math.isnan(ours)):
        return VERDICTS[3]
    imp = row.get("implied", float("nan")) if hasattr(row, "get") else row["implied"]
    if imp is not None and not (isinstance(imp, float) and math.isnan(imp)):
        # the claim (the paper's value) tested against what the paper's other numbers imply
        itol = tolerance() if row["implied_test"] == "approx" else row["tol"]
        if not passes(row["implied_test"], row["paper"], imp, itol):
            return VERDICTS[2]
    if passes(row["test"], ours, row["paper"], row["tol"]):
        return VERDICTS[0]
    return VERDICTS[1]


# --------------------------------------------------------------------------------------------
# links

def slug(title: str) -> str:
    """The HTML id docutils gives a section titled ``title`` (``nodes.make_id``).

    Parameters
    ----------
    title : str
        The heading's text (math reduced to its TeX source).
    """
    from docutils.nodes import make_id

    return make_id(title)


_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*$")


def section_anchors(chapter: str | Path) -> set[str]:
    """Anchors of the headings of a MyST chapter (``book/NAME.md``), as the built HTML has them.

    Code cells are skipped; inline math and markup are reduced to their text the way docutils
    makes ids (``$T$`` -> ``t``). Only headings without duplicates are returned (a repeated
    title gets a numbered id).

    Parameters
    ----------
    chapter : path
        The chapter's ``.md`` file.
    """
    text = Path(chapter).read_text(encoding="utf-8")
    seen: dict[str, int] = {}
    fence = None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("```") or s.startswith(":::"):
            mark = s[:3]
            fence = None if fence == mark else (fence or mark)
            continue
        if fence:
            continue
        m = _HEADING.match(line)
        if m:
            t = re.sub(r"\$([^$]*)\$", r"\1", m.group(2))
            t = re.sub(r"[`*_]", "", t)
            t = re.sub(r"\{[a-z:]+\}", "", t)
            sl = slug(unicodedata.normalize("NFKC", t))
            seen[sl] = seen.get(sl, 0) + 1
    return {k for k, n in seen.items() if n == 1}


# --------------------------------------------------------------------------------------------
# the claims

@dataclass
class _Claim:
    id: str
    where: str
    claim: str
    quantity: str
    unit: str
    paper: float
    ours: float
    test: str
    tol: float
    link: str
    keys: str
    implied: float = float("nan")
    implied_test: str = ""
    implied_from: str = ""
    note: str = ""


def _tn(key: str) -> pd.Series:
    return paperdata.quoted_row(key)


def _val(key: str) -> float:
    """A quoted number in the paper's own unit."""
    return float(_tn(key)["value"])


def _printed(key: str) -> str:
    return str(_tn(key)["printed"])


def _sources(*keys: str) -> str:
    """The paper's places of a claim, from the ``source`` column of its keys."""
    out: list[str] = []
    for k in keys:
        s = str(_tn(k)["source"])
        if s not in out:
            out.append(s)
    return "; ".join(out)


def findings(params: str | ParameterSet | None = None, *, progress: Callable[[str], None] | None = None
             ) -> pd.DataFrame:
    """Every claim of the paper beside ours, with its verdict by :data:`RULE` and a link to the section.

    Runs simulations 1-3 and the experiments (the book's chapters run the same calls, so the
    numbers are the chapters' numbers), Table 2 with the nonlinear simulator, and the linear
    model at the experiments' 10 kg / 1.2 bar. About 15 s.

    Parameters
    ----------
    params : str or ParameterSet, optional
        Parameter set; default :data:`pneustudy.params.DEFAULT_SET`, the book's set.
    progress : callable, optional
        Called with the name of each study before it runs.

    Returns
    -------
    pandas.DataFrame
        :data:`COLUMNS`, one row per claim (at least 15). ``paper`` is the paper's value of
        ``quantity`` (read from ``data/paper``, keys in ``keys``), ``ours`` ours (NaN when the
        study has no model of it), ``test``/``tol`` the test, ``implied`` what the paper's
        other numbers give for the same quantity (NaN if nothing), ``verdict`` from
        :func:`verdict`, ``link`` the chapter section (``page.html#anchor``).
    """
    from . import experiments as exps
    from . import simulations as sims

    say = progress or (lambda name: None)
    pset = sims.load_params(params)
    tol = tolerance()
    nan = float("nan")
    rows: list[_Claim] = []

    say("experiments")
    ex = exps.experiments(pset)
    pk = ex["peaks"]
    m0 = pk["model"].iloc[0]
    pk = pk[pk["model"] == m0]
    say("table 2")
    t2 = exps.table2(params if isinstance(params, str) else (_default_set() if params is None else pset),
                     model="nonlinear" if m0 == "nonlinear" else "linear")
    T2 = paperdata.table2()
    q10 = pset.operating_point(mass_kg=_val("exp.lowfreq_mass"), pressure_bar=_val("exp.lowfreq_pressure"))
    cross10 = linear.crossing_frequency_hz(q10)

    # ---- abstract, Section 5.2 (2)-(3), Section 6 (3): the headline numbers
    for f_key, fhz in (("t_40hz", 40.0), ("t_100hz", 100.0)):
        ours = float(pk.loc[pk["freq_hz"] == fhz, "T_pct"].mean())
        exp_mean = float(T2.loc[T2["freq_hz"] == fhz, "exp_pct"].mean())
        keys = (f"abstract.{f_key}", f"s52.{f_key}", f"concl.{f_key}")
        rows.append(_Claim(
            f"T{fhz:g}", _sources(*keys), f"T is around {_val(keys[0]):g} % under {fhz:g} Hz vibration",
            f"mean T of the four {fhz:g} Hz experiment cases ({m0})", "%", _val(keys[0]), ours, "approx", tol,
            "experiments.html#peak-velocities-and-t-beside-the-paper-s", ", ".join(keys),
            exp_mean, "approx", f"mean of Table 2's experimental {fhz:g} Hz rows",
            "the sentence's approximate value ('around') tested as a value"))
    keys = ("abstract.effective_beyond", "s52.effective_beyond", "concl.effective_beyond")
    rows.append(_Claim(
        "effective7", _sources(*keys), f"the spring is effective (T < 100 %) beyond {_val(keys[0]):g} Hz",
        f"frequency where T falls below 100 % at {_val('exp.lowfreq_mass'):g} kg, "
        f"{_val('exp.lowfreq_pressure'):g} bar (linear model, exact)", "Hz", _val(keys[0]), cross10, "approx", tol,
        "linear.html#a-hypothesis-of-the-study-a-payload-on-a-compliant-mount", ", ".join(keys),
        note="printed '7 H'; the experiments' low-frequency case"))
    keys = ("s52.error_max", "concl.error_max")
    paper_err = float((100 * (T2["sim_pct"] - T2["exp_pct"]).abs() / T2["exp_pct"]).max())
    rows.append(_Claim(
        "err20", _sources(*keys), f"all error rates between simulation and experiment are below {_val(keys[0]):g} %",
        f"largest |ours - experiment| / experiment over Table 2's 11 rows ({m0})", "%", _val(keys[0]),
        float(t2["err_vs_exp_pct"].abs().max()), "at_most", 0.0,
        "table2_appendix.html#the-set-in-the-nonlinear-simulator", ", ".join(keys),
        paper_err, "at_least", "the paper's own largest |sim - exp| / exp in Table 2",
        "the error definition is not given; |sim - exp| / exp assumed"))

    # ---- simulation 1
    say("simulation 1")
    s1 = sims.sim1(pset)
    m1 = s1["summary"]["model"].iloc[0]
    c = s1.claim("sim1.source_peak_velocity", m1)
    implied_v = 2 * np.pi * _val("sim1.frequency") * paperdata.quoted("sim1.amplitude")
    rows.append(_Claim(
        "sim1.v_source", _sources("sim1.source_peak_velocity"),
        f"the source velocity peaks at {_val('sim1.source_peak_velocity'):g} m/s",
        "peak source velocity of the 20 Hz, 5 mm excitation", "m/s", _val("sim1.source_peak_velocity"),
        float(c["ours"]), "approx", tol, "sim1.html#the-paper-s-numbers-beside-ours", "sim1.source_peak_velocity",
        implied_v, "approx", "2 pi f A of the paper's own 20 Hz and 5 mm (sim1.frequency, sim1.amplitude)"))
    c = s1.claim("sim1.t_max", m1)
    rows.append(_Claim(
        "sim1.t_max", _sources("sim1.t_max"), f"the transmission rate is below {_val('sim1.t_max'):g} %",
        f"largest T over the eps2 sweep at 20 Hz ({m1})", "%", _val("sim1.t_max"), float(c["ours"]), "at_most", 0.0,
        "sim1.html#the-paper-s-numbers-beside-ours", "sim1.t_max"))
    step = float(np.min(np.diff(sorted(s1.settings["eps2"]))))
    for k, what, extra in (("sim1.eps2_best_velocity", "lowest peak platform velocity",
                            ("sim.concl_eps2", "concl.eps2")),
                           ("sim1.eps2_best_t", "lowest T", ())):
        c = s1.claim(k, m1)
        rows.append(_Claim(
            k.replace("sim1.", "sim1."), _sources(k, *extra), f"eps2 = {_val(k):g} gives the {what}",
            f"eps2 with the {what} over 0.1-0.9 ({m1})", "-", _val(k), float(c["ours"]), "equal", step / 2,
            "sim1.html#the-paper-s-numbers-beside-ours", ", ".join((k,) + extra),
            note="the paper's eps2 grid is not given; ours is 0.1-0.9 in steps of 0.1"))

    # ---- simulation 2
    say("simulation 2")
    s2 = sims.sim2(pset)
    m2 = s2["scan"]["model"].iloc[0]
    c = s2.claim("sim2.no_effect_freq", m2)
    rows.append(_Claim(
        "sim2.no_effect", _sources("sim2.no_effect_freq"),
        f"at {_val('sim2.no_effect_freq'):g} Hz the spring no longer has any effect",
        f"T at {_val('sim2.no_effect_freq'):g} Hz, 30 kg, 1.6 bar ({m2}); no effect means T >= "
        f"{_val('sim2.t_effective'):g} %", "%", _val("sim2.t_effective"), float(c["ours"]), "at_least", 0.0,
        "sim2.html#the-paper-s-numbers-beside-ours", "sim2.no_effect_freq, sim2.t_effective"))
    c = s2.claim("sim2.effective_above", m2)
    rows.append(_Claim(
        "sim2.effective6", _sources("sim2.effective_above", "sim.concl_effective_above"),
        f"the spring is effective (T < 100 %) only above {_val('sim2.effective_above'):g} Hz",
        f"frequency where T falls below 100 %, 30 kg, 1.6 bar ({m2})", "Hz", _val("sim2.effective_above"),
        float(c["ours"]), "approx", tol, "sim2.html#the-paper-s-numbers-beside-ours",
        "sim2.effective_above, sim.concl_effective_above"))
    c = s2.claim("sim2.stable_velocity", m2)
    t2p = T2[(T2["mass_kg"] == _val("exp.lowfreq_mass")) & (T2["pressure_bar"] == _val("exp.lowfreq_pressure"))]
    hi = t2p[t2p["freq_hz"] > _val("sim2.stable_above")]
    amp = paperdata.quoted("sim2.amplitude")
    implied = float(np.mean(2 * np.pi * hi["freq_hz"] * amp * hi["sim_pct"] / 100))
    rows.append(_Claim(
        "sim2.v_stable", _sources("sim2.stable_velocity"),
        f"beyond {_val('sim2.stable_above'):g} Hz the platform velocity is stable at around "
        f"{_val('sim2.stable_velocity'):g} m/s", f"mean peak platform velocity beyond 20 Hz ({m2})", "m/s",
        _val("sim2.stable_velocity"), float(c["ours"]), "approx", tol, "sim2.html#the-paper-s-numbers-beside-ours",
        "sim2.stable_velocity", implied, "approx",
        "Table 2's simulated T at " + " and ".join(f"{f:g}" for f in hi["freq_hz"]) +
        " Hz times the 5 mm source velocity 2 pi f A"))
    c = s2.claim("sim2.t_20hz", m2)
    rows.append(_Claim(
        "sim2.t20", _sources("sim2.t_20hz"), f"the transmission rate drops to {_val('sim2.t_20hz'):g} % at 20 Hz",
        f"T at 20 Hz, 30 kg, 1.6 bar ({m2})", "%", _val("sim2.t_20hz"), float(c["ours"]), "approx", tol,
        "sim2.html#the-paper-s-numbers-beside-ours", "sim2.t_20hz"))

    # ---- simulation 3
    say("simulation 3")
    s3 = sims.sim3(pset)
    m3 = s3.settings["model"]
    c = s3.claim("sim3.v_low_20hz", m3)
    rows.append(_Claim(
        "sim3.v_low", _sources("sim3.v_low_20hz"),
        f"at 20 Hz the platform velocity drops to {_val('sim3.v_low_20hz'):g} m/s (20 kg, 1.4 bar)",
        f"peak platform velocity at 20 Hz, 20 kg, 1.4 bar ({m3})", "m/s", _val("sim3.v_low_20hz"), float(c["ours"]),
        "approx", tol, "sim3.html#the-paper-s-numbers-beside-ours", "sim3.v_low_20hz"))
    c = s3.claim("sim3.v_high_20hz", m3)
    v_src = 2 * np.pi * _val("sim3.quote_freq") * paperdata.quoted("sim1.amplitude")
    rows.append(_Claim(
        "sim3.v_high", _sources("sim3.v_high_20hz"),
        f"at 20 Hz the platform velocity rises to {_val('sim3.v_high_20hz'):g} m/s (10 kg, 2 bar)",
        f"peak platform velocity at 20 Hz, 10 kg, 2 bar ({m3})", "m/s", _val("sim3.v_high_20hz"), float(c["ours"]),
        "approx", tol, "sim3.html#the-paper-s-numbers-beside-ours", "sim3.v_high_20hz",
        v_src, "at_most", "source velocity 2 pi f A at 20 Hz, 5 mm: an isolator (T < 100 % above 6 Hz, "
        "the paper) moves slower"))
    c = s3.claim("sim3.t_100hz", m3)
    rows.append(_Claim(
        "sim3.t100", _sources("sim3.t_100hz"), f"at 100 Hz the transmission rate drops to about "
        f"{_val('sim3.t_100hz'):g} %", f"median T at 100 Hz over the 25 payload/pressure cases ({m3})", "%",
        _val("sim3.t_100hz"), float(c["ours"]), "approx", tol, "sim3.html#the-paper-s-numbers-beside-ours",
        "sim3.t_100hz"))

    # ---- experiments: Fig 14-15 peaks, the 3 Hz loss of effect
    for fhz, fig in ((40.0, "Fig 14"), (100.0, "Fig 15")):
        d = pk[pk["freq_hz"] == fhz]
        rel = (d["v0_peak_m_s"] / d["paper_platform_peak_m_s"] - 1).abs()
        w = d.loc[rel.idxmax()]
        rows.append(_Claim(
            f"exp.v{fhz:g}", f"Section 5.2 ({fig} paragraph)",
            f"{fig}: measured peak platform velocities at {fhz:g} Hz, four cases",
            f"peak platform velocity, the case farthest from the paper ({w['case']}; {m0})", "m/s",
            float(w["paper_platform_peak_m_s"]), float(w["v0_peak_m_s"]), "approx", tol,
            "experiments.html#peak-velocities-and-t-beside-the-paper-s", "experiments.csv",
            note="source driven at the measured peak velocity"))
    t3 = t2[t2["freq_hz"] == _val("s52.loses_effect")]
    rows.append(_Claim(
        "exp.loses3", _sources("s52.loses_effect"),
        f"for low-frequency vibrations such as {_val('s52.loses_effect'):g} Hz the spring loses effectiveness",
        f"T at {_val('s52.loses_effect'):g} Hz, 10 kg, 1.2 bar ({m0}); losing effect means T >= "
        f"{_val('sim2.t_effective'):g} %", "%", _val("sim2.t_effective"), float(t3["model_pct"].iloc[0]),
        "at_least", 0.0, "table2_appendix.html#the-set-in-the-nonlinear-simulator",
        "s52.loses_effect, sim2.t_effective"))

    # ---- Table 2, by frequency group, against the experimental column
    for fhz in sorted(T2["freq_hz"].unique()):
        g = t2[t2["freq_hz"] == fhz]
        rel = (g["err_vs_exp_pct"]).abs()
        w = g.loc[rel.idxmax()]
        n = len(g)
        rows.append(_Claim(
            f"table2.{fhz:g}", "Table 2 (Section 5.2)",
            f"Table 2, {fhz:g} Hz: measured T " + ", ".join(f"{v:g}" for v in g["paper_exp_pct"]) + " %",
            ("T of the row farthest from the experiment" if n > 1 else "T") +
            f" ({w['mass_kg']:g} kg, {w['pressure_bar']:g} bar; {m0})", "%", float(w["paper_exp_pct"]),
            float(w["model_pct"]), "approx", tol, "table2_appendix.html#the-set-in-the-nonlinear-simulator",
            "table2.csv", note=f"{n} row(s)"))

    # ---- conclusions that the study cannot test
    rows.append(_Claim(
        "concl.suitable40", _sources("s52.suitable_above", "concl.suitable_above"),
        f"the suitable vibration frequency is beyond {_val('concl.suitable_above'):g} Hz",
        "a judgement of suitability; the paper gives no criterion", "Hz", _val("concl.suitable_above"), nan,
        "approx", tol, "experiments.html#peak-velocities-and-t-beside-the-paper-s",
        "s52.suitable_above, concl.suitable_above"))
    rows.append(_Claim(
        "concl.rlas", _sources("concl.rlas_effective_beyond"),
        f"a rolling lobe air spring isolates beyond {_val('concl.rlas_effective_beyond'):g} Hz",
        "the study has no model of a rolling lobe air spring", "Hz", _val("concl.rlas_effective_beyond"), nan,
        "approx", tol, "errata.html#summary", "concl.rlas_effective_beyond", note="no source is given for it"))
    rows.append(_Claim(
        "concl.better_band", _sources("concl.better_band_low"),
        f"the spring beats a rolling lobe air spring at {_val('concl.better_band_low'):g}-"
        f"{_val('concl.better_band_high'):g} Hz", "the study has no model of a rolling lobe air spring", "Hz",
        _val("concl.better_band_low"), nan, "approx", tol, "errata.html#summary",
        "concl.better_band_low, concl.better_band_high"))

    df = pd.DataFrame([r.__dict__ for r in rows])
    df["verdict"] = [verdict(r) for _, r in df.iterrows()]
    return df[COLUMNS].reset_index(drop=True)


#: Pages whose claims are about the experiment (Section 5.2, Table 2): the rows
#: :func:`family_findings` gives for every member of a family.
EXPERIMENT_PAGES = ("experiments.html", "table2.html", "table2_appendix.html")


def family_findings(family: str = "experiment", *, rows: str = "experiment",
                    progress: Callable[[str], None] | None = None) -> pd.DataFrame:
    """The findings rows about the experiment, with every member's value and verdict beside each other.

    Parameters
    ----------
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
        df = findings(info.set_name)
        if rows == "experiment":
            about = (df["link"].str.split("#").str[0].isin(EXPERIMENT_PAGES)
                     | df["keys"].str.contains(r"(?:^|[ ,])(?:s52|exp)\.", regex=True))
            df = df[about]
        part = df[["id", "ours", "verdict"]].rename(columns={"ours": f"ours_{member}", "verdict": f"verdict_{member}"})
        out = (df[["id", "claim", "quantity", "unit", "paper", "link"]].merge(part, on="id") if out is None
               else out.merge(part, on="id", how="outer"))
    return out.reset_index(drop=True)
