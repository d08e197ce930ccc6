"""A package of private submodules shows its public names as its own.

A module that grows past a few hundred lines becomes a package: its ``__init__`` holds the
module docstring and the documented constants and imports the public functions and classes
from private submodules (``_name.py``); :func:`adopt` then gives those the package as their
``__module__``, so that the API reference and the docstring test document them under the
package's name (``pneustudy.design.optimise``) and they pickle by the package's path.

:func:`fill_doc` writes a docstring section that several functions share once: each
function's docstring names it by a ``%(name)s`` placeholder.
"""

from __future__ import annotations

from typing import Any, Callable, MutableMapping, TypeVar

_F = TypeVar("_F")


def adopt(namespace: MutableMapping[str, Any]) -> None:
    """Make the functions and classes a package imports from its own submodules its own.

    Parameters
    ----------
    namespace : mapping
        The package's ``globals()``: every value whose ``__module__`` is one of the package's
        submodules gets the package's ``__name__`` as ``__module__``.
    """
    name = namespace["__name__"]
    for obj in list(namespace.values()):
        if isinstance(getattr(obj, "__module__", None), str) and obj.__module__.startswith(name + "."):
            obj.__module__ = name


def fill_doc(**fragments: str) -> Callable[[_F], _F]:
    """Decorator: put each fragment into the docstring at its ``%(name)s`` placeholder.

    A fragment is written without indentation; its second and later lines get the
    placeholder's column, so the filled docstring reads as if written out in place.

    Parameters
    ----------
    **fragments : str
        ``name=text``: the text that replaces ``%(name)s`` (every placeholder must be in the
        docstring, once or more).

    Returns
    -------
    callable
        The decorator; it returns the function (or class) itself, its ``__doc__`` filled.
    """
    def fill(obj: _F) -> _F:
        doc = obj.__doc__ or ""
        for name, text in fragments.items():
            token = f"%({name})s"
            if token not in doc:
                raise ValueError(f"fill_doc: {getattr(obj, '__qualname__', obj)!r} has no {token} in its docstring")
            while token in doc:
                i = doc.index(token)
                indent = " " * (i - doc.rfind("\n", 0, i) - 1)
                doc = doc[:i] + text.replace("\n", "\n" + indent) + doc[i + len(token):]
        obj.__doc__ = doc
        return obj
    return fill
