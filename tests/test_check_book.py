"""tools/check_book.py on synthetic pages: the static checks always, the browser when present."""

from __future__ import annotations

import importlib.util
import shutil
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
    dom, _ = cb.run_chromium(CHROMIUM, html / "cdn.html", tmp_path / "cdn.png", budget_ms=3000)
    assert any("not rendered" in p for p in cb.dom_check(dom))


def test_chromium_lookup_honours_env(monkeypatch, tmp_path):
    fake = tmp_path / "mychrome"
    fake.write_text("#!/bin/sh\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CHROMIUM", str(fake))
    assert cb.find_chromium() == str(fake)
    assert shutil.which("definitely-not-a-browser") is None
