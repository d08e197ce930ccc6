"""Check the built book as its reader sees it: every page opened in headless Chromium.

Usage::

    python tools/check_book.py [HTML_DIR] [--screenshots DIR] [--jobs N] [--install] [--if-possible]

``HTML_DIR`` is the built site (default ``book/_build/html``; a ``--path-output`` folder of
``jupyter-book build`` is accepted too). Every page built from the table of contents
(``genindex``, ``search`` and ``py-modindex`` are skipped) fails when

* **a figure is missing**: an ``<img>`` whose file does not exist (a remote image counts as
  missing: the book must work offline) or that the browser cannot decode; a code cell whose
  executed notebook (``<HTML_DIR>/../jupyter_execute/PAGE.ipynb``) holds an image output
  that the page does not show; a code cell that calls ``plotting.*`` or ``plt.*`` and
  produced no image at all (the signature of ``MPLBACKEND=Agg`` in the kernel);
* **raw TeX is left in the prose**: a MathJax error, a math element MathJax did not render,
  or ``$...$``, ``$$``, ``\\(``, ``\\frac``, ``\\varepsilon`` ... in the rendered text
  outside code;
* **a machine path is shown**: ``/tmp/``, ``/home/``, ``/root/``, ``/work/``, ``/Users/``,
  ``/mnt/`` or the folder the book was built in, in the text or a link of any page (the API
  pages included);
* **a table is cut off**: wider than the column that holds it (its right-hand columns are
  hidden behind a scroll bar or run past the text), or a cell wrapped over more than
  four lines;
* **a chapter has no answer box**: a page built from a notebook without the "In short"
  admonition (class ``answer``) that says what the chapter asks and what it found;
* **an output cell shows a dump**: a Python repr (``dtype: bool``, a printed ``{'...': ...}``
  dict, ``<... object at 0x...>``), a timing line ("computation time"), a solver log or a
  progress bar; or a Python traceback / an ``...Error:`` line on stderr.
* **the prose speaks of how the book was made**: the closing note, issues, passes of the work
  ("first pass", "second-pass"), branches, commits and hex commit hashes, rebases, "used to"
  as a past habit ("it used to hurt"; "the set used to compute" is fine), "now predicts",
  "previously";
* **a value is rounded to zero**: "0.0", "0.00" ... in the prose outside tables and code (a
  nonzero value printed with too few decimals; :func:`pneustudy.units.fmt_sig` never does it);
* **a figure's text is too small**: the smallest text of every PNG figure of an output cell is
  at least :data:`MIN_FIGURE_TEXT_PX` (9 px) as shown at 1280 px. The figure records its
  smallest font size (pt) and dpi in PNG text chunks (:func:`pneustudy.plotting.record_text_sizes`,
  hooked on every pyplot figure by ``book/matplotlibrc``); the rendered size is ``pt / 72 *
  dpi * shown / natural`` px, with ``natural`` the PNG's width and ``shown`` the width the
  browser measured (the static check, without a browser: min(natural, :data:`COLUMN_PX`)).
  A figure that records nothing fails too.

Typed result numbers are checked on the sources, not the HTML: :func:`typed_number_problems`
(run by tests/test_check_book.py) fails on a number typed in a chapter's prose (markdown
outside code cells, glue roles and display math) that is not an equation, figure, table or
section number, an operating point (Hz, kg, bar) or an entry of ``typed_numbers_allowed.txt``
(each with its reason: a design input, the paper's printed number ...).

The static part reads the HTML file (and the executed notebook); the browser part opens the
page with the network off (every host name resolves to nothing) in one headless Chromium per
job, driven over the DevTools protocol (``--remote-debugging-pipe``): it waits for the load
event, for MathJax's typesetting and for every image, measures the layout at 1280 px, and
saves a screenshot of the **whole** page under ``DIR`` (default ``<HTML_DIR>/../screenshots``).
A page that does not finish within ``--page-timeout`` seconds is retried once in a fresh tab
(a fresh browser if it died); only a second timeout fails it.

Chromium: ``--chromium PATH``, else ``$CHROMIUM``, else ``chromium``/``chromium-browser``/
``google-chrome`` on ``PATH``. With ``--install`` a missing Chromium is installed with
``apt-get update && apt-get install -y chromium`` when running as root. With
``--if-possible`` a missing Chromium that cannot be installed is a skip (exit 0, with the
reason) instead of a failure. Exit status: 0 all pages pass, 1 a page failed, 2 bad usage
or no browser.
"""

from __future__ import annotations

import argparse
import base64
import fcntl
import json
import os
import queue
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urlsplit

ROOT = Path(__file__).resolve().parents[1]
SKIP_PAGES = {"genindex.html", "search.html", "py-modindex.html"}
SKIP_DIRS = {"_static", "_sources", "_images", "_downloads", "jupyter_execute", "_panels_static"}
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-extensions", "--hide-scrollbars", "--mute-audio", "--disable-dev-shm-usage",
    "--allow-file-access-from-files",
    # network off: every host name fails to resolve, so a page that needs the internet breaks
    "--host-resolver-rules=MAP * ~NOTFOUND",
]
#: Width of the browser window (px): a laptop screen, the width the book is read at.
WIDTH = 1280
#: Tallest screenshot taken (px); longer pages are cut there (and say so).
MAX_SHOT_PX = 60000

TRACEBACK_RE = re.compile(r"Traceback \(most recent call last\)")
ERROR_LINE_RE = re.compile(r"^\s*([A-Za-z_][\w.]*(Error|Exception)|KeyboardInterrupt)\b(:|$)", re.M)
#: A code cell that makes a figure.
FIG_CALL_RE = re.compile(r"(?<![\w.])(plotting|plt)\.[A-Za-z_]\w*\s*\(")
#: Image MIME types of notebook outputs.
IMAGE_MIME = ("image/png", "image/svg+xml", "image/jpeg", "image/gif")
_TEX_WORDS = ("frac|dfrac|tfrac|sqrt|varepsilon|epsilon|alpha|beta|gamma|Gamma|delta|Delta|zeta|eta|"
              "theta|lambda|mu|nu|xi|pi|rho|sigma|tau|phi|varphi|chi|psi|omega|Omega|text|mathrm|mathbf|"
              "mathcal|operatorname|left|right|cdot|times|approx|leq?|geq?|neq|infty|partial|dot|ddot|"
              "hat|bar|tilde|sum|int|ln|log|exp|quad|qquad|begin|end|textrm|tfrac")
#: Raw TeX left in rendered prose: display/inline delimiters, a TeX command, a $...$ pair.
RAW_TEX_RE = re.compile(
    r"\$\$|\\\(|\\\[|\\(?:" + _TEX_WORDS + r")(?![A-Za-z])"
    r"|(?<![\w$\\])\$(?=[^\s$])[^$\n]{1,200}?(?<=[^\s$\\])\$(?![\w$])")
#: A path of the machine the book was built on.
PATH_RE = re.compile(r"(?<![\w.~/-])/(?:tmp|home|root|work|Users|mnt|private/var|var/folders)/[^\s\"'<>]*")
#: Dumps in output cells: Python reprs, timing lines, solver logs, progress bars.
DUMP_PATTERNS = [
    (re.compile(r"\bdtype: \w+"), "a pandas Series repr"),
    (re.compile(r"<[\w.]+ object at 0x[0-9a-fA-F]+>"), "an object repr"),
    (re.compile(r"\{\s*(?:'[^'\n]{1,80}'|\"[^\"\n]{1,80}\"|\d+(?:\.\d+)?)\s*:\s*[^\n]"), "a printed dict"),
    (re.compile(r"\b(?:computation|compute|wall[- ]clock|elapsed|run)[ -]?time\b|\btimings? \(s\)"
                r"|\b(?:runs?|evaluations?|solves?|fits?|simulations?)\)?[^\n.]{0,30}\bin \d+(?:\.\d+)? ?(?:s|ms|min)\b", re.I),
     "a timing line"),
    (re.compile(r"This is Ipopt|EXIT: (?:Optimal|Solved|Maximum)|Number of Iterations\.{3}|iter\s+objective\s+inf_pr"),
     "a solver log"),
    (re.compile(r"\d+%\|[^|\n]{0,100}\||\d+(?:\.\d+)?\s?it/s\]"), "a progress bar"),
]
#: The book speaks of the study, not of how it was made.
MAKING_RE = re.compile(
    r"\b(closing note|the colleague|reading notes|the issue's|issue #?\d+"
    # passes of the work, its branches, commits and rebases
    r"|(?:first|second|third|last|earlier|next)[- ]pass(?:es)?|re-?adopt(?:ed|ion)?|rebased?|cherry-picked"
    r"|(?:on|of|from|in) (?:the )?branch(?:es)? [\w./-]+|(?:git )?commits? (?=[0-9a-f]{7})|merged into main"
    # hex commit hashes: 7 to 40 hex digits with a letter and a digit
    r"|(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}"
    # what the study was before: "used to" as a past habit, "now predicts", "previously"
    r"|(?:it|this|that|which|they|we|these|those|there|what)\s+used to"
    r"|used to (?:be|hurt|give|say|predict|fail|pass|read|show)"
    r"|now (?:predicts|gives|passes|fails|matches|agrees|says|reads|shows)|previously|in an earlier version"
    r"|no longer (?:says|reads|shows|predicts|gives|fails|passes))\b", re.I)
#: Most lines a table cell may wrap over.
MAX_CELL_LINES = 4
#: Problems the book is known to have, one ``PAGE: problem prefix`` a line (see the file).
KNOWN_FILE = Path(__file__).with_name("check_book_known.txt")


@dataclass
class PageResult:
    """Problems found on one page."""

    page: str
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    screenshot: Path | None = None
    seconds: float = 0.0
    #: for ``--report``: page height (px, browser only), number of figures, smallest figure text (px)
    height: int | None = None
    n_figures: int = 0
    min_text_px: float | None = None


# --------------------------------------------------------------------------- helpers
def _soup(html: str):
    from bs4 import BeautifulSoup

    return BeautifulSoup(html, "html.parser")


def _classes(tag) -> list[str]:
    c = tag.get("class") or []
    return c.split() if isinstance(c, str) else list(c)


def _local_target(page: Path, src: str) -> Path | None:
    """File that a relative URL on ``page`` points to, or None for data:/fragment URLs."""
    parts = urlsplit(src)
    if parts.scheme == "data" or (not parts.scheme and not parts.path):
        return None
    if parts.scheme == "file":
        return Path(unquote(parts.path))
    return (page.parent / unquote(parts.path)).resolve()


def _short(text: str, m: re.Match, before: int = 30, after: int = 50) -> str:
    s = text[max(0, m.start() - before):m.end() + after]
    return " ".join(s.split())


def _body(soup):
    return soup.select_one("article, main, [role=main]") or soup


def _prose_text(soup, drop_math: bool) -> str:
    """Rendered text of the page's article without code, scripts and rendered math."""
    body = _body(soup)
    sel = ("pre, code, kbd, samp, script, style, .highlight, mjx-container, mjx-assistive-mml, .MathJax, "
           ".onlyprint, [data-check-hidden]")
    if drop_math:
        sel += ", .math"
    for tag in body.select(sel):
        tag.decompose()
    return body.get_text(" ")


#: A zero printed with decimals ("0.0", "0.00 %"): a nonzero value rounded away (units.fmt_sig never
#: prints one; a true zero prints "0").
ROUNDED_ZERO_RE = re.compile(r"(?<![\w.,\d])[-+−]?0[.,]0+(?![\d.,]*\d)(?![\w])")


def rounded_zero_problems(soup) -> list[str]:
    """A nonzero value rounded to "0.0" / "0.00" in the prose of the page (tables and code aside)."""
    body = _soup(str(_body(soup)))
    # API signatures and attribute values (dt.sig, em.property) are code: a default of 0.0 is no rounding
    for tag in body.select("table, pre, code, kbd, samp, script, style, .highlight, mjx-container, "
                           "mjx-assistive-mml, .MathJax, .math, [data-check-hidden], dt.sig, .sig, em.property"):
        tag.decompose()
    text = body.get_text(" ")
    hits = list(ROUNDED_ZERO_RE.finditer(text))
    if not hits:
        return []
    return [f"a value rounded to zero in the prose ({len(hits)} place(s); print it with units.fmt_sig): "
            f"{_short(text, hits[0])!r}"]


def raw_tex_problems(soup, drop_math: bool) -> list[str]:
    """Raw TeX in the page's prose, and words about how the book was made (``soup`` is modified)."""
    text = _prose_text(soup, drop_math)
    problems = []
    hits = list(RAW_TEX_RE.finditer(text))
    if hits:
        problems.append(f"raw TeX left in the prose ({len(hits)} place(s)): {_short(text, hits[0])!r}")
    m = MAKING_RE.search(text)
    if m:
        problems.append(f"the prose speaks of how the book was made: {_short(text, m)!r}")
    return problems


def machine_path_problems(soup, roots: list[str]) -> list[str]:
    """Paths of the build machine in the page's text or links."""
    for tag in soup.select("script, style, [data-check-hidden]"):
        tag.decompose()
    text = soup.get_text(" ")
    found = [m.group(0) for m in PATH_RE.finditer(text)]
    found += [r for r in roots if r and r in text and not any(r in f for f in found)]
    for tag in soup.find_all(["img", "a", "link", "source", "iframe"]):
        for attr in ("src", "href"):
            v = (tag.get(attr) or "").strip()
            if v.startswith("file:") or PATH_RE.match(v) or any(r and v.startswith(r) for r in roots):
                found.append(v)
    if not found:
        return []
    uniq = sorted(set(found), key=found.index)
    return [f"machine path shown in the page ({len(found)} place(s)): {', '.join(repr(f[:80]) for f in uniq[:3])}"]


def dump_problems(soup) -> list[str]:
    """Reprs, timing lines, solver logs, progress bars and cut-short cells in output cells."""
    problems = []
    for out in soup.select(".cell_output"):
        cut = [td.get_text(" ").strip() for td in out.select("td, th")
               if td.get_text(" ").strip().endswith(("...", "\u2026")) and len(td.get_text(" ").strip()) > 3]
        if cut:
            problems.append(f"table cell cut short with '...' ({len(cut)} cell(s)): {cut[0][-60:]!r}")
        text = out.get_text("\n")
        for rx, what in DUMP_PATTERNS:
            m = rx.search(text)
            if m:
                problems.append(f"output cell shows {what}: {_short(text, m, 20, 40)!r}")
    return sorted(set(problems), key=problems.index)


# --------------------------------------------------------------------------- figures
def notebook_for(html_dir: Path, page: Path) -> Path | None:
    """Executed notebook of ``page`` (``<html>/../jupyter_execute/REL.ipynb``), if any."""
    rel = page.relative_to(html_dir).with_suffix(".ipynb")
    nb = html_dir.parent / "jupyter_execute" / rel
    return nb if nb.is_file() else None


def _executed(nb_path: Path) -> dict:
    """The executed notebook of a page.

    ``jupyter_execute/PAGE.ipynb`` holds the outputs when the book was executed in this build;
    when the build took the notebook from the Jupyter cache (``execute_notebooks: cache``) that
    file has no outputs, and the executed notebook is looked up in ``_build/.jupyter_cache``.
    """
    nb = json.loads(nb_path.read_text(encoding="utf-8"))
    if any(c.get("outputs") for c in nb.get("cells", [])):
        return nb
    cache_dir = nb_path.parent.parent / ".jupyter_cache"
    if not cache_dir.is_dir():
        return nb
    try:
        import nbformat
        from jupyter_cache import get_cache
    except ImportError:  # pragma: no cover - both come with jupyter-book
        return nb
    try:
        cache = get_cache(str(cache_dir))
        rec = cache.match_cache_notebook(nbformat.reads(json.dumps(nb), as_version=4))
        return json.loads(nbformat.writes(cache.get_cache_bundle(rec.pk).nb))
    except Exception:  # noqa: BLE001 - not in the cache: compare with what there is
        return nb


def _nb_cells(nb_path: Path) -> list[dict]:
    nb = _executed(nb_path)
    cells = []
    for c in nb.get("cells", []):
        if c.get("cell_type") != "code":
            continue
        tags = set(c.get("metadata", {}).get("tags", []))
        if "remove-cell" in tags:
            continue
        src = c.get("source", "")
        src = "".join(src) if isinstance(src, list) else src
        images = sum(1 for o in c.get("outputs", []) if any(m in o.get("data", {}) for m in IMAGE_MIME))
        cells.append({"source": src, "images": images, "hide_output": "remove-output" in tags})
    return cells


def _first_line(src: str) -> str:
    return next((ln.strip() for ln in src.splitlines() if FIG_CALL_RE.search(ln)), src.strip()[:60])[:70]


def figure_problems(soup, nb_path: Path | None) -> list[str]:
    """Figure cells without an image on the page (compared with the executed notebook)."""
    problems = []
    html_cells = [c for c in soup.select("div.cell") if "cell" in _classes(c)]
    page_cells = []
    for c in html_cells:
        inp = c.select_one(".cell_input")
        out = c.select_one(".cell_output")
        page_cells.append({"source": inp.get_text() if inp else "",
                           "images": len(out.find_all("img")) if out else 0})
    for i, c in enumerate(page_cells, 1):
        if FIG_CALL_RE.search(c["source"]) and c["images"] == 0:
            problems.append(f"figure missing: code cell {i} ({_first_line(c['source'])!r}) shows no image")
    if nb_path is None:
        return problems
    nb_cells = _nb_cells(nb_path)
    if len(nb_cells) != len(page_cells):
        problems.append(f"page shows {len(page_cells)} code cells, its notebook {nb_path.name} has {len(nb_cells)}")
        return problems
    for i, (n, c) in enumerate(zip(nb_cells, page_cells), 1):
        if n["hide_output"]:
            continue
        if FIG_CALL_RE.search(n["source"]) and n["images"] == 0:
            problems.append(f"figure missing: code cell {i} ({_first_line(n['source'])!r}) produced no image "
                            "when executed (is MPLBACKEND=Agg set for the kernel?)")
        elif n["images"] > c["images"]:
            problems.append(f"figure missing: code cell {i} has {n['images']} image output(s) in "
                            f"{nb_path.name}, the page shows {c['images']}")
    return sorted(set(problems), key=problems.index)


# --------------------------------------------------------------------------- figure text size
#: Smallest text a figure may show, in CSS px at the reading width (:data:`WIDTH`).
MIN_FIGURE_TEXT_PX = 9.0
#: Width (CSS px) of the book's text column at 1280 px: 62rem article (book/_css/pneustudy.css)
#: between a 16rem and a 13rem sidebar leaves about 790 px for a figure. The static check
#: shows an image at min(its natural width, its ``width`` attribute, this); the browser run
#: measures the width the page really shows it at and uses that instead.
COLUMN_PX = 790
#: PNG text keys written by :func:`pneustudy.plotting.record_text_sizes` (book/matplotlibrc).
TEXT_SIZE_KEY = "pneustudy:min_text_pt"
DPI_KEY = "pneustudy:dpi"


def png_info(data: bytes) -> tuple[int, int, dict[str, str]] | None:
    """(width px, height px, text chunks) of a PNG, or None when ``data`` is not a PNG."""
    import struct
    import zlib

    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return None
    pos, width, height, text = 8, 0, 0, {}
    while pos + 8 <= len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            width, height = struct.unpack(">II", body[:8])
        elif kind == b"tEXt" and b"\0" in body:
            k, v = body.split(b"\0", 1)
            text[k.decode("latin-1")] = v.decode("latin-1")
        elif kind == b"zTXt" and b"\0" in body:
            k, v = body.split(b"\0", 1)
            try:
                text[k.decode("latin-1")] = zlib.decompress(v[1:]).decode("latin-1")
            except zlib.error:
                pass
        elif kind == b"iTXt" and b"\0" in body:
            k, rest = body.split(b"\0", 1)
            parts = rest[2:].split(b"\0", 2)
            if len(parts) == 3 and rest[:1] == b"\0":
                text[k.decode("latin-1")] = parts[2].decode("utf-8", "replace")
        elif kind == b"IEND":
            break
        pos += 12 + n
    return width, height, text


def _image_bytes(page: Path, src: str) -> bytes | None:
    if src.startswith("data:image/png;base64,"):
        try:
            return base64.b64decode(src.split(",", 1)[1])
        except ValueError:
            return None
    target = _local_target(page, src)
    if target is None or not target.is_file():
        return None
    return target.read_bytes()


def figure_text_px(pt: float, dpi: float, natural_px: float, shown_px: float) -> float:
    """Height (CSS px) of ``pt``-point text of a figure drawn at ``dpi`` and shown ``shown_px``
    wide out of its ``natural_px``: ``pt / 72 * dpi`` image pixels times the scale."""
    return pt / 72.0 * dpi * (shown_px / natural_px)


def figure_text_sizes(page: Path, soup, shown: dict[str, float] | None = None) -> list[tuple[str, float | None, str]]:
    """``(name, smallest text px or None, how)`` of every PNG figure of the page's output cells.

    ``shown`` maps an image's ``src`` to the width (CSS px) the browser showed it at; without
    it an image is shown at min(natural width, ``width`` attribute, :data:`COLUMN_PX`). ``None``
    is a figure that does not record its smallest font size; ``nan`` a figure without text.
    """
    out = []
    for i, img in enumerate(soup.select("div.cell_output img"), 1):
        src = (img.get("src") or "").strip()
        data = _image_bytes(page, src) if src else None
        info = png_info(data) if data else None
        if info is None:
            continue  # missing images are reported elsewhere; SVG text scales with the page
        natural, _, text = info
        name = "figure %d (%s)" % (i, src.rsplit("/", 1)[-1][:40] if not src.startswith("data:") else "inline")
        try:
            pt, dpi = float(text[TEXT_SIZE_KEY]), float(text[DPI_KEY])
        except (KeyError, ValueError):
            out.append((name, None, ""))
            continue
        if not natural or pt != pt:  # no text at all
            out.append((name, float("nan"), ""))
            continue
        if shown and src in shown:
            width, how = float(shown[src]), "measured"
        else:
            attr = re.match(r"\s*(\d+(?:\.\d+)?)\s*(?:px)?\s*$", str(img.get("width") or ""))
            width = min(float(natural), float(attr.group(1)) if attr else float("inf"), float(COLUMN_PX))
            how = "column estimate"
        out.append((name, figure_text_px(pt, dpi, natural, width),
                    f"{pt:g} pt at {dpi:g} dpi, {natural} px wide shown {width:.0f} px ({how})"))
    return out


def figure_text_problems(page: Path, soup, shown: dict[str, float] | None = None) -> list[str]:
    """Figures of the page's output cells whose smallest text is below :data:`MIN_FIGURE_TEXT_PX`.

    See :func:`figure_text_sizes`. A PNG figure that does not record its smallest font size (a
    figure made outside pyplot, or a kernel that did not read book/matplotlibrc) fails too: its
    text cannot be measured.
    """
    problems = []
    for name, px, how in figure_text_sizes(page, soup, shown):
        if px is None:
            problems.append(f"figure text size unknown: {name} does not record its smallest font size "
                            f"(made outside pyplot, or the kernel did not read book/matplotlibrc)")
        elif px == px and px < MIN_FIGURE_TEXT_PX - 1e-9:
            problems.append(f"figure text too small: {name}: smallest text {px:.1f} px at {WIDTH} px "
                            f"(at least {MIN_FIGURE_TEXT_PX:g}): {how}")
    return problems


# --------------------------------------------------------------------------- typed numbers
#: Numbers a chapter's prose may type: what the numbers name, not what the study found.
ALLOWED_NUMBER_RES = [
    # equation, figure, table, section ... numbers and ranges of them ("Fig 9-10", "Eq 18-25", "E4")
    re.compile(r"\b(?:Eqs?|Equations?|Figs?|Figures?|Tables?|Sections?|Secs?|Sect|Chapters?|Parts?|Steps?|Simulations?|"
               r"Appendix|Claims?|rows?)\.?\s*\(?\d+[a-z]?\)?(?:\.\d+)*"
               r"(?:\s*(?:-|–|—|and|,|to|&|or)\s*\(?\d+[a-z]?\)?(?:\.\d+)*)*", re.I),
    # the errata's and the duplicates' ids: E4, E12-E23, D4
    re.compile(r"\b[EDS]\d+(?:\s*[-–]\s*[EDS]?\d+)*\b"),
    re.compile(r"\bISO\s*\d+(?:-\d+)?"),                      # standards
    re.compile(r"\b(?:et al\.?,?\s*|Materials\s*|\()(?:19|20)\d\d\b"),  # citations' years
    re.compile(r"\b\d+(?:st|nd|rd|th)\b"),                     # ordinals
    re.compile(r"\b\d+\s*[x×]\s*\d+\b"),                       # layouts: "2 x 1" figures
    # operating points and bands, the design inputs of the paper's runs: frequencies, payloads,
    # pressures ("40 and 100 Hz", "10 kg / 1.2 bar", "3/7/10 Hz", "5-100 Hz")
    re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?:\s*(?:-|–|/|,|and|or|to)\s*\d+(?:\.\d+)?)*\s*(?:Hz|kg|bar)\b"),
]
NUMBER_RE = re.compile(r"(?<![\w.\\])[-+−]?\d+(?:[.,]\d+)*(?![\w])")
#: Numbers a page types on purpose (design inputs, the paper's stated settings), with the reason.
TYPED_ALLOWED_FILE = Path(__file__).with_name("typed_numbers_allowed.txt")


def prose_lines(md: str) -> list[tuple[int, str]]:
    """``(line number, text)`` of a MyST chapter's prose: no front matter, code cells, code
    fences, display math, directive options or labels; inline code, roles (``{glue}``...),
    link targets and the sub/superscripts of inline math blanked."""
    lines = md.splitlines()
    i = 0
    if lines and lines[0].strip() == "---":
        i = next((k for k in range(1, len(lines)) if lines[k].strip() == "---"), len(lines) - 1) + 1
    out, fence, display, opened = [], None, False, []
    for n in range(i, len(lines)):
        raw = lines[n]
        st = raw.strip()
        if fence:
            if st.startswith(fence) and not st.strip(fence[0]):
                fence = None
            continue
        m = re.match(r"(`{3,}|~{3,}|:{3,})(.*)$", st)
        if m:
            mark, info = m.group(1), m.group(2).strip()
            if not info and opened and opened[-1] == mark:
                opened.pop()  # the end of a prose directive
                continue
            if mark[0] == ":" or (info.startswith("{") and info.split("}")[0] not in (
                    "{code-cell", "{math", "{code", "{code-block", "{literalinclude", "{raw")):
                opened.append(mark)  # a directive whose body is prose (admonition, note, list-table ...)
                continue
            fence = mark  # code, or math: not prose
            continue
        if st.startswith("$$"):
            if not (len(st) > 2 and st.endswith("$$")):
                display = not display
            continue
        if display or re.match(r"^:[\w-]+:", st) or re.match(r"^\(.+\)=\s*$", st) or st.startswith("+++"):
            continue
        t = re.sub(r"\{[\w:-]+\}`[^`]*`", " ", raw)           # roles
        t = re.sub(r"`[^`]*`", " ", t)                        # inline code
        t = re.sub(r"\]\([^)]*\)", "] ", t)                   # link targets
        t = re.sub(r"<https?://[^>]*>|https?://\S+", " ", t)  # URLs
        t = re.sub(r"<!--.*?-->", " ", t)
        # inline math: its sub/superscripts and integers are notation (2\pi, 1/3, x^2); decimals count
        t = re.sub(r"\$[^$]+\$", lambda mm: re.sub(r"(?<![\d.])\d+(?![\d.])", " ", re.sub(
            r"[_^](?:\{[^}]*\}|\\?\w)", " ", mm.group(0))), t)
        out.append((n + 1, t))
    return out


def read_typed_allowed(path: Path | None = None) -> list[tuple[str, str, str]]:
    """``(page, phrase, reason)`` of the typed-numbers allow-list (``PAGE: phrase | reason``)."""
    path = TYPED_ALLOWED_FILE if path is None else path
    out = []
    if not path.is_file():
        return out
    for ln in path.read_text(encoding="utf-8").splitlines():
        if not ln.strip() or ln.lstrip().startswith("#") or ":" not in ln:
            continue
        page, rest = ln.split(":", 1)
        phrase, _, reason = rest.partition(" | ")
        out.append((page.strip(), phrase.strip(), reason.strip()))
    return out


def typed_numbers(md: str, allowed_phrases: list[str] = (), *, spans: bool = False) -> list[tuple]:
    """``(line, number, context)`` of every number typed in the prose of a MyST page that is
    not an equation/figure/table/section number (:data:`ALLOWED_NUMBER_RES`) nor inside one of
    ``allowed_phrases`` (the page's entries of the allow-list); with ``spans``, ``(line, start,
    end, line text)`` instead."""
    found = []
    lines = prose_lines(md)
    for k, (n, text) in enumerate(lines):
        keep = [True] * len(text)
        for ph in allowed_phrases:  # every occurrence in the line as written (phrases may overlap)
            for m in re.finditer(re.escape(ph), text) if ph else ():
                keep[m.start():m.end()] = [False] * len(ph)
        # references and operating points, found in the line as written; they may run on to the
        # next line ("3, 7,\n10 Hz")
        nxt = lines[k + 1][1][:60] if k + 1 < len(lines) and lines[k + 1][0] == n + 1 else ""
        for rx in ALLOWED_NUMBER_RES:
            for m in rx.finditer(text + " " + nxt):
                a, b = m.start(), min(m.end(), len(text))
                if a < b:
                    keep[a:b] = [False] * (b - a)
        t = "".join(c if k_ else " " for c, k_ in zip(text, keep))
        for m in NUMBER_RE.finditer(t):
            ctx = " ".join(text[max(0, m.start() - 40):m.end() + 30].split())
            found.append((n, m.group(0), ctx) if not spans else (n, m.start(), m.end(), text))
    return found


def typed_number_problems(sources: Path, allowed: list[tuple[str, str, str]] | None = None) -> list[str]:
    """Typed result numbers in the prose of every ``*.md`` chapter under ``sources``, and
    allow-list entries that match nothing (stale)."""
    allowed = read_typed_allowed() if allowed is None else allowed
    problems = []
    for md in sorted(Path(sources).glob("*.md")):
        text = md.read_text(encoding="utf-8")
        if "{code-cell}" not in text:
            continue  # a page without code cells states no computed result
        mine = [ph for page, ph, _ in allowed if page == md.name]
        for n, num, ctx in typed_numbers(text, mine):
            problems.append(f"{md.name}:{n}: typed number {num!r} in the prose (glue it, or list it in "
                            f"{TYPED_ALLOWED_FILE.name} with its reason): {ctx!r}")
        lines = [t for _, t in prose_lines(text)]
        for ph in mine:
            if not any(ph in t for t in lines):
                problems.append(f"{md.name}: stale entry of {TYPED_ALLOWED_FILE.name} (matches no prose): {ph!r}")
    return problems


# --------------------------------------------------------------------------- static checks
def static_check(page: Path, html: str | None = None, *, html_dir: Path | None = None,
                 roots: list[str] | None = None) -> tuple[list[str], list[str]]:
    """Problems and notes found in the built HTML of ``page`` (and its notebook) without a browser.

    ``html_dir`` (the site's root) locates the executed notebook; ``roots`` are extra path
    prefixes that must not appear (default: the repository and the site's folder).
    """
    html = page.read_text(encoding="utf-8", errors="replace") if html is None else html
    soup = _soup(html)
    problems: list[str] = []
    notes: list[str] = []
    for img in soup.find_all("img"):
        src = (img.get("src") or "").strip()
        if not src:
            problems.append("missing image: <img> without src")
            continue
        if urlsplit(src).scheme in ("http", "https") or src.startswith("//"):
            problems.append(f"missing image: {src} is remote (the book must work offline)")
            continue
        target = _local_target(page, src)
        if target is not None and not target.is_file():
            problems.append(f"missing image: {src} (no file {target.name})")
    # MathJax must be served from the book itself when the page has math
    has_math = bool(soup.select(".math")) or "\\(" in html or "$$" in html
    mj = [s.get("src", "") for s in soup.find_all("script") if "mathjax" in (s.get("src") or "").lower()]
    if has_math:
        if not mj:
            problems.append("math: page has math but loads no MathJax script")
        for src in mj:
            if urlsplit(src).scheme in ("http", "https") or src.startswith("//"):
                problems.append(f"math: MathJax loaded from the network ({src}); equations break offline")
            else:
                target = _local_target(page, src)
                if target is not None and not target.is_file():
                    problems.append(f"math: MathJax script {src} does not exist")
    # Python tracebacks in executed output cells
    outputs = soup.select(".output") + [c for c in soup.select(".cell_output") if not c.select(".output")]
    for out in outputs:
        cls = _classes(out)
        text = out.get_text("\n")
        if "traceback" in cls:
            first = next((ln for ln in reversed(text.strip().splitlines()) if ln.strip()), "")
            problems.append(f"traceback in an output cell: {first.strip()[:160]}")
        elif TRACEBACK_RE.search(text):
            problems.append("traceback in an output cell: 'Traceback (most recent call last)'")
        elif "stderr" in cls:
            m = ERROR_LINE_RE.search(text)
            if m:
                line = text[m.start():].strip().splitlines()[0]
                problems.append(f"error on stderr in an output cell: {line[:160]}")
            else:
                first = text.strip().splitlines()[0] if text.strip() else ""
                notes.append(f"stderr output: {first[:120]}")
    nb = notebook_for(html_dir, page) if html_dir is not None else None
    if nb is not None and not soup.select("div.admonition.answer"):
        problems.append("no answer box: a chapter opens with an 'In short' admonition of class answer "
                        "(what it asks, what it found)")
    problems += figure_problems(soup, nb)
    problems += figure_text_problems(page, soup)
    problems += dump_problems(soup)
    problems += rounded_zero_problems(soup)
    if roots is None:
        roots = [str(ROOT)] + ([str(html_dir.resolve().parent)] if html_dir is not None else [])
    # the two checks below remove parts of the tree: last, in this order
    problems += machine_path_problems(soup, roots)
    problems += raw_tex_problems(soup, drop_math=True)
    return sorted(set(problems), key=problems.index), notes


# --------------------------------------------------------------------------- DOM checks
def dom_check(dom: str, roots: list[str] | None = None) -> list[str]:
    """Problems in the DOM after the page's scripts (MathJax) ran."""
    soup = _soup(dom)
    problems: list[str] = []
    merrors = soup.find_all("mjx-merror")
    if merrors:
        texts = sorted({m.get("data-mjx-error") or m.get_text(" ").strip() for m in merrors})
        problems.append(f"MathJax error in {len(merrors)} formula(s): {'; '.join(t[:80] for t in texts[:3])}")
    elif "Math input error" in dom:
        problems.append("MathJax error: 'Math input error'")
    unrendered = []
    for el in soup.select(".math"):
        if "mathjax_ignore" in _classes(el) or el.find("mjx-container") is not None:
            continue
        text = el.get_text(" ").strip()
        if text:
            unrendered.append(text)
    # the two checks below remove parts of the tree: last, in this order
    if roots is not None:
        problems += machine_path_problems(soup, roots)
    if unrendered:
        problems.append(f"math not rendered by MathJax in {len(unrendered)} element(s) (raw TeX shown): "
                        f"{unrendered[0][:80]!r}")
    else:
        problems += raw_tex_problems(soup, drop_math=False)
    return problems


#: Run in the page after MathJax: layout measurements (returned as JSON).
MEASURE_JS = r"""
(() => {
  const out = {height: 0, cut: [], wrapped: [], broken: [], code_wide: []};
  const de = document.documentElement;
  out.height = Math.ceil(Math.max(de.scrollHeight, document.body ? document.body.scrollHeight : 0));
  const vw = de.clientWidth;
  const main = document.querySelector('article') || document.querySelector('main') || document.body;
  const mainRight = main.getBoundingClientRect().right;
  const where = (el) => {
    let h = null;
    for (let a = el; a && !h; a = a.previousElementSibling || a.parentElement) {
      if (/^H[1-4]$/.test(a.tagName)) h = a;
      if (a.parentElement === null) break;
    }
    return h ? h.textContent.replace(/[#¶]/g, '').trim().slice(0, 60) : '';
  };
  document.querySelectorAll('table').forEach((t) => {
    if (t.closest('pre, .highlight, .linenodiv, nav, .bd-sidebar, .bd-toc')) return;
    const r = t.getBoundingClientRect();
    if (r.width === 0 || r.height === 0) return;
    let clip = null;
    for (let a = t.parentElement; a && a !== document.body; a = a.parentElement) {
      const ox = getComputedStyle(a).overflowX;
      if (ox !== 'visible') { clip = a; break; }
    }
    let right = Math.min(vw, mainRight);
    if (clip) right = Math.min(right, clip.getBoundingClientRect().right);
    const hidden = r.right - right;
    if (hidden > 2) {
      const heads = Array.from(t.querySelectorAll('tr:first-child > *'));
      const lost = heads.filter((c) => c.getBoundingClientRect().right > right + 2).length;
      out.cut.push({where: where(t), width: Math.round(r.width), visible: Math.round(right - r.left),
                    lost: lost, columns: heads.length});
    }
    t.querySelectorAll('th, td').forEach((c) => {
      const text = c.textContent.trim();
      if (!text) return;
      const cs = getComputedStyle(c);
      let lh = parseFloat(cs.lineHeight);
      if (!lh) lh = 1.2 * parseFloat(cs.fontSize);
      const range = document.createRange();
      range.selectNodeContents(c);
      const lines = Math.round(range.getBoundingClientRect().height / lh);
      if (lines > MAX_LINES) out.wrapped.push({where: where(t), text: text.slice(0, 50), lines: lines});
    });
  });
  // what the reader cannot see (print-only headers, collapsed menus) is marked for the DOM checks
  for (const el of document.body.querySelectorAll('*')) {
    if (el.closest('svg, mjx-container, script, style')) continue;
    if (el.getClientRects().length === 0) el.setAttribute('data-check-hidden', '1');
  }
  // visible code lines wider than their block (the reader scrolls sideways to read them)
  for (const pre of main.querySelectorAll('div.cell_input pre, div.highlight pre')) {
    if (pre.closest('[data-check-hidden], details:not([open])') || pre.scrollWidth <= pre.clientWidth + 1) continue;
    const lines = pre.textContent.split('\n'), longest = Math.max(...lines.map((l) => l.length));
    const cs = getComputedStyle(pre);
    const inner = pre.clientWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight);
    const fits = Math.floor(inner / ((pre.scrollWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight)) / longest));
    lines.filter((l) => l.length > fits).forEach((l) => out.code_wide.push({fits: fits, text: l.trim().slice(0, 60), n: l.length}));
  }
  // the width each figure is shown at (its text size scales with it)
  out.imgs = Array.from(main.querySelectorAll('div.cell_output img'))
    .filter((i) => i.getClientRects().length > 0)
    .map((i) => ({src: i.getAttribute('src'), w: i.getBoundingClientRect().width}));
  for (const img of document.images) {
    if (img.closest('nav, .bd-sidebar, header')) continue;
    if (!img.complete || img.naturalWidth === 0) out.broken.push(img.getAttribute('src'));
  }
  // math that MathJax rejected or left alone
  out.merror = Array.from(document.querySelectorAll('mjx-merror'))
    .map((e) => e.getAttribute('data-mjx-error') || e.textContent.trim()).slice(0, 5);
  out.n_merror = document.querySelectorAll('mjx-merror').length;
  out.unrendered = Array.from(document.querySelectorAll('.math'))
    .filter((e) => !e.classList.contains('mathjax_ignore') && !e.querySelector('mjx-container') &&
                   e.textContent.trim())
    .map((e) => e.textContent.trim().slice(0, 80));
  // what the reader reads: the article without code and rendered math; the page's visible text
  const strip = (root, sel) => { const c = root.cloneNode(true); c.querySelectorAll(sel).forEach((e) => e.remove()); return c; };
  out.prose = strip(main, 'pre, code, kbd, samp, script, style, .highlight, mjx-container, .MathJax, ' +
                          '.onlyprint, [data-check-hidden]').textContent;
  out.text = strip(document.body, 'script, style, [data-check-hidden]').textContent;
  out.links = Array.from(document.querySelectorAll('[src], [href]'))
    .map((e) => e.getAttribute('src') || e.getAttribute('href'))
    .filter((v) => v && (v.startsWith('file:') || v.startsWith('/')));
  return JSON.stringify(out);
})()
""".replace("MAX_LINES", str(MAX_CELL_LINES))

#: Waits for the load, MathJax's first typesetting and every image (resolves to true).
WAIT_JS = r"""
(async () => {
  if (document.readyState !== 'complete') await new Promise((r) => addEventListener('load', r, {once: true}));
  const mj = window.MathJax;
  if (mj && mj.startup && mj.startup.promise) { try { await mj.startup.promise; } catch (e) {} }
  await Promise.all(Array.from(document.images).map((i) => i.complete ? 0 :
        new Promise((r) => { i.addEventListener('load', r); i.addEventListener('error', r); })));
  if (document.fonts && document.fonts.ready) await document.fonts.ready;
  // let CSS transitions (the theme's sidebars) finish, at most 3 s
  const t0 = performance.now();
  while (performance.now() - t0 < 3000 &&
         document.getAnimations().some((a) => a.playState === 'running' && a.effect &&
                                              a.effect.getComputedTiming().iterations !== Infinity)) {
    await new Promise((r) => setTimeout(r, 50));
  }
  await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
  return true;
})()
"""


def rendered_problems(m: dict, roots: list[str]) -> list[str]:
    """Math, raw TeX and machine paths from what :data:`MEASURE_JS` read off the rendered page."""
    problems = []
    if m.get("n_merror"):
        problems.append(f"MathJax error in {m['n_merror']} formula(s): {'; '.join(t[:80] for t in m['merror'][:3])}")
    if m.get("unrendered"):
        problems.append(f"math not rendered by MathJax in {len(m['unrendered'])} element(s) (raw TeX shown): "
                        f"{m['unrendered'][0]!r}")
    else:
        hits = list(RAW_TEX_RE.finditer(m.get("prose", "")))
        if hits:
            problems.append(f"raw TeX left in the prose ({len(hits)} place(s)): {_short(m['prose'], hits[0])!r}")
    text = m.get("text", "")
    found = [x.group(0) for x in PATH_RE.finditer(text)]
    found += [r for r in roots if r and r in text and not any(r in f for f in found)]
    found += [v for v in m.get("links", []) if v.startswith("file:") or PATH_RE.match(v)
              or any(r and v.startswith(r) for r in roots)]
    if found:
        uniq = sorted(set(found), key=found.index)
        problems.append(f"machine path shown in the page ({len(found)} place(s)): "
                        f"{', '.join(repr(f[:80]) for f in uniq[:3])}")
    return problems


#: After a viewport change: two animation frames and the sidebars' transitions.
SETTLE_JS = r"""
(async () => {
  const t0 = performance.now();
  await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
  while (performance.now() - t0 < 2000 &&
         document.getAnimations().some((a) => a.playState === 'running' && a.effect &&
                                              a.effect.getComputedTiming().iterations !== Infinity)) {
    await new Promise((r) => setTimeout(r, 50));
  }
  return true;
})()
"""


def layout_problems(m: dict) -> list[str]:
    """Problems from the layout measured by :data:`MEASURE_JS`."""
    problems = []
    for c in m.get("cut", []):
        lost = f"; {c['lost']} of {c['columns']} columns hidden" if c.get("lost") else ""
        problems.append(f"table cut off at the right edge{' in ' + repr(c['where']) if c['where'] else ''}: "
                        f"{c['width']} px wide, {max(c['visible'], 0)} px visible{lost}")
    for c in m.get("wrapped", [])[:3]:
        problems.append(f"table cell wrapped over {c['lines']} lines"
                        f"{' in ' + repr(c['where']) if c['where'] else ''}: {c['text']!r}")
    if len(m.get("wrapped", [])) > 3:
        problems.append(f"... and {len(m['wrapped']) - 3} more table cells wrapped over {MAX_CELL_LINES}+ lines")
    for src in m.get("broken", []):
        problems.append(f"missing image: {src} does not load in the browser")
    return problems


# --------------------------------------------------------------------------- browser
def find_chromium(explicit: str | None = None) -> str | None:
    """Path of a Chromium binary, or None."""
    for cand in (explicit, os.environ.get("CHROMIUM")):
        if cand:
            return shutil.which(cand) or (cand if Path(cand).is_file() else None)
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def install_chromium() -> tuple[str | None, str]:
    """Install Debian's chromium as root; return (path or None, what happened)."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return None, "Chromium is not installed and this user is not root (cannot apt-get install it)"
    if not shutil.which("apt-get"):
        return None, "Chromium is not installed and there is no apt-get to install it"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    print("check-book: installing chromium with apt-get (about 30 s) ...", flush=True)
    for cmd in (["apt-get", "update", "-qq"], ["apt-get", "install", "-y", "-qq", "chromium"]):
        r = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if r.returncode != 0:
            tail = " | ".join(r.stdout.strip().splitlines()[-3:])
            return None, f"`{' '.join(cmd)}` failed (exit {r.returncode}): {tail}"
    path = find_chromium()
    return path, "installed chromium with apt-get" if path else "apt-get ran but no chromium binary was found"


class BrowserError(RuntimeError):
    """The browser or a DevTools command failed."""


class Browser:
    """One headless Chromium driven over the DevTools protocol on a pipe (fds 3 and 4)."""

    def __init__(self, chromium: str, *, width: int = WIDTH, height: int = 1600):
        self.width, self.height = width, height
        self._profile = tempfile.mkdtemp(prefix="check-book-profile-")
        r, self._to_child = os.pipe()
        self._from_child, w = os.pipe()
        # the child's ends above fd 9, so that the shell's redirections cannot clobber them
        to_child_r, from_child_w = fcntl.fcntl(r, fcntl.F_DUPFD_CLOEXEC, 10), fcntl.fcntl(w, fcntl.F_DUPFD_CLOEXEC, 10)
        os.close(r)
        os.close(w)
        cmd = [chromium, *CHROMIUM_FLAGS, "--remote-debugging-pipe", f"--user-data-dir={self._profile}",
               f"--window-size={width},{height}", "about:blank"]
        # the DevTools pipe must be the child's fds 3 (commands) and 4 (replies): bash
        # redirects them (thread-safe, unlike preexec_fn) and execs the browser
        sh = f'exec "$0" "$@" 3<&{to_child_r} 4>&{from_child_w} {to_child_r}<&- {from_child_w}>&-'
        self.proc = subprocess.Popen([shutil.which("bash") or "/bin/bash", "-c", sh, *cmd], stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     pass_fds=(to_child_r, from_child_w))
        os.close(to_child_r)
        os.close(from_child_w)
        self._id = 0
        self._lock = threading.Lock()
        self._replies: dict[int, queue.Queue] = {}
        self._events: dict[str, queue.Queue] = {}
        self.console: dict[str, list[str]] = {}
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    # ------------------------------------------------------------------ protocol
    def _read(self) -> None:
        buf = b""
        while True:
            try:
                chunk = os.read(self._from_child, 1 << 16)
            except OSError:
                chunk = b""
            if not chunk:
                for q in list(self._replies.values()):
                    q.put({"error": {"message": "browser closed the DevTools pipe"}})
                return
            buf += chunk
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                try:
                    msg = json.loads(raw)
                except ValueError:
                    continue
                if "id" in msg:
                    q = self._replies.get(msg["id"])
                    if q is not None:
                        q.put(msg)
                    continue
                sid, method = msg.get("sessionId", ""), msg.get("method", "")
                if method == "Runtime.exceptionThrown":
                    d = msg["params"]["exceptionDetails"]
                    text = (d.get("exception") or {}).get("description") or d.get("text", "")
                    self.console.setdefault(sid, []).append(f"Uncaught {text.splitlines()[0][:140]}")
                elif method == "Log.entryAdded" and msg["params"]["entry"].get("level") == "error":
                    e = msg["params"]["entry"]
                    self.console.setdefault(sid, []).append(f"{e.get('text', '')[:140]}")
                q = self._events.get(f"{sid}:{method}")
                if q is not None:
                    q.put(msg.get("params", {}))

    def send(self, method: str, params: dict | None = None, *, session: str | None = None,
             timeout: float = 30.0) -> dict:
        """Send one DevTools command and return its result."""
        with self._lock:
            self._id += 1
            mid = self._id
            q: queue.Queue = queue.Queue()
            self._replies[mid] = q
        msg = {"id": mid, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        try:
            os.write(self._to_child, json.dumps(msg).encode() + b"\0")
        except OSError as exc:
            raise BrowserError(f"cannot talk to the browser: {exc}") from None
        try:
            reply = q.get(timeout=timeout)
        except queue.Empty:
            raise TimeoutError(f"{method} took longer than {timeout:.0f} s") from None
        finally:
            self._replies.pop(mid, None)
        if "error" in reply:
            raise BrowserError(f"{method}: {reply['error'].get('message')}")
        return reply.get("result", {})

    def expect(self, session: str, method: str) -> queue.Queue:
        """Queue that receives the next ``method`` events of ``session`` (call before the action)."""
        q: queue.Queue = queue.Queue()
        self._events[f"{session}:{method}"] = q
        return q

    def alive(self) -> bool:
        return self.proc.poll() is None

    def close(self) -> None:
        try:
            if self.alive():
                try:
                    self.send("Browser.close", timeout=5)
                except (BrowserError, TimeoutError):
                    pass
                try:
                    self.proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait(timeout=5)
        finally:
            for fd in (self._to_child, self._from_child):
                try:
                    os.close(fd)
                except OSError:
                    pass
            shutil.rmtree(self._profile, ignore_errors=True)

    # ------------------------------------------------------------------ one page
    def open(self, url: str, screenshot: Path | None, *, timeout: float = 30.0,
             want_dom: bool = True) -> tuple[str, dict, list[str]]:
        """Load ``url``; return (DOM after MathJax or "", measurements, console errors).

        Saves a PNG of the whole page to ``screenshot``. Raises TimeoutError when the page
        does not finish within ``timeout`` seconds.
        """
        deadline = time.monotonic() + timeout
        left = lambda: max(1.0, deadline - time.monotonic())  # noqa: E731
        target = self.send("Target.createTarget", {"url": "about:blank"}, timeout=left())["targetId"]
        try:
            sid = self.send("Target.attachToTarget", {"targetId": target, "flatten": True},
                            timeout=left())["sessionId"]
            for m in ("Page.enable", "Runtime.enable", "Log.enable"):
                self.send(m, session=sid, timeout=left())
            self.send("Emulation.setDeviceMetricsOverride", {"width": self.width, "height": self.height,
                                                             "deviceScaleFactor": 1, "mobile": False},
                      session=sid, timeout=left())
            loaded = self.expect(sid, "Page.loadEventFired")
            nav = self.send("Page.navigate", {"url": url}, session=sid, timeout=left())
            if nav.get("errorText"):
                raise BrowserError(f"cannot open the page: {nav['errorText']}")
            try:
                loaded.get(timeout=left())
            except queue.Empty:
                raise TimeoutError(f"the page did not finish loading within {timeout:.0f} s") from None
            self.send("Runtime.evaluate", {"expression": WAIT_JS, "awaitPromise": True, "returnByValue": True},
                      session=sid, timeout=left())
            res = self.send("Runtime.evaluate", {"expression": MEASURE_JS, "returnByValue": True},
                            session=sid, timeout=left())
            measured = json.loads(res["result"]["value"])
            dom = ""
            if want_dom:
                dom = self.send("Runtime.evaluate", {"expression": "document.documentElement.outerHTML",
                                                     "returnByValue": True}, session=sid, timeout=left())
                dom = dom["result"]["value"]
            if screenshot is not None:
                h = max(1, min(int(measured.get("height") or self.height), MAX_SHOT_PX))
                measured["shot_height"] = h
                # the whole page: a viewport as tall as the page (what puppeteer's fullPage does;
                # captureBeyondViewport shifts some pages' scrolled containers sideways)
                self.send("Emulation.setDeviceMetricsOverride", {"width": self.width, "height": h,
                                                                 "deviceScaleFactor": 1, "mobile": False},
                          session=sid, timeout=left())
                self.send("Runtime.evaluate", {"expression": SETTLE_JS, "awaitPromise": True},
                          session=sid, timeout=left())
                shot = self.send("Page.captureScreenshot", {"format": "png", "optimizeForSpeed": True},
                                 session=sid, timeout=left())
                screenshot.write_bytes(base64.b64decode(shot["data"]))
            return dom, measured, list(self.console.pop(sid, []))
        finally:
            try:
                self.send("Target.closeTarget", {"targetId": target}, timeout=5)
            except (BrowserError, TimeoutError):
                pass


class BrowserPool:
    """One browser per worker thread; a browser that died or hung is replaced."""

    def __init__(self, chromium: str):
        self.chromium = chromium
        self._local = threading.local()
        self._all: list[Browser] = []
        self._lock = threading.Lock()

    def get(self, fresh: bool = False) -> Browser:
        b = getattr(self._local, "browser", None)
        if b is not None and (fresh or not b.alive()):
            b.close()
            b = None
        if b is None:
            b = Browser(self.chromium)
            self._local.browser = b
            with self._lock:
                self._all.append(b)
        return b

    def close(self) -> None:
        for b in self._all:
            b.close()


def browse(pool: BrowserPool, page: Path, shot: Path | None, *, timeout: float = 30.0,
           retries: int = 1) -> tuple[str, dict, list[str], int]:
    """Open ``page`` with one retry after a timeout or a browser failure; returns also the attempts."""
    last: Exception | None = None
    for attempt in range(retries + 1):
        browser = pool.get(fresh=attempt > 0)
        try:
            dom, measured, console = browser.open(page.resolve().as_uri(), shot, timeout=timeout, want_dom=False)
            return dom, measured, console, attempt + 1
        except (TimeoutError, BrowserError) as exc:
            last = exc
    raise last  # type: ignore[misc]


def check_page(html_dir: Path, page: Path, shots: Path | None, pool: BrowserPool | None, *,
               timeout: float = 30.0, roots: list[str] | None = None) -> PageResult:
    """All checks of one page."""
    t0 = time.monotonic()
    rel = page.relative_to(html_dir).as_posix()
    res = PageResult(rel)
    if roots is None:
        roots = [str(ROOT), str(html_dir.resolve().parent)]
    res.problems, res.notes = static_check(page, html_dir=html_dir, roots=roots)
    shown: dict[str, float] = {}
    if pool is not None and shots is not None:
        shot = shots / (rel[:-len(".html")].replace("/", "__") + ".png")
        try:
            dom, measured, console, attempts = browse(pool, page, shot, timeout=timeout)
        except (TimeoutError, BrowserError) as exc:
            res.problems.append(f"browser: {exc} (after a retry)")
        else:
            if attempts > 1:
                res.notes.append(f"browser: first attempt failed, passed on retry {attempts - 1}")
            if not measured.get("text", "").strip():
                res.problems.append("browser: the page shows no text")
            shown = {i["src"]: i["w"] for i in measured.get("imgs", []) if i.get("src") and i.get("w")}
            res.height = int(measured.get("height", 0)) or None
            if shown:  # the measured widths replace the column estimate
                res.problems = [p for p in res.problems if not p.startswith("figure text too small")]
                html = page.read_text(encoding="utf-8", errors="replace")
                res.problems += [p for p in figure_text_problems(page, _soup(html), shown)
                                 if p.startswith("figure text too small")]
            for p in rendered_problems(measured, roots) + layout_problems(measured):
                if p not in res.problems:
                    res.problems.append(p)
            if measured.get("height", 0) > MAX_SHOT_PX:
                res.notes.append(f"screenshot cut at {MAX_SHOT_PX} px of {measured['height']} px")
            for ln in console:
                res.notes.append("console: " + re.sub(r"file://\S*/", "", ln)[:160])
            wide = measured.get("code_wide", [])
            if wide:
                res.notes.append(f"code: {len(wide)} visible line(s) wider than the code block (scroll sideways; "
                                 f"it shows {wide[0]['fits']} characters), longest {max(w['n'] for w in wide)}: "
                                 f"{max(wide, key=lambda w: w['n'])['text']!r}")
            if shot.is_file() and shot.stat().st_size > 0:
                res.screenshot = shot
            else:
                res.problems.append("browser: no screenshot written")
    soup = _soup(page.read_text(encoding="utf-8", errors="replace"))
    res.n_figures = len(soup.select("div.cell_output img"))
    sizes = [px for _, px, _ in figure_text_sizes(page, soup, shown or None) if px is not None and px == px]
    res.min_text_px = min(sizes) if sizes else None
    res.seconds = time.monotonic() - t0
    return res


def report_table(results: list[PageResult], allowed: list[tuple[str, str, str]] | None = None) -> str:
    """A markdown table, one row a page: height at 1280 px, figures, smallest figure text, and
    the numbers its prose still types on purpose (entries of ``typed_numbers_allowed.txt``,
    counted by reason)."""
    allowed = read_typed_allowed() if allowed is None else allowed
    rows = ["| page | height (px) | figures | smallest figure text (px) | typed numbers left (reason: count) |",
            "|---|---:|---:|---:|---|"]
    for r in sorted(results, key=lambda r: r.page):
        md = r.page[:-len(".html")] + ".md"
        why: dict[str, int] = {}
        for page, _, reason in allowed:
            if page == md:
                depth, cut = 0, len(reason)
                for i, ch in enumerate(reason):  # the reason up to its first ':' or ';' outside brackets
                    depth += (ch == "(") - (ch == ")")
                    if depth == 0 and ch in ":;":
                        cut = i
                        break
                short = reason[:cut].strip() or "(no reason)"
                why[short] = why.get(short, 0) + 1
        typed = "; ".join(f"{k}: {v}" for k, v in sorted(why.items(), key=lambda kv: -kv[1])) or "none"
        rows.append(f"| {r.page} | {r.height if r.height else '-'} | {r.n_figures} | "
                    f"{'-' if r.min_text_px is None else f'{r.min_text_px:.1f}'} | {typed} |")
    return "\n".join(rows)


# --------------------------------------------------------------------------- known problems
def read_known(path: Path | None) -> list[tuple[str, str]]:
    """``(page, problem prefix)`` pairs of a known-problems file (``#`` starts a comment)."""
    if path is None or not path.is_file():
        return []
    out = []
    for ln in path.read_text(encoding="utf-8").splitlines():
        ln = ln.split("#", 1)[0].strip()
        if ":" in ln:
            page, prefix = ln.split(":", 1)
            out.append((page.strip(), prefix.strip()))
    return out


def split_known(page: str, problems: list[str], known: list[tuple[str, str]]) -> tuple[list[str], list[str]]:
    """(problems that fail, problems that are known) of one page."""
    fail, listed = [], []
    for p in problems:
        (listed if any(page == k and p.startswith(pre) for k, pre in known) else fail).append(p)
    return fail, listed


# --------------------------------------------------------------------------- pages
def resolve_html_dir(path: Path) -> Path:
    """Accept ``.../_build/html``, ``.../_build`` or a ``--path-output`` folder."""
    for cand in (path, path / "html", path / "_build" / "html"):
        if (cand / "index.html").is_file() or any(cand.glob("*.html")):
            return cand
    raise FileNotFoundError(f"no built HTML under {path} (run `make book` first)")


def toc_files(toc: Path) -> list[str]:
    """Every ``file:`` of a Jupyter Book ``_toc.yml`` (root first), without extension."""
    import yaml

    data = yaml.safe_load(toc.read_text(encoding="utf-8"))
    out: list[str] = []

    def walk(node):
        if isinstance(node, dict):
            if "root" in node:
                out.append(str(node["root"]))
            if "file" in node:
                out.append(str(node["file"]))
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(data)
    return [re.sub(r"\.(md|ipynb|rst)$", "", f) for f in out]


def built_pages(html_dir: Path) -> list[Path]:
    """Pages of the built site that come from the table of contents."""
    pages = []
    for p in sorted(html_dir.rglob("*.html")):
        rel = p.relative_to(html_dir)
        if rel.parts[0] in SKIP_DIRS or rel.as_posix() in SKIP_PAGES:
            continue
        if rel.as_posix() == "index.html" and "http-equiv" in p.read_text(errors="replace")[:2000].lower():
            continue  # Jupyter Book's redirect to the root page
        pages.append(p)
    return pages


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("html_dir", nargs="?", default=str(ROOT / "book" / "_build" / "html"))
    ap.add_argument("--screenshots", default=None, help="folder for the PNGs (default <html>/../screenshots)")
    ap.add_argument("--toc", default=str(ROOT / "book" / "_toc.yml"),
                    help="table of contents whose every file must be built (default book/_toc.yml)")
    ap.add_argument("--chromium", default=None, help="Chromium binary (default: found on PATH)")
    ap.add_argument("--jobs", type=int, default=2, help="browsers working at once (default 2)")
    ap.add_argument("--page-timeout", type=float, default=30.0,
                    help="seconds one page may take before it is retried once (default 30)")
    ap.add_argument("--install", action="store_true", help="apt-get install chromium if missing (root only)")
    ap.add_argument("--if-possible", action="store_true",
                    help="skip (exit 0) instead of failing when no Chromium can be had")
    ap.add_argument("--static-only", action="store_true", help="no browser: only the checks on the HTML files")
    ap.add_argument("--pages", nargs="*", default=None, help="only these pages (paths relative to HTML_DIR)")
    ap.add_argument("--known", default=str(KNOWN_FILE),
                    help="file of known problems reported without failing (default tools/check_book_known.txt; "
                         "'' for none)")
    ap.add_argument("--report", default=None, metavar="FILE",
                    help="also write a markdown table per page (height, figures, smallest figure text, "
                         "typed numbers left by reason) to FILE ('-' for standard output)")
    args = ap.parse_args(argv)

    try:
        html_dir = resolve_html_dir(Path(args.html_dir))
    except FileNotFoundError as exc:
        print(f"check-book: error: {exc}", file=sys.stderr)
        return 2
    chromium = None
    if not args.static_only:
        chromium = find_chromium(args.chromium)
        if chromium is None and args.install:
            chromium, how = install_chromium()
            print(f"check-book: {how}", flush=True)
        if chromium is None:
            why = "no Chromium binary found (tried $CHROMIUM and " + ", ".join(CHROMIUM_NAMES) + ")"
            if not args.install:
                why += "; --install would apt-get it as root"
            if args.if_possible:
                print(f"check-book: SKIPPED: {why}")
                return 0
            print(f"check-book: error: {why}", file=sys.stderr)
            return 2
    shots = None
    if chromium:
        shots = Path(args.screenshots) if args.screenshots else html_dir.parent / "screenshots"
        shutil.rmtree(shots, ignore_errors=True)
        shots.mkdir(parents=True)

    pages = built_pages(html_dir)
    if args.pages:
        want = {p.strip("/") for p in args.pages}
        pages = [p for p in pages if p.relative_to(html_dir).as_posix() in want]
    failures: list[str] = []
    toc = Path(args.toc)
    if toc.is_file() and not args.pages:
        for f in toc_files(toc):
            if not (html_dir / f"{f}.html").is_file():
                failures.append(f"{f}.html: in {toc.name} but not built")
    t0 = time.monotonic()
    pool = BrowserPool(chromium) if chromium else None
    try:
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
            results = list(ex.map(lambda p: check_page(html_dir, p, shots, pool, timeout=args.page_timeout),
                                  pages))
    finally:
        if pool is not None:
            pool.close()
    known = read_known(Path(args.known)) if args.known else []
    used: set[tuple[str, str]] = set()
    n_known = 0
    console: dict[str, list[str]] = {}
    for r in results:
        fail, listed = split_known(r.page, r.problems, known)
        used |= {(k, pre) for k, pre in known for p in listed if k == r.page and p.startswith(pre)}
        n_known += len(listed)
        status = "FAIL" if fail else ("known" if listed else "ok  ")
        print(f"{status} {r.page} ({r.seconds:.1f} s)")
        for prob in fail:
            print(f"     - {prob}")
            failures.append(f"{r.page}: {prob}")
        for prob in listed:
            print(f"     ~ known: {prob}")
        for note in r.notes:
            if note.startswith("console: "):
                console.setdefault(note, []).append(r.page)
            else:
                print(f"     . {note}")
    if console:
        print(f"check-book: note: {len(console)} distinct JavaScript console error(s) (not failures):")
        for note, on in console.items():
            print(f"     . {note} [{len(on)} page(s)]")
    checked = {r.page for r in results}
    for k, pre in known:
        if (k, pre) not in used and k in checked and chromium:  # layout problems need the browser
            print(f"check-book: note: known problem no longer found, delete it from {Path(args.known).name}: "
                  f"{k}: {pre}")
    if n_known:
        print(f"check-book: {n_known} known problem(s) reported, not failed (listed in {Path(args.known).name})")
    if args.report:
        table = report_table(results)
        if args.report == "-":
            print(table)
        else:
            Path(args.report).write_text(table + "\n", encoding="utf-8")
    elapsed = time.monotonic() - t0
    where = f"; whole-page screenshots in {shots}" if shots else " (static checks only, no browser)"
    print(f"check-book: {len(results)} page(s) checked in {elapsed:.0f} s{where}")
    if failures:
        print(f"check-book: FAILED: {len(failures)} problem(s)", file=sys.stderr)
        for f in failures:
            print(f"  {f}", file=sys.stderr)
        return 1
    print("check-book: all pages passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
