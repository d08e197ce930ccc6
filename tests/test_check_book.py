"""tools/check_book.py on synthetic pages: the static checks always, the browser when present."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("check_book", ROOT / "tools" / "check_book.py")
cb = importlib.util.module_from_spec(_spec)
sys.modules["check_book"] = cb
_spec.loader.exec_module(cb)

PNG = bytes.fromhex(  # 1x1 transparent PNG
    "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
    "1f15c4890000000d49444154789c6360000002000100e221bc330000000049454e44ae426082"
)


def page(body: str, head: str = "") -> str:
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'>{head}</head>"
            f"<body><main><article>{body}</article></main></body></html>")


def mathjax_head(prefix: str = "") -> str:
    return f'<script defer src="{prefix}_static/mathjax/tex-chtml.js"></script>'


GOOD = page('<h1>Good</h1><p>Inline <span class="math notranslate nohighlight">\\(x^2 + 1\\)</span></p>'
            '<div class="math notranslate nohighlight">\\[\\frac{a}{b}\\]</div>'
            '<img src="_images/ok.png" alt="ok">'
            '<div class="cell_output docutils container"><div class="output stream highlight-myst-ansi">'
            '<pre>all fine</pre></div></div>', mathjax_head())
BROKEN = page('<h1>Broken</h1><p>Raw <span class="math notranslate nohighlight">\\(x^2\\)</span></p>'
              '<img src="_images/missing.png" alt="gone">')
BAD_TEX = page('<h1>Bad TeX</h1><div class="math notranslate nohighlight">\\[\\left( x \\]</div>',
               mathjax_head())
TRACEBACK = page(
    '<div class="cell_output docutils container"><div class="output traceback highlight-ipythontb">'
    '<pre>---------------------------------------------------------------------------\n'
    'ValueError                                Traceback (most recent call last)\n'
    'Cell In[1], line 1\n----&gt; 1 raise ValueError("boom")\n\nValueError: boom</pre></div></div>')


def write_site(root: Path, pages: dict[str, str]) -> Path:
    html = root / "_build" / "html"
    (html / "_images").mkdir(parents=True)
    (html / "_images" / "ok.png").write_bytes(PNG)
    for name, text in pages.items():
        (html / name).parent.mkdir(parents=True, exist_ok=True)
        (html / name).write_text(text, encoding="utf-8")
    return html


# ------------------------------------------------------------------ static checks (no browser)
def test_missing_image_is_reported(tmp_path):
    html = write_site(tmp_path, {"broken.html": BROKEN, "good.html": GOOD})
    problems, _ = cb.static_check(html / "broken.html")
    assert any(p.startswith("missing image: _images/missing.png") for p in problems), problems


def test_existing_image_in_subfolder_page_passes(tmp_path):
    sub = page('<img src="../_images/ok.png"><img src="data:image/png;base64,AAAA">')
    html = write_site(tmp_path, {"api/sub.html": sub})
    assert cb.static_check(html / "api" / "sub.html") == ([], [])


def test_remote_image_counts_as_missing(tmp_path):
    html = write_site(tmp_path, {"r.html": page('<img src="https://example.org/x.png">')})
    problems, _ = cb.static_check(html / "r.html")
    assert problems and "remote" in problems[0]


def test_math_without_local_mathjax_is_reported(tmp_path):
    cdn = page('<span class="math">\\(x\\)</span>',
               '<script src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-chtml.js"></script>')
    html = write_site(tmp_path, {"cdn.html": cdn, "none.html": BROKEN, "nofile.html": GOOD})
    assert any("from the network" in p for p in cb.static_check(html / "cdn.html")[0])
    assert any("loads no MathJax" in p for p in cb.static_check(html / "none.html")[0])
    assert any("does not exist" in p for p in cb.static_check(html / "nofile.html")[0])


def test_traceback_in_output_cell_is_reported(tmp_path):
    html = write_site(tmp_path, {"tb.html": TRACEBACK})
    problems, _ = cb.static_check(html / "tb.html")
    assert problems == ["traceback in an output cell: ValueError: boom"]


def test_error_on_stderr_fails_but_a_warning_is_a_note(tmp_path):
    err = page('<div class="cell_output"><div class="output stderr"><pre>'
               'RuntimeError: solver did not converge</pre></div></div>')
    warn = page('<div class="cell_output"><div class="output stderr"><pre>'
                '/x.py:3: RuntimeWarning: overflow</pre></div></div>')
    html = write_site(tmp_path, {"err.html": err, "warn.html": warn})
    assert cb.static_check(html / "err.html")[0] == [
        "error on stderr in an output cell: RuntimeError: solver did not converge"]
    problems, notes = cb.static_check(html / "warn.html")
    assert problems == [] and notes and "RuntimeWarning" in notes[0]


def test_prose_about_tracebacks_is_not_a_failure(tmp_path):
    prose = page("<p>The CLI never shows a Traceback (most recent call last) unless --debug.</p>")
    html = write_site(tmp_path, {"p.html": prose})
    assert cb.static_check(html / "p.html") == ([], [])


def test_dom_check_on_rendered_and_unrendered_math():
    rendered = page('<span class="math notranslate nohighlight"><mjx-container>x</mjx-container></span>')
    assert cb.dom_check(rendered) == []
    raw = page('<span class="math notranslate nohighlight">\\(x^2\\)</span>')
    assert "not rendered" in cb.dom_check(raw)[0]
    merror = page('<span class="math"><mjx-container><mjx-merror data-mjx-error="Missing close brace">'
                  '</mjx-merror></mjx-container></span>')
    assert cb.dom_check(merror)[0].startswith("MathJax error in 1 formula(s): Missing close brace")
    dollars = page("<p>The force is $$F = m a$$ here.</p><pre>$$ in code is fine</pre>")
    assert "raw TeX left" in cb.dom_check(dollars)[0]


def test_pages_and_toc(tmp_path):
    html = write_site(tmp_path, {"intro.html": GOOD, "genindex.html": GOOD, "search.html": GOOD,
                                 "py-modindex.html": GOOD, "api/params.html": GOOD,
                                 "_static/x.html": GOOD})
    assert [p.relative_to(html).as_posix() for p in cb.built_pages(html)] == ["api/params.html", "intro.html"]
    toc = tmp_path / "_toc.yml"
    toc.write_text("format: jb-book\nroot: intro\nparts:\n  - caption: R\n    chapters:\n"
                   "      - file: api\n        sections:\n          - file: api/params.md\n")
    assert cb.toc_files(toc) == ["intro", "api", "api/params"]
    assert cb.resolve_html_dir(tmp_path) == html


def test_main_static_only_fails_on_the_broken_page(tmp_path, capsys):
    html = write_site(tmp_path, {"good.html": page("<p>fine</p>"), "broken.html": BROKEN})
    toc = tmp_path / "_toc.yml"
    toc.write_text("root: good\nchapters:\n  - file: broken\n  - file: notbuilt\n")
    assert cb.main([str(html), "--static-only", "--toc", str(toc)]) == 1
    err = capsys.readouterr().err
    assert "broken.html: missing image: _images/missing.png" in err
    assert "notbuilt.html: in _toc.yml but not built" in err
    assert "good.html" not in err


def test_if_possible_skips_without_a_browser(tmp_path, capsys, monkeypatch):
    html = write_site(tmp_path, {"good.html": GOOD})
    monkeypatch.setattr(cb, "find_chromium", lambda explicit=None: None)
    assert cb.main([str(html), "--if-possible", "--toc", str(tmp_path / "none.yml")]) == 0
    assert "SKIPPED: no Chromium binary found" in capsys.readouterr().out
    assert cb.main([str(html), "--toc", str(tmp_path / "none.yml")]) == 2


# ------------------------------------------------------------------ the browser part
CHROMIUM = cb.find_chromium()


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium binary (make check-book installs it as root)")
@pytest.mark.timeout(240)
def test_browser_passes_good_page_and_fails_broken_ones(tmp_path, capsys):
    from pneustudy import _mathjax

    html = write_site(tmp_path, {"good.html": GOOD, "broken.html": BROKEN, "badtex.html": BAD_TEX,
                                 "api/sub.html": page('<span class="math notranslate nohighlight">\\(y\\)</span>'
                                                      '<img src="../_images/ok.png">', mathjax_head("../"))})
    try:
        _mathjax.install(html / "_static" / "mathjax")
    except (ImportError, FileNotFoundError) as exc:  # pragma: no cover - the wheel is pinned
        pytest.skip(f"no packaged MathJax: {exc}")
    shots = tmp_path / "shots"
    rc = cb.main([str(html), "--screenshots", str(shots), "--toc", str(tmp_path / "none.yml")])
    out, err = capsys.readouterr()
    assert rc == 1, out + err
    assert "ok   good.html" in out and "ok   api/sub.html" in out, out
    assert "broken.html: missing image: _images/missing.png" in err
    assert "broken.html: math not rendered by MathJax in 1 element(s)" in err
    assert "badtex.html: MathJax error in 1 formula(s)" in err
    assert "good.html:" not in err and "api/sub.html:" not in err
    assert sorted(p.name for p in shots.glob("*.png")) == ["api__sub.png", "badtex.png", "broken.png", "good.png"]
    assert all(p.stat().st_size > 1000 for p in shots.glob("*.png"))


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium binary")
def test_browser_has_no_network(tmp_path):
    """A page that needs the internet for MathJax keeps its raw TeX: the check runs offline."""
    cdn = page('<span class="math notranslate nohighlight">\\(x\\)</span>',
               '<script src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-chtml.js"></script>')
    html = write_site(tmp_path, {"cdn.html": cdn})
    b = cb.Browser(CHROMIUM)
    try:
        dom, measured, _ = b.open((html / "cdn.html").as_uri(), tmp_path / "cdn.png", timeout=60)
    finally:
        b.close()
    assert any("not rendered" in p for p in cb.dom_check(dom))
    assert (tmp_path / "cdn.png").stat().st_size > 500


def test_chromium_lookup_honours_env(monkeypatch, tmp_path):
    fake = tmp_path / "mychrome"
    fake.write_text("#!/bin/sh\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CHROMIUM", str(fake))
    assert cb.find_chromium() == str(fake)
    assert shutil.which("definitely-not-a-browser") is None


# ------------------------------------------------------------------ a real built page, mutated
FIXTURE_PAGE = '''---
jupytext:
  text_representation:
    extension: .md
    format_name: myst
kernelspec:
  display_name: Python 3
  language: python
  name: python3
---

# Fixture page

```{admonition} In short
:class: answer

**Question.** Does the fixture build? **Answer.** Yes.
```

Prose with math $x^2 + 1$.

```{code-cell} ipython3
import matplotlib.pyplot as plt
fig, ax = plt.subplots(figsize=(3, 2))
ax.plot([0, 1], [0, 1])
ax.set(xlabel="x (m)", ylabel="y (m)");
```

```{code-cell} ipython3
from IPython.display import Markdown, display
display(Markdown("The ratio $T$ is 5 %."))
```

```{code-cell} ipython3
import pandas as pd
pd.DataFrame({"a (mm)": [1.0, 2.0], "b (bar)": [1.2, 2.0]})
```
'''

FIXTURE_CONFIG = """title: check-book fixture
execute:
  execute_notebooks: force
  allow_errors: false
parse:
  myst_enable_extensions: [dollarmath]
html:
  use_issues_button: false
sphinx:
  config:
    nb_render_markdown_format: myst
    mathjax_path: mathjax/tex-chtml.js
    html_static_path: ["_mathjax_static"]
"""


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """A one-page Jupyter Book built like the real one (figure, computed math, a table): ~10 s."""
    jb = Path(sys.executable).parent / "jupyter-book"
    if not jb.is_file():
        pytest.skip("jupyter-book is not installed in this environment")
    from pneustudy import _mathjax

    src = tmp_path_factory.mktemp("fixture-book")
    (src / "_config.yml").write_text(FIXTURE_CONFIG)
    (src / "_toc.yml").write_text("format: jb-book\nroot: page\n")
    (src / "page.md").write_text(FIXTURE_PAGE)
    shutil.copy(ROOT / "book" / "matplotlibrc", src / "matplotlibrc")  # figures record their text size
    _mathjax.install(src / "_mathjax_static" / "mathjax")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}  # the kernel draws inline
    r = subprocess.run([str(jb), "build", "-W", "-q", str(src)], env=env, capture_output=True, text=True,
                       timeout=240)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return src / "_build"


def mutated(built: Path, tmp_path: Path, edit_html=None, edit_nb=None) -> Path:
    """Copy of the built site with page.html (and its notebook) edited; returns the html folder."""
    dst = tmp_path / "_build"
    shutil.copytree(built / "html", dst / "html")
    shutil.copytree(built / "jupyter_execute", dst / "jupyter_execute")
    if edit_html:
        f = dst / "html" / "page.html"
        f.write_text(edit_html(f.read_text(encoding="utf-8")), encoding="utf-8")
    if edit_nb:
        f = dst / "jupyter_execute" / "page.ipynb"
        nb = json.loads(f.read_text(encoding="utf-8"))
        edit_nb(nb)
        f.write_text(json.dumps(nb), encoding="utf-8")
    return dst / "html"


def static(html: Path) -> list[str]:
    return cb.static_check(html / "page.html", html_dir=html)[0]


def test_fixture_page_passes(built):
    html = built / "html"
    assert static(html) == []
    nb = json.loads((built / "jupyter_execute" / "page.ipynb").read_text())
    assert any("image/png" in o.get("data", {}) for c in nb["cells"] for o in c.get("outputs", []))


def test_blank_figure_fails(built, tmp_path):
    """The figure cell's image gone from the page (as with MPLBACKEND=Agg) or from the notebook."""
    no_img = lambda h: re.sub(r"<img [^>]*_images/[^>]*>", "", h, count=1)  # noqa: E731
    html = mutated(built, tmp_path / "a", edit_html=no_img)
    probs = static(html)
    assert any("figure missing: code cell 1" in p and "shows no image" in p for p in probs), probs
    assert any("1 image output(s) in page.ipynb, the page shows 0" in p for p in probs), probs

    def no_png(nb):
        for c in nb["cells"]:
            c["outputs"] = [o for o in c.get("outputs", []) if "image/png" not in o.get("data", {})]

    html = mutated(built, tmp_path / "b", edit_html=no_img, edit_nb=no_png)
    assert any("produced no image when executed" in p for p in static(html)), static(html)


def test_raw_tex_fails(built, tmp_path):
    """The computed paragraph's math left as CommonMark text: '$T$' on the page."""
    def raw(h):
        return re.sub(r'<span class="math notranslate nohighlight">\\\(T\\\)</span>', "$T$", h)

    html = mutated(built, tmp_path, edit_html=raw)
    assert "$T$" in (html / "page.html").read_text()
    assert any(p.startswith("raw TeX left in the prose") and "$T$" in p for p in static(html)), static(html)
    frac = mutated(built, tmp_path / "f", edit_html=lambda h: h.replace("Prose with math", "Prose with \\frac{a}{b} math"))
    assert any("raw TeX" in p for p in static(frac))


def test_chapter_without_answer_box_fails(built, tmp_path):
    """A page built from a notebook must open with the 'In short' box (class answer)."""
    assert 'class="answer admonition"' in (built / "html" / "page.html").read_text()
    html = mutated(built, tmp_path, edit_html=lambda h: h.replace('class="answer admonition"',
                                                                  'class="note admonition"'))
    assert any(p.startswith("no answer box") for p in static(html)), static(html)


def test_words_about_the_making_fail(built, tmp_path):
    for words in ("the closing note of the issue", "the colleague's route", "the reading notes", "see issue 12",
                  "commit 1c331c93c8 of branch h10, rebased before landing", "the first-pass set",
                  "the second pass", "a mount that used to hurt", "the model now predicts",
                  "hash 309b8d7"):
        probs = static(mutated(built, tmp_path / re.sub(r"\W", "_", words), edit_html=lambda h, w=words: h.replace(
            "Prose with math", f"As in {w}, prose with math")))
        assert any(p.startswith("the prose speaks of how the book was made") for p in probs), (words, probs)


def test_machine_path_fails(built, tmp_path):
    def add_path(h):
        return h.replace("Prose with math", "Data in /tmp/pytest-of-u/data/paper and PosixPath('/home/u/x') math")

    probs = static(mutated(built, tmp_path, edit_html=add_path))
    assert any(p.startswith("machine path shown") and "/tmp/pytest-of-u/data/paper" in p for p in probs), probs
    root = str(cb.ROOT)
    probs = static(mutated(built, tmp_path / "r", edit_html=lambda h: h.replace("Prose with", f"Built in {root}/book")))
    assert any(p.startswith("machine path shown") for p in probs), probs


def test_python_repr_fails(built, tmp_path):
    for i, dump in enumerate(["a    True\nb    False\ndtype: bool", "{'freq_hz': 3.0, 'mass_kg': 10.0}",
                              "&lt;pneustudy.params.Params object at 0x7f3a2c&gt;", "chapter computation time: 4.2 s", "250 nonlinear runs in 12.3 s",
                              "100%|##########| 11/11 [00:03&lt;00:00,  3.1it/s]", "EXIT: Optimal Solution Found."]):
        def add(h, dump=dump):
            return h.replace("<pre><span></span>The ratio", f"<pre><span></span>{dump}\nThe ratio", 1) \
                if "<pre><span></span>The ratio" in h else \
                h.replace('<div class="cell_output docutils container">',
                          f'<div class="cell_output docutils container"><div class="output stream"><pre>{dump}</pre></div>', 1)

        probs = static(mutated(built, tmp_path / str(i), edit_html=add))
        assert any(p.startswith("output cell shows") for p in probs), (dump, probs)
    cut = mutated(built, tmp_path / "cut", edit_html=lambda h: h.replace("<td>1.2</td>", "<td>assumed: the paper does not...</td>", 1))
    assert "assumed: the paper does not..." in (cut / "page.html").read_text()
    assert any(p.startswith("table cell cut short") for p in static(cut)), static(cut)


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium binary (make check-book installs it as root)")
@pytest.mark.timeout(240)
def test_browser_on_mutated_pages(built, tmp_path, capsys):
    """The browser passes the built page and fails a cut table, a wrapped label, raw TeX, a broken image."""
    wide = "<tr>" + "".join(f"<th>column number {i} (unit)</th>" for i in range(30)) + "</tr>"
    label = "<tr><th>" + " ".join(["a very long row label"] * 12) + "</th><td>1</td><td>2</td><td>3</td>" * 6 + "</tr>"

    def widen(h):
        return h.replace("<thead>", "<thead>" + wide, 1)

    def wrap(h):
        return h.replace("<tbody>", "<tbody>" + label, 1)

    def tex(h):
        return re.sub(r'<span class="math notranslate nohighlight">\\\(T\\\)</span>', "$T$", h)

    def broken(h):
        return re.sub(r'(<img [^>]*src=")_images/[^"]*(")', r"\1_images/not-a-png.png\2", h, count=1)

    def long(h):
        return h.replace("<p>Prose with math", "".join(f"<p>Paragraph {i}.</p>" for i in range(150)) + "<p>Prose with math", 1)

    def code(h):  # a visible code line far wider than its block: a note, not a failure
        return h.replace("<pre><span></span>", "<pre><span></span>x = " + "1 + " * 60 + "1\n", 1)

    results = {}
    for name, edit in [("good", long), ("wide", widen), ("wrap", wrap), ("tex", tex), ("broken", broken),
                       ("code", code)]:
        html = mutated(built, tmp_path / name, edit_html=edit)
        if name == "broken":
            (html / "_images" / "not-a-png.png").write_bytes(b"not an image")
        shots = tmp_path / name / "shots"
        rc = cb.main([str(html), "--screenshots", str(shots), "--toc", str(tmp_path / "none.yml"), "--jobs", "1"])
        out, err = capsys.readouterr()
        results[name] = (rc, out + err)
        if name == "good":
            assert rc == 0, out + err
            shot = shots / "page.png"
            assert shot.is_file() and shot.stat().st_size > 5000
            import struct
            w, h = struct.unpack(">II", shot.read_bytes()[16:24])
            assert w == cb.WIDTH and h > 1600 + 150 * 20, (w, h)  # the whole page, not the window
    assert results["wide"][0] == 1 and "table cut off at the right edge" in results["wide"][1], results["wide"][1]
    assert "columns hidden" in results["wide"][1]
    assert results["wrap"][0] == 1 and "table cell wrapped over" in results["wrap"][1], results["wrap"][1]
    assert results["tex"][0] == 1 and "raw TeX left in the prose" in results["tex"][1], results["tex"][1]
    assert results["broken"][0] == 1 and "does not load in the browser" in results["broken"][1], results["broken"][1]
    assert results["code"][0] == 0 and "1 visible line(s) wider than the code block" in results["code"][1], \
        results["code"][1]
    assert "wider than the code block" not in results["good"][1]


def test_a_page_that_times_out_is_retried_once(tmp_path, monkeypatch):
    html = write_site(tmp_path, {"p.html": page("<p>fine</p>")})
    calls = []

    class FakeBrowser:
        def __init__(self, chromium):
            pass

        def alive(self):
            return True

        def close(self):
            pass

        def open(self, url, shot, timeout=30.0, want_dom=True):
            calls.append(url)
            if len(calls) == 1 or fail_always:
                raise TimeoutError("the page did not finish loading within 30 s")
            shot.write_bytes(PNG)
            return "", {"height": 100, "text": "fine", "prose": "fine"}, []

    monkeypatch.setattr(cb, "Browser", FakeBrowser)
    fail_always = False
    pool = cb.BrowserPool("chromium")
    res = cb.check_page(html, html / "p.html", tmp_path, pool)
    assert res.problems == [] and len(calls) == 2 and any("retry" in n for n in res.notes)
    fail_always = True
    calls.clear()
    res = cb.check_page(html, html / "p.html", tmp_path, pool)
    assert len(calls) == 2 and res.problems == ["browser: the page did not finish loading within 30 s (after a retry)"]


def test_known_problems_are_reported_not_failed(tmp_path, capsys):
    html = write_site(tmp_path, {"broken.html": BROKEN, "good.html": page("<p>fine</p>")})
    known = tmp_path / "known.txt"
    known.write_text("# comment\nbroken.html: missing image  # owned elsewhere\nbroken.html: math\n"
                     "good.html: table cut off\n")
    assert cb.main([str(html), "--static-only", "--toc", str(tmp_path / "none.yml"), "--known", str(known)]) == 0
    out = capsys.readouterr().out
    assert "~ known: missing image: _images/missing.png" in out
    assert "no longer found" not in out  # static only: a layout problem cannot be seen, so it is not stale
    known.write_text("broken.html: math\n")  # the missing image is not listed any more
    assert cb.main([str(html), "--static-only", "--toc", str(tmp_path / "none.yml"), "--known", str(known)]) == 1


def test_ordinary_words_are_not_about_the_making(built, tmp_path):
    """'used to' as 'employed to', a pass of a gate, 'passes' are the study's own words."""
    for words in ("the set used to compute T", "the rows used to fit it", "four candidates pass every gate",
                  "the frequencies 1e5 and 20"):
        probs = static(mutated(built, tmp_path / re.sub(r"\W", "_", words), edit_html=lambda h, w=words: h.replace(
            "Prose with math", f"As in {w}, prose with math")))
        assert not any("how the book was made" in p for p in probs), (words, probs)


# ------------------------------------------------------------------ figure text size
def _png_with_text(data: bytes, pt: str, dpi: str = "100") -> bytes:
    """``data`` (a PNG) with its figure-text chunks replaced by ``pt`` and ``dpi``."""
    import struct
    import zlib

    out, pos = [data[:8]], 8
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos:pos + 12 + n]
        body = data[pos + 8:pos + 8 + n]
        if kind == b"tEXt" and body.split(b"\0")[0].decode() in (cb.TEXT_SIZE_KEY, cb.DPI_KEY):
            pass
        elif kind == b"IEND":
            for k, v in ((cb.TEXT_SIZE_KEY, pt), (cb.DPI_KEY, dpi)):
                b = k.encode() + b"\0" + v.encode()
                out.append(struct.pack(">I", len(b)) + b"tEXt" + b + struct.pack(">I", zlib.crc32(b"tEXt" + b)))
            out.append(chunk)
        else:
            out.append(chunk)
        pos += 12 + n
    return b"".join(out)


def test_figure_text_px_of_real_figures(tmp_path):
    """A 12-inch figure of 6 pt text shrunk into the column reads below 9 px; a 6-inch one of 11 pt passes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pneustudy import plotting

    for name, (w, size, ok) in {"wide": (12, 6, False), "fits": (6, 11, True)}.items():
        fig, ax = plt.subplots(figsize=(w, 3), dpi=100)
        plotting.record_text_sizes(fig)
        ax.plot([0, 1], [0, 1])
        ax.set_xlabel("x (m)", fontsize=size + 2)
        ax.tick_params(labelsize=size)
        fig.savefig(tmp_path / f"{name}.png", dpi=100)
        plt.close(fig)
        width, _, text = cb.png_info((tmp_path / f"{name}.png").read_bytes())
        assert float(text[cb.TEXT_SIZE_KEY]) == size and float(text[cb.DPI_KEY]) == 100
        assert width == w * 100
        html = write_site(tmp_path / name, {"p.html": page(
            f'<div class="cell_output"><img src="f.png"></div>')})
        (html / "f.png").write_bytes((tmp_path / f"{name}.png").read_bytes())
        probs = cb.static_check(html / "p.html")[0]
        expect = size / 72 * 100 * min(1.0, cb.COLUMN_PX / (w * 100))
        assert (probs == []) == ok, probs
        if not ok:
            assert probs[0].startswith("figure text too small") and f"{expect:.1f} px" in probs[0], probs
    assert cb.figure_text_px(9, 72, 800, 400) == 4.5


def test_fixture_figure_records_its_text(built):
    """The fixture kernel read book/matplotlibrc: its inline figure carries its smallest font size."""
    pngs = sorted((built / "html" / "_images").glob("*.png"))
    infos = [cb.png_info(p.read_bytes()) for p in pngs]
    assert any(cb.TEXT_SIZE_KEY in t for _, _, t in infos), [t for _, _, t in infos]


def test_small_figure_text_fails(built, tmp_path):
    """The fixture's figure with its recorded font size lowered to 4 pt, or with no record at all."""
    html = mutated(built, tmp_path / "a")
    img = next(p for p in (html / "_images").glob("*.png") if cb.TEXT_SIZE_KEY in cb.png_info(p.read_bytes())[2])
    data = img.read_bytes()
    img.write_bytes(_png_with_text(data, "4"))
    probs = static(html)
    assert any(p.startswith("figure text too small") and "4 pt" in p for p in probs), probs
    img.write_bytes(_png_with_text(data, "12"))
    assert not any(p.startswith("figure text") for p in static(html)), static(html)
    import struct
    import zlib
    bare, pos = [data[:8]], 8
    while pos < len(data):  # the chunks without the record
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        if kind != b"tEXt":
            bare.append(data[pos:pos + 12 + n])
        pos += 12 + n
    img.write_bytes(b"".join(bare))
    assert zlib.crc32(b"") == 0
    assert any(p.startswith("figure text size unknown") for p in static(html)), static(html)


# ------------------------------------------------------------------ typed numbers in the sources
CHAPTER_MD = """---
kernelspec:
  name: python3
---
# Simulation 2: a chapter (Fig 11-12)

Fig 12 and Eq 28 at 40 and 100 Hz, 10 kg / 1.2 bar, as in Section 5.1; $x_2 = 2\\pi f$.

```{code-cell} ipython3
x = 5.9  # a number in code is not prose
```

$$
T = 100 \\cdot 3.5
$$

The result is {glue:md}`t20` at 20 Hz.
"""


def test_typed_result_number_fails(tmp_path):
    """A typed result in the prose of a chapter source fails; references, inputs, code and glue do not."""
    (tmp_path / "ch.md").write_text(CHAPTER_MD)
    assert cb.typed_number_problems(tmp_path, []) == []
    (tmp_path / "ch.md").write_text(CHAPTER_MD + "\nIt transmits 1.8 % at 20 Hz, $a = 1.45$ against 5.9 %.\n")
    probs = cb.typed_number_problems(tmp_path, [])
    assert [p.split("typed number ")[1].split(" ")[0] for p in probs] == ["'1.8'", "'1.45'", "'5.9'"], probs
    allowed = [("ch.md", "against 5.9 %", "the paper's value")]
    assert len(cb.typed_number_problems(tmp_path, allowed)) == 2
    stale = allowed + [("ch.md", "no such phrase", "old")]
    assert any("stale entry" in p for p in cb.typed_number_problems(tmp_path, stale))


def test_book_sources_have_no_typed_result_numbers():
    """Every number typed in a chapter's prose is a reference, an operating point or listed with its reason."""
    entries = cb.read_typed_allowed()
    assert all(reason for _, _, reason in entries), [e for e in entries if not e[2]]
    probs = cb.typed_number_problems(ROOT / "book")
    assert probs == [], "\n".join(probs[:40]) + (f"\n... {len(probs)} in all" if len(probs) > 40 else "")


def test_browser_measured_width_replaces_the_column_estimate(tmp_path, monkeypatch):
    """A figure that passes at its natural width fails when the page shows it at half of it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pneustudy import plotting

    fig, ax = plt.subplots(figsize=(6, 3), dpi=100)
    plotting.record_text_sizes(fig)
    ax.plot([0, 1], [0, 1])
    ax.set(xlabel="x (m)", ylabel="y (m)")
    ax.tick_params(labelsize=11)
    html = write_site(tmp_path, {"p.html": page('<div class="cell_output"><img src="f.png"></div>')})
    fig.savefig(html / "f.png", dpi=100)
    plt.close(fig)
    assert cb.static_check(html / "p.html")[0] == []
    shown = {}

    class FakeBrowser:
        def __init__(self, chromium):
            pass

        def alive(self):
            return True

        def close(self):
            pass

        def open(self, url, shot, timeout=30.0, want_dom=True):
            shot.write_bytes(PNG)
            return "", {"height": 100, "text": "fine", "prose": "fine", "imgs": [{"src": "f.png", "w": shown["w"]}]}, []

    monkeypatch.setattr(cb, "Browser", FakeBrowser)
    pool = cb.BrowserPool("chromium")
    natural = cb.png_info((html / "f.png").read_bytes())[0]
    shown["w"] = natural
    assert cb.check_page(html, html / "p.html", tmp_path, pool).problems == []
    shown["w"] = natural / 2
    probs = cb.check_page(html, html / "p.html", tmp_path, pool).problems
    assert len(probs) == 1 and probs[0].startswith("figure text too small") and "(measured)" in probs[0], probs


# ------------------------------------------------------------------ numbers with meaning
def test_fmt_sig_keeps_significant_figures_and_never_prints_zero_for_a_value():
    from pneustudy.units import fmt_sig, round_sig

    assert fmt_sig(0.0004, "%") == "0.0004 %" and fmt_sig(0.045, "m/s", 2) == "0.045 m/s"
    assert fmt_sig(1.154, "m/s", 4) == "1.154 m/s" and fmt_sig(5.9, "%") == "5.9 %" and fmt_sig(12345.6) == "12346"
    assert fmt_sig(3e-7) == "3\u00d710\u207b\u2077" and fmt_sig(0.0) == "0" and fmt_sig(float("nan")) == "n/a"
    assert fmt_sig(9.996, "Hz") == "10 Hz" and fmt_sig(-0.03) == "-0.03" and fmt_sig(2.0, "-") == "2"
    rng = __import__("numpy").random.default_rng(0)
    for v in 10.0 ** rng.uniform(-9, 6, 500) * rng.choice([-1, 1], 500):
        s = fmt_sig(v)
        assert s.strip("-") not in ("0", "0.0", "0.00"), (v, s)
        back = float(s.replace("\u00d710", "e").translate(str.maketrans("\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079", "-0123456789")))
        assert abs(back / v - 1) <= 5e-3, (v, s)  # three significant figures
    with pytest.raises(ValueError, match="sig: 0 is outside the allowed range 1 to 15"):
        fmt_sig(1.0, sig=0)
    import pandas as pd

    df = round_sig(pd.DataFrame({"T (%)": [0.000456, 12.345, 0.0], "case": ["a", "b", "c"]}))
    assert list(df["T (%)"]) == [0.000456, 12.3, 0.0] and list(df["case"]) == ["a", "b", "c"]
    assert round_sig(0.0012345, 2) == 0.0012


def test_value_rounded_to_zero_fails(built, tmp_path):
    """'0.0 %' or '0.00 m/s' in the prose is a nonzero value rounded away; '0', '0.05' and a table cell are not."""
    for text in ("T = 0.0 % at 500 Hz", "0.00 m/s on average", "a factor -0.0 dB"):
        probs = static(mutated(built, tmp_path / re.sub(r"\W", "_", text), edit_html=lambda h, t=text: h.replace(
            "Prose with math", f"{t}; prose with math")))
        assert any(p.startswith("a value rounded to zero in the prose") for p in probs), (text, probs)
    for text in ("T = 0 % at 500 Hz", "a loss factor of 0.05", "version 10.0", "from 0.001 to 1"):
        probs = static(mutated(built, tmp_path / ("ok" + re.sub(r"\W", "_", text)), edit_html=lambda h, t=text:
                               h.replace("Prose with math", f"{t}; prose with math")))
        assert not any(p.startswith("a value rounded to zero") for p in probs), (text, probs)
    cell = static(mutated(built, tmp_path / "cell", edit_html=lambda h: h.replace("<td>1.2", "<td>0.00", 1)))
    assert not any(p.startswith("a value rounded to zero") for p in cell), cell


def test_report_table_has_one_row_per_page_with_its_measures(built, tmp_path):
    """--report: height, figures, smallest figure text and the allow-list entries of each page, by reason."""
    html = built / "html"
    res = cb.check_page(html, html / "page.html", None, None)
    assert res.n_figures == 1 and res.min_text_px is not None and res.min_text_px >= cb.MIN_FIGURE_TEXT_PX
    res.height = 1234
    allowed = [("page.md", "a 5 mm source", "design input: the excitation"),
               ("page.md", "the 3 starts", "design input: the method"),
               ("other.md", "x 2", "a bound")]
    table = cb.report_table([res], allowed).splitlines()
    assert table[0].startswith("| page | height (px) | figures | smallest figure text (px)")
    assert len(table) == 3
    row = table[2]
    assert row.startswith("| page.html | 1234 | 1 | ") and "design input: 2" in row and "a bound" not in row, row
    assert f"{res.min_text_px:.1f}" in row
    out = tmp_path / "report.md"
    assert cb.main([str(html), "--static-only", "--report", str(out), "--known", "",
                    "--toc", str(tmp_path / "no_toc.yml")]) == 0
    assert "| page.html | - | 1 |" in out.read_text()
