"""Every public function, class and method of pneustudy is documented, with every parameter.

Modelled on python-control's ``test_docstrings.py``. For every public module of the
package (no path component starting with ``_``) plus the lead's shared private helper
modules listed in :data:`PRIVATE_CHECKED`, each public name (not starting with ``_``)
*defined in that module* must have a docstring; every parameter of its signature (for a
class: of ``__init__``, dataclass fields included) must appear in a numpydoc
``Parameters`` section (for a class also ``Attributes`` or ``Other Parameters``).
``self``/``cls`` are exempt. ``*args``/``**kwargs`` count when written with or without
stars. Entries may name several parameters at once (``a, b : float``).

Public methods of public classes are checked the same way, properties need a docstring.

Genuine exceptions are listed in :data:`EXCEPTIONS` with a reason. Violations that other
developers' modules have today are listed in :data:`KNOWN`: a module with known
violations xfails with the list, and fails on any violation that is not in it.

A second test checks that every public module appears in ``book/api.md``.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
from pathlib import Path

import pytest

import pneustudy

ROOT = Path(__file__).resolve().parents[1]
API_MD = ROOT / "book" / "api.md"

#: Private modules whose helpers are used across the package; checked like public ones.
PRIVATE_CHECKED = ("pneustudy._validate", "pneustudy._files", "pneustudy._mathjax", "pneustudy.commands._common",
                   "pneustudy._grid", "pneustudy._packing", "pneustudy._batch", "pneustudy._executor",
                   "pneustudy._stepper", "pneustudy._fit", "pneustudy.studies.table2._registry",
                   "pneustudy.studies.table2._checks", "pneustudy.studies.table2._fitting",
                   "pneustudy.studies.table2._frame", "pneustudy.studies.table2._plot",
                   "pneustudy.studies.table2._stats", "pneustudy.studies.table2._store",
                   "pneustudy.studies.table2._family")

#: ``"module:qualname"`` or ``"module:qualname(param)"`` -> reason it is exempt.
EXCEPTIONS: dict[str, str] = {}

#: Violations present when this test was written, in modules owned by other developers.
#: Remove entries as they are fixed; a NEW violation fails the test.
KNOWN: dict[str, set[str]] = {}  # empty: every module complied when last checked


def public_modules() -> list[str]:
    """Dotted names of pneustudy's public modules and subpackages (sorted)."""
    names = ["pneustudy"] if getattr(pneustudy, "__file__", None) else []  # namespace package: no module
    for base in map(Path, pneustudy.__path__):
        for f in sorted(base.rglob("*.py")):
            parts = list(f.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if not parts or any(part.startswith("_") for part in parts):
                continue
            names.append(".".join(["pneustudy", *parts]))
    return sorted(set(names))


def _documented_params(doc: str, sections=("Parameters",)) -> set[str] | None:
    """Parameter names listed in the given numpydoc sections of ``doc``, or None if none."""
    from numpydoc.docscrape import NumpyDocString

    try:
        parsed = NumpyDocString(inspect.cleandoc(doc))
    except Exception as exc:  # malformed docstring: report as such
        raise ValueError(f"numpydoc cannot parse the docstring: {exc}") from None
    found: set[str] | None = None
    for sec in sections:
        for entry in parsed.get(sec, []):
            found = found or set()
            for name in entry.name.split(","):
                name = name.strip().lstrip("*")
                if name:
                    found.add(name)
    return found


def _signature_params(obj, skip_first: bool) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    names = [p.name for p in sig.parameters.values()]
    if skip_first and names and names[0] in ("self", "cls"):
        names = names[1:]
    return names


def _check_callable(modname: str, qualname: str, obj, doc: str | None, params: list[str],
                    sections=("Parameters",)) -> list[str]:
    key = f"{modname}:{qualname}"
    if key in EXCEPTIONS:
        return []
    if not doc or not doc.strip():
        return [f"{qualname}: no docstring"]
    if not params:
        return []
    try:
        documented = _documented_params(doc, sections) or set()
    except ValueError as exc:
        return [f"{qualname}: {exc}"]
    out = []
    for p in params:
        if p in documented or f"{key}({p})" in EXCEPTIONS:
            continue
        out.append(f"{qualname}({p}): not in {'/'.join(sections)}")
    return out


def _own_doc(obj) -> str | None:
    """Docstring written for ``obj`` itself (not inherited, not the dataclass default)."""
    doc = obj.__dict__.get("__doc__") if isinstance(obj, type) else getattr(obj, "__doc__", None)
    if isinstance(obj, type) and dataclasses.is_dataclass(obj) and doc and doc.startswith(obj.__name__ + "("):
        return None  # dataclass's generated signature, not a docstring
    return doc


def violations(modname: str) -> list[str]:
    """All documentation violations in module ``modname``."""
    mod = importlib.import_module(modname)
    out: list[str] = []
    if not (mod.__doc__ or "").strip():
        out.append("<module>: no docstring")
    for name, obj in sorted(vars(mod).items()):
        if name.startswith("_") or getattr(obj, "__module__", None) != modname:
            continue
        if inspect.isclass(obj):
            init_params = [] if obj.__init__ is object.__init__ else _signature_params(obj, False)
            if issubclass(obj, BaseException):
                init_params = []  # exception classes take the message; nothing to document
            out += _check_callable(modname, name, obj, _own_doc(obj), init_params,
                                   ("Parameters", "Attributes", "Other Parameters"))
            for mname, member in sorted(vars(obj).items()):
                if mname.startswith("_"):
                    continue
                qual = f"{name}.{mname}"
                if isinstance(member, property):
                    if not (member.__doc__ or "").strip() and f"{modname}:{qual}" not in EXCEPTIONS:
                        out.append(f"{qual}: no docstring")
                    continue
                if isinstance(member, (staticmethod, classmethod)):
                    member = member.__func__
                if inspect.isfunction(member):
                    out += _check_callable(modname, qual, member, member.__doc__,
                                           _signature_params(member, True))
        elif inspect.isfunction(obj):
            out += _check_callable(modname, name, obj, obj.__doc__, _signature_params(obj, False))
    return out


@pytest.mark.parametrize("modname", public_modules() + list(PRIVATE_CHECKED))
def test_docstrings(modname):
    try:
        found = set(violations(modname))
    except ImportError as exc:  # an optional heavy dependency; there should be none
        pytest.skip(f"{modname} does not import: {exc}")
    known = KNOWN.get(modname, set())
    new = sorted(found - known)
    assert not new, f"{modname}: undocumented (add to the docstring's Parameters section):\n  " + "\n  ".join(new)
    still = sorted(found & known)
    if still:
        more = f" (+{len(still) - 3} more, see KNOWN)" if len(still) > 3 else ""
        pytest.xfail(f"{modname}: {len(still)} known violation(s): " + "; ".join(still[:3]) + more)


def test_every_public_module_in_api_reference():
    """Each public module has an ``.. automodule::`` in book/api.md or a page book/api/*.md
    (add ``book/api/NAME.md`` and a ``- file: api/NAME`` line under ``api`` in book/_toc.yml)."""
    pages = [API_MD, *sorted((API_MD.parent / "api").glob("*.md"))]
    listed: set[str] = set()
    for page in pages:
        listed |= set(re.findall(r"\.\.\s+automodule::\s+(\S+)", page.read_text(encoding="utf-8")))
    missing = [m for m in public_modules() if m not in listed]
    assert not missing, ("no API reference page (book/api/NAME.md with `.. automodule:: NAME`) for: "
                         + ", ".join(missing))
    toc = (API_MD.parent / "_toc.yml").read_text(encoding="utf-8")
    unlisted = [p.stem for p in pages[1:] if not re.search(rf"file:\s*api/{re.escape(p.stem)}(\.md)?\s*$", toc, re.M)]
    assert not unlisted, f"book/_toc.yml does not list: {', '.join('api/' + u for u in unlisted)}"
    gone = sorted(listed - set(public_modules()))
    assert not gone, f"book/api.md documents modules that do not exist: {', '.join(gone)}"
    # the index page links every module page, so a reader finds it from api.md too
    index = API_MD.read_text(encoding="utf-8")
    unlinked = [p.stem for p in pages[1:] if not re.search(rf"\]\(api/{re.escape(p.stem)}\.md\)", index)]
    assert not unlinked, f"book/api.md does not link: {', '.join('api/' + u + '.md' for u in unlinked)}"


def test_checker_catches_an_undocumented_parameter(tmp_path, monkeypatch):
    """The checker itself: a function with an undocumented parameter is reported."""
    pkg = tmp_path / "h7fake"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('"""Fake."""\n')
    (pkg / "m.py").write_text(
        '"""Fake module."""\n'
        "def ok(a, b):\n"
        '    """Fine.\n\n    Parameters\n    ----------\n    a, b : float\n        Numbers.\n    """\n'
        "def bad(x, *, y=1):\n"
        '    """Missing y.\n\n    Parameters\n    ----------\n    x : float\n        A number.\n    """\n'
        "def nodoc(z):\n    pass\n"
        "class C:\n"
        '    """A class.\n\n    Parameters\n    ----------\n    q : int\n        Q.\n    """\n'
        "    def __init__(self, q, r=0):\n        pass\n"
        "    def meth(self, s):\n"
        '        """No params section."""\n'
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    found = violations("h7fake.m")
    assert sorted(found) == sorted([
        "bad(y): not in Parameters",
        "nodoc: no docstring",
        "C(r): not in Parameters/Attributes/Other Parameters",
        "C.meth(s): not in Parameters",
    ])
