"""pneustudy: a reproducible study of a pneumatic vibration isolator and a toolbox for its active version.

Submodules are imported lazily, so ``import pneustudy`` is cheap and ``pneustudy.linear``
pulls in python-control only when first used::

    import pneustudy
    p = pneustudy.params.load("baseline")
    T = pneustudy.linear.transmissibility(p, [40.0, 100.0])

Layers, lowest first: ``units``, ``params``, ``spring``, ``fractional``, ``rig``, ``simulate``,
``linear``, ``calibrate``, ``active``, then ``studies``, ``plotting`` and ``cli``,
which only the book and the command line call.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_SUBMODULES = {
    "units", "params", "spring", "fractional", "rig", "simulate", "linear",
    "calibrate", "active", "studies", "plotting", "paperdata", "io", "cli", "casadi_rig", "protocol",
}

__all__ = sorted(_SUBMODULES) + ["__version__"]


def __getattr__(name: str):
    """Import a submodule on first attribute access (PEP 562)."""
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'pneustudy' has no attribute {name!r}")
