"""A package of private submodules shows its public names as its own.

A module that grows past a few hundred lines becomes a package: its ``__init__`` holds the
module docstring and the documented constants and imports the public functions and classes
from private submodules (``_name.py``); :func:`adopt` then gives those the package as their
``__module__``, so that the API reference and the docstring test document them under the
package's name (``pneustudy.design.optimise``) and they pickle by the package's path.
"""

from __future__ import annotations

from typing import Any, MutableMapping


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
