"""Sphinx hook for the API reference: module docstrings' numpydoc sections become rubrics.

numpydoc formats the sections (``Examples``, ``Notes`` ...) of functions and classes as
rubrics, but leaves a module docstring's underlined section titles as real reST sections.
Several modules with an ``Examples`` section then give duplicate labels (a warning, so the
strict build fails) and fill the page's table of contents. This hook turns every
``Title`` / ``-----`` pair of a *module* docstring into ``.. rubric:: Title``. It also keeps
the values of path constants (``DATA_DIR = PosixPath('/home/...')``) out of the pages.
"""

from __future__ import annotations

import re

_UNDERLINE = re.compile(r"^\s*([-=~^])\1{2,}\s*$")


def _module_sections_to_rubrics(app, what, name, obj, options, lines):
    if what != "module":
        return
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and _UNDERLINE.match(nxt) and len(nxt.strip()) >= len(line.strip()):
            indent = line[: len(line) - len(line.lstrip())]
            out += [f"{indent}.. rubric:: {line.strip()}", ""]
            i += 2
            continue
        out.append(line)
        i += 1
    lines[:] = out


def _hide_path_values() -> None:
    """Module constants holding a filesystem path show no value in the reference.

    autodoc writes ``NAME = PosixPath('/where/the/book/was/built')`` for such a constant:
    a path of the build machine, meaningless to a reader (tools/check_book.py fails it).
    The constant's doc comment says what the folder is.
    """
    from pathlib import PurePath

    from sphinx.ext.autodoc import AttributeDocumenter, DataDocumenter

    for cls in (DataDocumenter, AttributeDocumenter):
        orig = cls.should_suppress_value_header
        if getattr(orig, "_pneustudy", False):
            continue

        def should_suppress(self, _orig=orig):
            return isinstance(self.object, PurePath) or _orig(self)

        should_suppress._pneustudy = True
        cls.should_suppress_value_header = should_suppress


def setup(app):
    _hide_path_values()
    # after numpydoc (priority 500) so its own module handling sees the original text
    app.connect("autodoc-process-docstring", _module_sections_to_rubrics, priority=600)
    # load MathJax on every page: chapter titles with math appear in every page's sidebar
    app.set_html_assets_policy("always")
    return {"parallel_read_safe": True, "parallel_write_safe": True}
