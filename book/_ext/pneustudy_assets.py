"""Sphinx hook: every page loads each of its scripts once.

Sphinx 7.4 lists a script twice when an extension adds it after the builder's ``init()``
(sphinx-togglebutton in ``builder-inited``, sphinx-thebe in ``env-before-read-docs``): once
as added (``filename=None`` for an inline script) and once more when writing starts, when
the builder re-reads its registry with ``filename or ''``; ``None != ''``, so its duplicate
check lets the second copy through. For sphinx-thebe's inline configuration the second
copy re-declares ``const THEBE_JS_URL`` and every page's console shows "Uncaught
SyntaxError: Identifier 'THEBE_JS_URL' has already been declared". This hook runs last in
``html-page-context`` and drops the repeated copies from the page's script list (same
file or inline body, priority and attributes), keeping the first.
"""

from __future__ import annotations


def _key(js) -> tuple:
    attrs = getattr(js, "attributes", None)
    if attrs is None:                         # a plain string (older Sphinx, html_context)
        return (str(js),)
    return (getattr(js, "filename", None) or "", getattr(js, "priority", 500),
            tuple(sorted((k, str(v)) for k, v in attrs.items())))


def dedupe_scripts(app, pagename, templatename, context, doctree) -> None:
    """Remove repeated entries of ``context["script_files"]`` in place (first one kept)."""
    scripts = context.get("script_files")
    if not isinstance(scripts, list):
        return
    seen: set[tuple] = set()
    kept = []
    for js in scripts:
        k = _key(js)
        if k not in seen:
            seen.add(k)
            kept.append(js)
    scripts[:] = kept


def setup(app):
    app.connect("html-page-context", dedupe_scripts, priority=999)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
