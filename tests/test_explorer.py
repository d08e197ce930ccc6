"""The offline explorer: its precomputed curves are pneustudy.linear's, and the page draws offline."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from pneustudy import linear, params
from pneustudy.studies import explorer as E

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import check_explorer as CE  # noqa: E402

FREQ = np.geomspace(2, 150, 9)


@pytest.fixture(scope="module")
def pset():
    return params.load("flanking")


@pytest.fixture(scope="module")
def data(pset):
    return E.explorer_data(pset, freq_hz=FREQ)


def test_encode_roundtrip():
    T = np.geomspace(1e-3, 50, 1000)
    back = E.decode(E.encode(T), T.shape)
    assert np.max(np.abs(back / T - 1)) < 2.5e-4   # 1e-4 decades


def test_sliders_cover_the_issue(pset):
    keys = [a["key"] for a in E.slider_axes(pset)]
    assert keys[:5] == ["rig.payload", "gas.pressure_abs", "rubber.alpha", "rubber.b", "geometry.eps2"]
    assert ("rig.mount_stiffness" in keys) == (pset.rig.mount_stiffness > 0)
    assert "rig.mount_stiffness" not in [a["key"] for a in E.slider_axes(params.load("baseline"))]
    for a in E.slider_axes(pset):   # the set itself is a grid point: the page opens on it
        v = a["values"][a["start"]]
        assert v == pytest.approx(pset.get(a["key"])) or a["key"] in ("rig.payload", "gas.pressure_abs")


def test_curves_are_linear_transmissibility(pset, data):
    """Every consumer of the physics is compared with the one implementation."""
    T = E.decode(data["T"], tuple(data["shape"]))
    sl = data["sliders"]
    rng = np.random.default_rng(0)
    for _ in range(12):
        idx = tuple(int(rng.integers(len(a["values"]))) for a in sl)
        p = pset.with_values({a["key"]: a["values"][i] for a, i in zip(sl, idx)})
        np.testing.assert_allclose(T[idx], linear.transmissibility(p, FREQ), rtol=3e-4)
    json.dumps(data)  # the page embeds it


def test_band_hook(pset):
    d = E.explorer_data(pset, freq_hz=FREQ[:3], band=lambda p, f: (0.9 * linear.transmissibility(p, f),
                                                                   1.1 * linear.transmissibility(p, f)))
    shape = tuple(d["shape"])
    assert d["band"]["index"] == list(range(int(np.prod(shape[:-1]))))
    np.testing.assert_allclose(E.decode(d["band"]["low"], shape), 0.9 * E.decode(d["T"], shape), rtol=5e-4)
    assert "band" not in E.explorer_data(pset, freq_hz=FREQ[:3])
    fig = E.figure(d)
    assert fig.data[1].showlegend is True


def test_html_is_local(data):
    html = E.explorer_html(data)
    assert 'src="_static/plotly.min.js"' in html
    import re
    assert re.findall(r'<script[^>]*src="([^"]+)"', html) == ["_static/plotly.min.js"]


# --- the browser check (tools/check_explorer.py) on good and mutated pages

def _site(tmp_path, data, plotly=True, src=E.PLOTLY_JS, body=None):
    html_dir = tmp_path / "html"
    (html_dir / "_static").mkdir(parents=True)
    if plotly:
        import plotly as pl
        shutil.copyfile(Path(pl.__file__).parent / "package_data" / "plotly.min.js", html_dir / "_static" / "plotly.min.js")
    page = html_dir / "explorer.html"
    page.write_text("<html><head><meta charset='utf-8'></head><body>"
                    + (E.explorer_html(data, plotly_src=src) if body is None else body) + "</body></html>")
    (html_dir / "index.html").write_text("<html></html>")
    return html_dir, page


def test_static_check(tmp_path, data):
    html_dir, page = _site(tmp_path, data)
    errors, mb = CE.static_check(page)
    assert errors == [] and 4 < mb < 8
    assert any("not a local file" in e for e in CE.static_check(_site(tmp_path / "a", data, src="https://cdn.plot.ly/plotly.min.js")[1])[0])
    assert any("missing" in e for e in CE.static_check(_site(tmp_path / "b", data, plotly=False)[1])[0])
    assert any("weigh" in e for e in CE.static_check(page, max_mb=1.0)[0])


def test_dom_check_failure_modes():
    good = ('<div id="x" class="pneu-explorer" data-drawn="1" data-selftest="ok"><svg class="main-svg">'
            '<path class="js-line" d="M0,1L2,3L4,5"></path></svg></div>')
    assert CE.dom_check(good) == []
    assert any("did not draw" in e for e in CE.dom_check(good.replace(' data-drawn="1"', "")))
    assert any("slider" in e for e in CE.dom_check(good.replace('"ok"', '"failed"')))
    assert any("curve" in e for e in CE.dom_check(good.replace('d="M0,1L2,3L4,5"', 'd=""')))
    assert CE.dom_check("<html></html>") == ["no explorer in the rendered page"]


def test_findings_links(tmp_path):
    html_dir = tmp_path
    (html_dir / "sim1.html").write_text('<section id="the-paper-s-numbers-beside-ours"></section>')
    table = '<table class="findings"><tr><td><a href="sim1.html#the-paper-s-numbers-beside-ours">sim1</a></td></tr>{}</table>'
    (html_dir / "findings.html").write_text(table.format(""))
    assert CE.check_findings_links(html_dir) == []
    (html_dir / "findings.html").write_text(table.format('<tr><td><a href="sim1.html#gone">x</a></td></tr>'
                                                        '<tr><td><a href="sim9.html#a">y</a></td></tr>'))
    errs = CE.check_findings_links(html_dir)
    assert len(errs) == 2 and "gone" in errs[0] and "sim9" in errs[1]


@pytest.mark.skipif(CE.find_chromium() is None, reason="no Chromium")
def test_draws_offline_in_chromium(tmp_path, data):
    html_dir, page = _site(tmp_path, data)
    assert CE.dom_check(CE.render(CE.find_chromium(), page)) == []
    html_dir, page = _site(tmp_path / "noplotly", data, plotly=False)
    errs = CE.dom_check(CE.render(CE.find_chromium(), page))
    assert any("did not draw" in e for e in errs)


def test_encode_keeps_nan_as_no_value():
    T = np.array([0.5, np.nan, 1e-9, 1e9])
    back = E.decode(E.encode(T), (4,))
    assert np.isnan(back[1]) and not np.isnan(back[[0, 2, 3]]).any()
    np.testing.assert_allclose(back[0], 0.5, rtol=3e-4)
    assert back[2] > 0 and back[3] <= 10 ** E.LOG_MAX * 1.0001           # clipped, never "no value"


def test_calibration_band_only_where_the_fitted_parameters_are_calibrated(pset):
    from pneustudy import uncertainty

    f = FREQ[:4]
    band = E.calibration_band(pset)
    p = pset.operating_point(mass_kg=30, pressure_bar=1.6)
    lo, hi = band(p, f)
    elo, _, ehi = uncertainty.band(p, f, 0.95, cal=uncertainty.calibration(pset))
    np.testing.assert_allclose(lo, elo)
    np.testing.assert_allclose(hi, ehi)
    T = linear.transmissibility(p, f)
    assert np.all(lo < T) and np.all(T < hi)
    assert band(p.with_values({"rubber.alpha": pset.rubber.alpha + 0.15}), f) is None
    with pytest.raises(ValueError, match="level"):
        E.calibration_band(pset, 1.5)
    # in the page data: a band exactly at the grid points whose fitted sliders sit at the start
    sl = E.slider_axes(pset)
    d = E.explorer_data(pset, freq_hz=f[:2], band=band)
    fitted = set(uncertainty.calibration(pset).rig_keys)
    starts = [a["start"] for a in sl]
    want = [n for n, idx in enumerate(np.ndindex(*d["shape"][:-1]))
            if all(i == s0 for a, i, s0 in zip(sl, idx, starts) if a["key"] in fitted)]
    assert d["band"]["index"] == want and d["band_label"] == "uncertainty band"


@pytest.fixture(scope="module")
def members(data):
    """Two members with different sliders: the set itself and two_mass_phys (it has a mount slider)."""
    return {"a": data, "mount": E.explorer_data(params.load("two_mass_phys"), freq_hz=FREQ)}


def test_family_html_one_pane_per_member_plotly_once(members):
    import re
    html = E.family_explorer_html(members, start="mount")
    assert re.findall(r'<script[^>]*src="([^"]+)"', html) == ["_static/plotly.min.js"]
    assert re.findall(r'class="pneu-family-pane" data-member="([^"]+)"', html) == ["a", "mount"]
    assert html.count('class="pneu-explorer"') == 2 and 'data-member="mount"' in html.split(">")[0]
    assert re.findall(r'<option value="([^"]+)"( selected)?', html) == [("a", ""), ("mount", " selected")]
    # each pane keeps its own sliders: the mount member has one more
    panes = html.split('class="pneu-family-pane"')[1:]
    assert [p.count('type="range"') for p in panes] == [len(members["a"]["sliders"]), len(members["mount"]["sliders"])]
    assert len(members["mount"]["sliders"]) == len(members["a"]["sliders"]) + 1
    with pytest.raises(ValueError, match="start"):
        E.family_explorer_html(members, start="nonesuch")
    with pytest.raises(ValueError, match="members"):
        E.family_explorer_html({})


def test_dom_check_family_switch():
    one = ('<div id="x-{i}" class="pneu-explorer" data-drawn="1" data-selftest="ok"><svg class="main-svg">'
           '<path class="js-line" d="M0,1L2,3L4,5"></path></svg></div>')
    good = '<div id="x" class="pneu-family" data-member="a" data-switch="ok">' + one.format(i=0) + one.format(i=1) + "</div>"
    assert CE.dom_check(good) == []
    assert any("member selector" in e for e in CE.dom_check(good.replace('data-switch="ok"', 'data-switch="failed"')))
    bad = good.replace('id="x-1" class="pneu-explorer" data-drawn="1"', 'id="x-1" class="pneu-explorer"')
    assert any("did not draw the explorer (x-1)" in e for e in CE.dom_check(bad))


@pytest.mark.skipif(CE.find_chromium() is None, reason="no Chromium")
def test_family_switch_in_chromium(tmp_path, members):
    html_dir, page = _site(tmp_path, None, body=E.family_explorer_html(members))
    dom = CE.render(CE.find_chromium(), page)
    assert CE.dom_check(dom) == []
    assert 'data-switch="ok"' in dom
