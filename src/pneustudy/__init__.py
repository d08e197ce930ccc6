"""pneustudy: a reproducible study of a pneumatic vibration isolator and a toolbox for its active version.

Submodules are imported lazily, so ``import pneustudy`` is cheap and ``pneustudy.linear``
pulls in python-control only when first used::

    import pneustudy
    p = pneustudy.params.load("baseline")
    T = pneustudy.linear.transmissibility(p, [40.0, 100.0])

Layers, lowest first, as the README's architecture block states them (a test checks every
import against it): ``units``/``io``, ``params``/``paperdata``, ``laws``, ``spring``/``fractional``/
``linear``, ``rig``/``protocol``, ``simulate``/``casadi_rig``, ``active``/``calibrate``/
``mechanisms``/``design``/``uncertainty``/``sensitivity``, then ``studies``, ``plotting``,
``chapter``, ``commands`` and ``cli``, which only the book and the command line call.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

from pathlib import Path as _Path

#: Every public module and subpackage of the package (found on disk, so a new one is reachable).
_SUBMODULES = {p.stem if p.is_file() else p.name for p in _Path(__file__).parent.iterdir()
               if not p.name.startswith("_") and (p.suffix == ".py" or (p / "__init__.py").is_file())}

__all__ = sorted(_SUBMODULES) + ["__version__"]


def __getattr__(name: str):
    """Import a submodule on first attribute access (PEP 562)."""
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'pneustudy' has no attribute {name!r}")
