"""Check the book's interactive explorer and its findings links in headless Chromium, offline.

Usage::

    python tools/check_explorer.py [HTML_DIR] [--chromium PATH] [--max-mb 8] [--if-possible]

For every built page holding an explorer (``<div class="pneu-explorer">``, from
:func:`pneustudy.studies.explorer.explorer_html`) it checks

* in Python, from the HTML file: every ``<script src>`` is a local file that exists (no CDN:
  ``plotly.min.js`` is bundled under ``_static``), and the page with the scripts only it
  loads (plotly; not the theme's and MathJax, which every page loads) weighs at most
  ``--max-mb`` MB;
* in headless Chromium with the network off (every host name resolves to nothing), the page
  opened as ``page.html#selftest``: plotly drew the figure (``data-drawn="1"``, an SVG plot
  with a drawn curve) and every slider changes the curve (``data-selftest="ok"``), on every
  explorer of the page; where the explorers are the members of a family
  (:func:`pneustudy.studies.explorer.family_explorer_html`), every option of the member
  selector shows its member and only it (``data-switch="ok"``). A page that times out is
  retried once.

For the findings page (``findings.html``) it checks that every link of the findings table
resolves: the target page exists and has an element with the anchor's id.

Exit status: 0 all pass, 1 a check failed, 2 bad usage or no browser. ``tools/check_book.py``
calls :func:`check` (``make check-book``); this script runs it alone.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path
from urllib.parse import urlsplit

ROOT = Path(__file__).resolve().parents[1]
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-extensions", "--mute-audio", "--host-resolver-rules=MAP * ~NOTFOUND"]
SCRIPT_SRC = re.compile(r"<script[^>]*\ssrc=\"([^\"]+)\"", re.I)
HREF = re.compile(r"<a\s[^>]*href=\"([^\"]+)\"", re.I)


def _local(page: Path, src: str) -> Path | None:
    u = urlsplit(src)
    if u.scheme or u.netloc:
        return None
    return (page.parent / u.path).resolve()


def explorer_pages(html_dir: Path) -> list[Path]:
    """Built pages that hold an explorer.

    Parameters
    ----------
    html_dir : Path
    """
    return sorted(p for p in html_dir.rglob("*.html")
                  if "_static" not in p.parts and 'class="pneu-explorer"' in p.read_text(errors="replace"))


def _scripts(page: Path) -> set[str]:
    return {s.split("?")[0] for s in SCRIPT_SRC.findall(page.read_text(errors="replace"))}


def static_check(page: Path, max_mb: float = 8.0, shared: set[str] | None = None) -> tuple[list[str], float]:
    """Local scripts and the page's own weight. Returns ``(errors, megabytes)``.

    The weight is the page's HTML plus the scripts it loads that the book's other pages do
    not (``shared``: the theme's, MathJax; they are loaded and cached anyway).

    Parameters
    ----------
    page : Path
    max_mb : float
    shared : set of str, optional
        Script paths (without query) every page loads; default none.
    """
    html = page.read_text(errors="replace")
    errors = []
    size = len(html.encode())
    shared = shared or set()
    for src in SCRIPT_SRC.findall(html):
        target = _local(page, src)
        if target is None:
            errors.append(f"{page.name}: script {src} is not a local file (the book must work offline)")
        elif not target.exists():
            errors.append(f"{page.name}: script {src} is missing")
        elif src.split("?")[0] not in shared:
            size += target.stat().st_size
    if "plotly.min.js" not in html:
        errors.append(f"{page.name}: does not load plotly.min.js")
    mb = size / 1e6
    if mb > max_mb:
        errors.append(f"{page.name}: page and its scripts weigh {mb:.1f} MB, above {max_mb:g} MB")
    return errors, mb


def dom_check(dom: str) -> list[str]:
    """What the rendered explorer must show: plotly drew, every slider moves the curve.

    Parameters
    ----------
    dom : str
        The DOM Chromium dumped after the page ran.
    """
    errors = []
    tags = re.findall(r"<div[^>]*class=\"pneu-explorer\"[^>]*>", dom)
    if not tags:
        return ["no explorer in the rendered page"]
    for tag in tags:
        name = re.search(r'id="([^"]*)"', tag)
        who = f" ({name.group(1)})" if name and len(tags) > 1 else ""
        if 'data-drawn="1"' not in tag:
            errors.append(f"plotly did not draw the explorer{who} (no data-drawn; is plotly.min.js loaded?)")
        if 'data-selftest="ok"' not in tag:
            errors.append(f"moving a slider did not change the curve{who} (data-selftest not ok)")
    for tag in re.findall(r"<div[^>]*class=\"pneu-family\"[^>]*>", dom):
        if 'data-switch="ok"' not in tag:
            errors.append("the member selector did not show each member alone (data-switch not ok)")
    if 'class="main-svg"' not in dom:
        errors.append("no plotly SVG in the page")
    if not re.search(r"class=\"js-line\"[^>]*d=\"M[0-9.]", dom) and not re.search(r"d=\"M[0-9.]+,[0-9.]+L[^\"]{40,}\"[^>]*class=\"js-line\"", dom):
        errors.append("the curve was not drawn (no plotly line path)")
    return errors


def find_chromium(explicit: str | None = None) -> str | None:
    """Chromium: ``explicit``, else the first of chromium/chromium-browser/google-chrome on PATH.

    Parameters
    ----------
    explicit : str, optional
    """
    if explicit:
        return explicit
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def render(chromium: str, page: Path, timeout: float = 60.0) -> str:
    """The DOM of ``page#selftest`` after its scripts ran (network off); retried once on a timeout.

    Parameters
    ----------
    chromium : str
    page : Path
    timeout : float
        Seconds per attempt.
    """
    cmd = [chromium, *FLAGS, "--virtual-time-budget=15000", "--dump-dom", page.resolve().as_uri() + "#selftest"]
    for attempt in (1, 2):
        try:
            return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout).stdout
        except subprocess.TimeoutExpired:
            if attempt == 2:
                raise
    return ""  # pragma: no cover


def check_findings_links(html_dir: Path) -> list[str]:
    """Every link of the findings table resolves to a built page and an element with that id.

    Parameters
    ----------
    html_dir : Path
    """
    page = html_dir / "findings.html"
    if not page.exists():
        return []
    html = page.read_text(errors="replace")
    table = html[html.find('class="findings"'):]
    links = [h for h in HREF.findall(table[: table.find("</table>")])]
    if not links:
        return ["findings.html: the findings table has no links"]
    errors = []
    for href in links:
        u = urlsplit(href)
        target = (page.parent / u.path).resolve()
        if not target.exists():
            errors.append(f"findings.html: link {href}: page {u.path} not built")
        elif u.fragment and f'id="{u.fragment}"' not in target.read_text(errors="replace"):
            errors.append(f"findings.html: link {href}: no id {u.fragment!r} in {u.path}")
    return errors


def check(html_dir: Path, chromium: str | None = None, *, max_mb: float = 8.0, log=print) -> list[str]:
    """All checks of this module on a built book; returns the failures (empty: pass).

    Parameters
    ----------
    html_dir : Path
    chromium : str, optional
        Browser; without one only the static checks run.
    max_mb : float
        Largest page weight (page plus the scripts it loads), MB.
    log : callable
        Progress messages.
    """
    errors = check_findings_links(html_dir)
    pages = explorer_pages(html_dir)
    if not pages:
        errors.append("no explorer page in the built book")
    shared: set[str] = set()
    for other in html_dir.glob("*.html"):
        if other not in pages:
            shared |= _scripts(other)
    for page in pages:
        errs, mb = static_check(page, max_mb, shared)
        errors += errs
        if chromium:
            try:
                errors += [f"{page.name}: {e}" for e in dom_check(render(chromium, page))]
            except subprocess.TimeoutExpired:
                errors.append(f"{page.name}: Chromium timed out twice")
        log(f"explorer {page.relative_to(html_dir)}: {mb:.1f} MB with the scripts only it loads; "
            + ("checked in Chromium, network off" if chromium else "static checks only (no Chromium)"))
    return errors


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("html_dir", nargs="?", default=str(ROOT / "book" / "_build" / "html"))
    ap.add_argument("--chromium")
    ap.add_argument("--max-mb", type=float, default=8.0)
    ap.add_argument("--if-possible", action="store_true", help="without Chromium, run the static checks only")
    a = ap.parse_args(argv)
    html_dir = Path(a.html_dir)
    if not (html_dir / "index.html").exists() and (html_dir / "html" / "index.html").exists():
        html_dir = html_dir / "html"
    if not html_dir.is_dir():
        print(f"check_explorer: {html_dir} is not a built book", file=sys.stderr)
        return 2
    chromium = find_chromium(a.chromium)
    if chromium is None and not a.if_possible:
        print("check_explorer: no Chromium found", file=sys.stderr)
        return 2
    errors = check(html_dir, chromium, max_mb=a.max_mb)
    for e in errors:
        print("FAIL", e)
    print("check_explorer: " + ("all pass" if not errors else f"{len(errors)} failure(s)"))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
