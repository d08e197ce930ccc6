"""book/_ext hooks: each page loads each of its scripts once (the THEBE_JS_URL duplicate)."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "book" / "_ext"))
import pneustudy_assets as A  # noqa: E402


def test_duplicate_inline_and_file_scripts_are_dropped_first_kept():
    from sphinx.builders.html._assets import _JavaScript

    thebe = 'const THEBE_JS_URL = "x"'
    scripts = [_JavaScript("_static/doctools.js", priority=200),
               _JavaScript(None, priority=500, body=thebe),           # added after Builder.init()
               _JavaScript("_static/sphinx-thebe.js", priority=500, **{"async": "async"}),
               _JavaScript("", priority=500, body=thebe),             # re-read from the registry
               _JavaScript("_static/doctools.js", priority=200),
               _JavaScript("", priority=500, body="other")]
    assert scripts[1] != scripts[3]                                   # Sphinx 7.4 keeps both
    ctx = {"script_files": scripts}
    A.dedupe_scripts(None, "page", "page.html", ctx, None)
    kept = ctx["script_files"]
    assert kept is scripts and len(kept) == 4
    assert sum(1 for js in kept if js.attributes.get("body") == thebe) == 1
    assert kept[1].filename is None and kept[-1].attributes["body"] == "other"


def test_no_script_list_is_left_alone():
    ctx = {"script_files": ("a", "a")}
    A.dedupe_scripts(None, "page", "page.html", ctx, None)
    assert ctx["script_files"] == ("a", "a")
    A.dedupe_scripts(None, "page", "page.html", {}, None)

