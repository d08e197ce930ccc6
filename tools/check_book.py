"""Check the built book in a real browser: every chapter opened in headless Chromium.

Usage::

    python tools/check_book.py [HTML_DIR] [--screenshots DIR] [--jobs N] [--install] [--if-possible]

``HTML_DIR`` is the built site (default ``book/_build/html``; a ``--path-output`` folder of
``jupyter-book build`` is accepted too). For every page built from the table of contents
(``genindex``, ``search`` and ``py-modindex`` are skipped) it

* checks in Python, from the HTML file, that every ``<img src>`` exists on disk relative to
  the page (a remote image counts as missing: the book must work offline), that the MathJax
  script is a local file, and that no output cell holds a Python traceback (myst-nb's
  ``output traceback`` block, ``Traceback (most recent call last)``, or an ``...Error:``
  line on stderr);
* opens the page in headless Chromium with the network off (every host name resolves to
  nothing), lets MathJax run (``--virtual-time-budget``), saves a 1280x1600 screenshot
  under ``DIR`` (default ``<HTML_DIR>/../screenshots``, i.e. ``book/_build/screenshots``) and
  inspects the rendered DOM: a MathJax error (``mjx-merror``, "Math input error") or a
  math element that MathJax did not render (raw TeX left) fails the page.

Chromium: ``--chromium PATH``, else ``$CHROMIUM``, else ``chromium``/``chromium-browser``/
``google-chrome`` on ``PATH``. With ``--install`` a missing Chromium is installed with
``apt-get update && apt-get install -y chromium`` when running as root. With
``--if-possible`` a missing Chromium that cannot be installed is a skip (exit 0, with the
reason) instead of a failure. Exit status: 0 all pages pass, 1 a page failed, 2 bad usage
or no browser.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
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
    "--disable-extensions", "--hide-scrollbars", "--mute-audio",
    # network off: every host name fails to resolve, so a page that needs the internet breaks
    "--host-resolver-rules=MAP * ~NOTFOUND",
]
TRACEBACK_RE = re.compile(r"Traceback \(most recent call last\)")
ERROR_LINE_RE = re.compile(r"^\s*([A-Za-z_][\w.]*(Error|Exception)|KeyboardInterrupt)\b(:|$)", re.M)
RAW_TEX_RE = re.compile(r"(\$\$|\\\(|\\\[|\\begin\{)")


@dataclass
class PageResult:
    """Problems found on one page."""

    page: str
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    screenshot: Path | None = None
    seconds: float = 0.0


# --------------------------------------------------------------------------- static checks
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


def static_check(page: Path, html: str | None = None) -> tuple[list[str], list[str]]:
    """Problems and notes found in the built HTML of ``page`` without a browser."""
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
            problems.append(f"missing image: {src} (no file {target})")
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
    return sorted(set(problems), key=problems.index), notes


# --------------------------------------------------------------------------- DOM checks
def dom_check(dom: str) -> list[str]:
    """Problems in the DOM that Chromium dumped after the page's scripts (MathJax) ran."""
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
    if unrendered:
        problems.append(f"math not rendered by MathJax in {len(unrendered)} element(s) (raw TeX shown): "
                        f"{unrendered[0][:80]!r}")
    else:
        # raw display/inline delimiters left in the page's prose, outside code
        body = soup.select_one("article, main, [role=main]") or soup
        for tag in body.select("pre, code, script, style, .highlight, mjx-container, mjx-assistive-mml"):
            tag.decompose()
        m = RAW_TEX_RE.search(body.get_text(" "))
        if m:
            text = body.get_text(" ")
            problems.append(f"raw TeX left in the rendered page: {text[max(0, m.start() - 20):m.end() + 40]!r}")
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


def run_chromium(chromium: str, page: Path, screenshot: Path, *, budget_ms: int = 10000,
                 timeout: float = 90.0) -> tuple[str, list[str]]:
    """Open ``page``; save ``screenshot``; return (DOM after scripts, console error lines)."""
    with tempfile.TemporaryDirectory(prefix="check-book-profile-") as profile:
        cmd = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--window-size=1280,1600",
               f"--virtual-time-budget={budget_ms}", "--run-all-compositor-stages-before-draw",
               "--enable-logging=stderr", "--v=0",
               f"--screenshot={screenshot}", "--dump-dom", page.resolve().as_uri()]
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           timeout=timeout, stdin=subprocess.DEVNULL)
    console = [ln for ln in r.stderr.splitlines() if "CONSOLE" in ln and ("Uncaught" in ln or "rror" in ln)]
    if r.returncode != 0 and not r.stdout.strip():
        raise RuntimeError(f"chromium exited {r.returncode}: {r.stderr.strip().splitlines()[-1:]}")
    return r.stdout, console


def check_page(html_dir: Path, page: Path, shots: Path | None, chromium: str | None) -> PageResult:
    """All checks of one page."""
    t0 = time.monotonic()
    rel = page.relative_to(html_dir).as_posix()
    res = PageResult(rel)
    res.problems, res.notes = static_check(page)
    if chromium and shots is not None:
        shot = shots / (rel[:-len(".html")].replace("/", "__") + ".png")
        try:
            dom, console = run_chromium(chromium, page, shot)
        except (RuntimeError, subprocess.TimeoutExpired) as exc:
            res.problems.append(f"browser: {exc}")
        else:
            if not dom.strip():
                res.problems.append("browser: empty DOM dump")
            res.problems += dom_check(dom)
            for ln in console:  # e.g. '...:CONSOLE:1] "Uncaught ...", source: file:///.../x.js?v=1 (1)'
                msg = re.sub(r"source: file://\S*/([^/?\s]+)\S*", r"source: \1", ln.split("CONSOLE", 1)[-1])
                res.notes.append(f"console: {re.sub(r'^[^]]*] ', '', msg)[:160]}")
            if shot.is_file() and shot.stat().st_size > 0:
                res.screenshot = shot
            else:
                res.problems.append("browser: no screenshot written")
    res.seconds = time.monotonic() - t0
    return res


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
    ap.add_argument("--jobs", type=int, default=2, help="pages opened at once (default 2)")
    ap.add_argument("--install", action="store_true", help="apt-get install chromium if missing (root only)")
    ap.add_argument("--if-possible", action="store_true",
                    help="skip (exit 0) instead of failing when no Chromium can be had")
    ap.add_argument("--static-only", action="store_true", help="no browser: only the checks on the HTML files")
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
    failures: list[str] = []
    toc = Path(args.toc)
    if toc.is_file():
        for f in toc_files(toc):
            if not (html_dir / f"{f}.html").is_file():
                failures.append(f"{f}.html: in {toc.name} but not built")
    t0 = time.monotonic()
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(lambda p: check_page(html_dir, p, shots, chromium), pages))
    console: dict[str, list[str]] = {}
    for r in results:
        status = "FAIL" if r.problems else "ok  "
        print(f"{status} {r.page} ({r.seconds:.1f} s)")
        for prob in r.problems:
            print(f"     - {prob}")
            failures.append(f"{r.page}: {prob}")
        for note in r.notes:
            if note.startswith("console: "):
                console.setdefault(note, []).append(r.page)
            else:
                print(f"     . {note}")
    if console:
        print(f"check-book: note: {len(console)} distinct JavaScript console error(s) (not failures):")
        for note, on in console.items():
            print(f"     . {note} [{len(on)} page(s)]")
    elapsed = time.monotonic() - t0
    where = f"; screenshots in {shots}" if shots else " (static checks only, no browser)"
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
