"""docs/architecture.md's worked examples run: each "A new ..." section's ```python blocks are
executed in order, in one namespace, in a temporary folder.

A section starts at a Markdown heading or at a paragraph that opens with a bold lead
(``**A new command.**``) and runs to the next one. A block whose first line is
``# file: src/pneustudy/PACKAGE/NAME.py`` is that file of the source tree: it is written under
the temporary folder and made importable as ``pneustudy.PACKAGE.NAME`` (the package's search path
extended for the test only); every other block is executed. What a block changes in
``pneustudy`` (``cli.COMMANDS``, the modules of its files) is undone after the test.
"""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "architecture.md"

#: Sections that must carry a worked example (a test fails when one loses its last block).
REQUIRED = ("A new family member", "A new command", "A new mechanism", "A new actuator", "A new controller")

_LEAD = re.compile(r"^(?:#{1,6}\s+(?P<h>.+?)\s*$|\*\*(?P<b>[^*]+?)[.:]?\*\*)")
_FILE = re.compile(r"^# file: src/(?P<path>pneustudy(?:/\w+)*/\w+\.py)\s*$")


def sections(text: str) -> dict[str, list[str]]:
    """Section title -> the ```python blocks under it, in order (fences outside any section are
    ignored; a bold lead or heading inside a fence starts nothing)."""
    out: dict[str, list[str]] = {}
    title, block, fenced = None, None, False
    for line in text.splitlines():
        if fenced:
            if line.strip() == "```":
                fenced = False
                if block is not None and title is not None:
                    out.setdefault(title, []).append("\n".join(block) + "\n")
                block = None
            elif block is not None:
                block.append(line)
            continue
        if line.startswith("```"):
            fenced = True
            block = [] if line.strip() == "```python" else None
            continue
        m = _LEAD.match(line)
        if m:
            title = (m.group("h") or m.group("b")).strip().rstrip(".:")
            out.setdefault(title, [])
    return out


SECTIONS = sections(DOC.read_text(encoding="utf-8"))
WITH_EXAMPLES = sorted(t for t, blocks in SECTIONS.items() if blocks and t.startswith("A new"))


def test_the_sections_have_examples():
    for title in REQUIRED:
        assert title in SECTIONS, f"docs/architecture.md has no section {title!r}"
        assert SECTIONS[title], f"docs/architecture.md: {title!r} has no worked example (a ```python block)"


def test_section_parser_finds_blocks_and_skips_fenced_leads():
    text = "**A new x.** words\n```python\nA = 1\n```\n```text\n**A new y.**\n```\n## A new z\n```python\nB = 2\n```\n"
    assert sections(text) == {"A new x": ["A = 1\n"], "A new z": ["B = 2\n"]}


@pytest.mark.parametrize("title", WITH_EXAMPLES)
def test_worked_example_runs(title, tmp_path, monkeypatch):
    from pneustudy import cli

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli, "COMMANDS", list(cli.COMMANDS))
    before = set(sys.modules)
    extended: list[tuple[list, str]] = []
    namespace: dict = {"__name__": f"architecture_example_{len(title)}"}
    try:
        for i, code in enumerate(SECTIONS[title]):
            first = code.splitlines()[0] if code.strip() else ""
            m = _FILE.match(first)
            if m:
                rel = Path(m.group("path"))
                target = tmp_path / "src" / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(code, encoding="utf-8")
                package = importlib.import_module(".".join(rel.parent.parts))
                package.__path__.append(str(target.parent))
                extended.append((package.__path__, str(target.parent)))
                importlib.invalidate_caches()
                continue
            # dont_inherit: the example runs without this file's __future__ annotations (as a user would)
            exec(compile(code, f"{DOC.name}[{title}, block {i + 1}]", "exec", dont_inherit=True), namespace)
    finally:
        for path, entry in extended:
            path.remove(entry)
        for name in set(sys.modules) - before:  # only the modules of the example's own files
            if str(getattr(sys.modules[name], "__file__", None) or "").startswith(str(tmp_path)):
                mod = sys.modules.pop(name)
                parent, _, child = name.rpartition(".")
                if getattr(sys.modules.get(parent), child, None) is mod:
                    delattr(sys.modules[parent], child)
